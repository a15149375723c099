"""A law run at a controller rate: sample, torque-rate estimate, zero-order hold.

At every sample (period ``Ts = 1/rate_hz``) the controller reads the sensed deflection, forms the
torque and stiffness estimates and the torque-rate estimate (:mod:`.estimator`): the filtered
torque difference (``rate_estimate="difference"``, cut-off ``derivative_filter_hz``, the default)
or ``k_hat alpha_dot`` from the sensed deflection rate at the sample (``"sensed"``: the sampled
state a discrete LQR design assumes), evaluates its law and holds the command until the next
sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import ConfigError
from ..model.blob import Blob
from ..profile import Profile
from .base import Controller
from .layout import CF_FILTER, CF_RATE_SENSED, CF_SAMPLED, CF_TS, N_D

__all__ = ["RATE_ESTIMATES", "Sampled"]

RATE_ESTIMATES = ("difference", "sensed")
"""Torque-rate estimates of a sampled controller: the filtered difference of the torque
estimate, or ``k_hat alpha_dot`` from the sensed deflection rate at the sample."""


@dataclass(frozen=True, kw_only=True)
class Sampled(Controller):
    """The sampled form of a continuous law.

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import scheduled_controller
    >>> s = scheduled_controller(Config()).sampled_at(200.0)
    >>> s.name, s.sampled, s.rate_hz, s.n_states
    ('gs', True, 200.0, 2)
    """

    law: Controller
    """The continuous law that is sampled."""
    rate_hz: float = 200.0  # type: ignore[assignment]
    """Controller rate [Hz]."""
    derivative_filter_hz: float = 50.0
    """Cut-off of the first-order filter of the torque-rate difference [Hz] (unused with the
    sensed rate)."""
    rate_estimate: str = "difference"
    """Torque-rate estimate, one of :data:`RATE_ESTIMATES`."""

    def __post_init__(self) -> None:
        if isinstance(self.law, Sampled):
            object.__setattr__(self, "law", self.law.law)
        if self.rate_estimate not in RATE_ESTIMATES:
            raise ConfigError("rate_estimate", f"unknown rate estimate {self.rate_estimate!r}",
                              ", ".join(RATE_ESTIMATES), "argument")  # fmt: skip
        for key in ("rate_hz", "derivative_filter_hz"):
            value = getattr(self, key)
            if not value > 0 or math.isnan(value) or math.isinf(value):
                raise ConfigError(key, f"{value!r} must be positive and finite", "value > 0 [Hz]",
                                  "argument")  # fmt: skip

    @property
    def KIND(self) -> int:  # type: ignore[override]
        return self.law.KIND

    @property
    def name(self) -> str:  # type: ignore[override]
        return self.law.name

    @property
    def profile(self) -> Profile:  # type: ignore[override]
        return self.law.profile

    @property
    def current_limit_A(self) -> float:  # type: ignore[override]
        return self.law.current_limit_A

    @property
    def sampled(self) -> bool:
        return True

    @property
    def Ts(self) -> float:
        """Sample period [s]."""
        return 1.0 / self.rate_hz

    @property
    def n_law_states(self) -> int:
        return self.law.n_law_states

    @property
    def n_states(self) -> int:
        return 2 + self.law.n_law_states

    @property
    def continuous(self) -> Controller:
        return self.law

    def with_options(self, **changes: Any) -> Controller:
        """A copy with fields of the sampling (``rate_hz``, ...) or of the law replaced."""
        keys = ("rate_hz", "derivative_filter_hz", "rate_estimate")
        own = {k: changes.pop(k) for k in keys if k in changes}
        law = self.law.with_options(**changes) if changes else self.law
        return Sampled(law=law, **{k: own.get(k, getattr(self, k)) for k in keys})

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or name == "law":
            raise AttributeError(name)
        return getattr(self.law, name)

    def _pack_law(self, cf, blob: Blob) -> None:
        self.law._pack_law(cf, blob)
        cf[CF_SAMPLED] = 1.0
        cf[CF_TS] = self.Ts
        cf[CF_FILTER] = math.exp(-2.0 * math.pi * self.derivative_filter_hz * self.Ts)
        cf[CF_RATE_SENSED] = 1.0 if self.rate_estimate == "sensed" else 0.0

    def _describe_law(self) -> dict[str, Any]:
        return {**self.law._describe_law(), "derivative_filter_hz": self.derivative_filter_hz,
                "rate_estimate": self.rate_estimate}  # fmt: skip

    def output(self, y, tau_ref: float, z=None):
        """Not defined for a sampled controller: use :meth:`sample`."""
        raise TypeError("a sampled controller has no continuous output: use sample()")

    def sample(self, y, tau_ref: float, z) -> tuple[float, np.ndarray]:
        """Command [A] at a sample and the states after it."""
        from .kernels import control_sample_eval

        cf, blob = self._packed
        d = np.zeros(N_D)
        d[: self.n_states] = np.asarray(z, dtype=float)
        u = control_sample_eval(cf, blob, np.asarray(y, dtype=float), float(tau_ref), d)
        return float(u), d[: self.n_states]

    def _step_map(self, y, r, z):
        return self.sample(y, r, z)
