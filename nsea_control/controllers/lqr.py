"""LQR torque controllers: gain-scheduled on the stiffness estimate, or with fixed gains.

Both compute the motor current [A] from the torque front-end (:mod:`.estimator`)::

    i = N_FF tau_ref - N1(k_hat) tau_hat - N2(k_hat) tau_hat_dot

:class:`GainScheduledLQR` evaluates ``N2`` (and, for a sampled-data design, ``N1``) from a
schedule law of :mod:`nsea_control.design.schedule` (``law``: its exact formula, its fit, or its
lookup table); :class:`FixedGainLQR` uses the gains designed at one stiffness. ``N_FF`` is eq 9.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._jit import njit_inline
from ..design.schedule import ScheduleFit
from ..exceptions import ConfigError
from ..model.blob import Blob
from ..profile import Profile
from .base import Controller
from .laws import GAIN_F, gain_eval, pack_gain
from .layout import CF_LAW, KIND_LQR

__all__ = ["LAWS", "LQR_END", "FixedGainLQR", "GainScheduledLQR", "lqr_current"]

LAWS = ("exact", "fit", "lut")
"""N2(k) laws of the scheduled controller: the exact LQR law, the fitted law, the table."""

_N_FF = CF_LAW
_N1 = CF_LAW + 1
_N2 = CF_LAW + 1 + GAIN_F
LQR_END = CF_LAW + 1 + 2 * GAIN_F
"""First slot after the LQR block (laws built on it continue there)."""


@njit_inline
def lqr_current(c, blob, r, tau_hat, k_hat, tau_hat_dot):
    """``N_FF r - N1(k_hat) tau_hat - N2(k_hat) tau_hat_dot`` [A]."""
    N1 = gain_eval(c[_N1], c[_N1 + 1], c[_N1 + 2], c[_N1 + 3], c[_N1 + 4], c[_N1 + 5], blob,
                   k_hat)  # fmt: skip
    N2 = gain_eval(c[_N2], c[_N2 + 1], c[_N2 + 2], c[_N2 + 3], c[_N2 + 4], c[_N2 + 5], blob,
                   k_hat)  # fmt: skip
    return c[_N_FF] * r - N1 * tau_hat - N2 * tau_hat_dot


def _pack_lqr(cf, blob: Blob, N_FF: float, N1, N2, *, lut: bool = False) -> None:
    cf[_N_FF] = N_FF
    pack_gain(cf, _N1, blob, N1, lut=lut)
    pack_gain(cf, _N2, blob, N2, lut=lut)


@dataclass(frozen=True, kw_only=True)
class GainScheduledLQR(Controller):
    """LQR gains scheduled on the stiffness estimate ``k_hat = k(alpha)``.

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import scheduled_controller
    >>> gs = scheduled_controller(Config())
    >>> gs.law, round(float(gs.N2(30.0)), 4), round(float(gs.N2(300.0)), 4)
    ('exact', 0.1367, 0.0565)
    """

    KIND: ClassVar[int] = KIND_LQR
    name: str = "gs"
    """Label."""
    profile: Profile
    """The controller's model of the spring."""
    N1: float | ScheduleFit
    """Gain on the torque estimate [A/Nm]: a constant (continuous design) or a schedule."""
    N_FF: float
    """Feed-forward gain on the reference, eq 9 [A/Nm]."""
    schedule: ScheduleFit
    """The N2(k) law [A s/Nm]."""
    law: str = "exact"
    """How N2 is evaluated: ``"exact"`` or ``"fit"`` (the schedule's formula), ``"lut"`` (its
    lookup table)."""
    current_limit_A: float = np.inf
    """Saturation of the current command [A]."""

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ConfigError("law", f"unknown N2 law {self.law!r}", ", ".join(LAWS), "argument")
        super().__post_init__()

    def N2(self, k) -> np.ndarray:
        """Torque-rate gain [A s/Nm] at the stiffness estimate ``k`` [Nm/rad]."""
        return self.schedule.lut(k) if self.law == "lut" else self.schedule(k)

    def _pack_law(self, cf, blob: Blob) -> None:
        _pack_lqr(cf, blob, self.N_FF, self.N1, self.schedule, lut=self.law == "lut")

    def _describe_law(self) -> dict[str, Any]:
        N1 = self.N1.to_dict() if isinstance(self.N1, ScheduleFit) else self.N1
        return {"N1": N1, "N_FF": self.N_FF, "law": self.law, "schedule_form": self.schedule.form}


@dataclass(frozen=True, kw_only=True)
class FixedGainLQR(Controller):
    """LQR gains designed at one stiffness ``k_design``, used at every deflection.

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import fixed_gain_controller
    >>> round(fixed_gain_controller(Config(), 300.0).N2_fixed, 4)
    0.0565
    """

    KIND: ClassVar[int] = KIND_LQR
    name: str
    """Label."""
    profile: Profile
    """The controller's model of the spring (for the torque estimates)."""
    N1: float
    """Gain on the torque estimate [A/Nm]."""
    N2_fixed: float
    """Gain on the torque-rate estimate [A s/Nm]."""
    N_FF: float
    """Feed-forward gain, eq 9 [A/Nm]."""
    k_design: float
    """Design stiffness [Nm/rad]."""
    current_limit_A: float = np.inf
    """Saturation of the current command [A]."""

    def N2(self, k) -> np.ndarray:
        """The fixed torque-rate gain [A s/Nm], shape of ``k``."""
        return np.full_like(np.asarray(k, dtype=float), self.N2_fixed)

    def _pack_law(self, cf, blob: Blob) -> None:
        _pack_lqr(cf, blob, self.N_FF, self.N1, self.N2_fixed)

    def _describe_law(self) -> dict[str, Any]:
        return {"N1": self.N1, "N2_fixed": self.N2_fixed, "N_FF": self.N_FF,
                "k_design": self.k_design}  # fmt: skip
