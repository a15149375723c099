"""The controller protocol: what every torque controller is to the simulator and the analysis.

A controller

- reads only sensed signals (:data:`nsea_control.model.SENSED_NAMES`) and the torque reference;
- has its own states ``z`` (filters, integrators, observers): integrated with the plant when it
  is continuous, advanced by its sample hook when it is sampled;
- is continuous (``output`` at every integration stage) or sampled (``sample`` at its rate, the
  command held in between: zero-order hold); :class:`~nsea_control.controllers.Sampled` turns
  any law into its sampled form;
- saturates its command at ``current_limit_A``;
- packs itself into parameter rows (:meth:`Controller.pack`) that the compiled kernels of
  :mod:`nsea_control.controllers.kernels` evaluate, so that the simulator, the scipy reference
  and the linearisation (:meth:`Controller.linearize`) run the same code.

A new law is a subclass in its own module (``KIND``, ``n_law_states``, ``_pack_law``) with its
compiled output and sample functions registered in :mod:`~nsea_control.controllers.kernels`.
A law has at most one state of its own.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..exceptions import ConfigError
from ..model.actuator import SENSED_NAMES
from ..model.blob import Blob
from ..model.jacobian import jacobian
from ..model.layout import N_Y
from ..model.spring import pack_spring, spring_data
from ..profile import Profile
from .layout import CF_KIND, CF_LIMIT, CF_N_LAW, CF_SPRING, N_CF, N_D

if TYPE_CHECKING:  # python-control (2 s to import, scipy.signal with it) only where used
    import control as ct

__all__ = ["CONTROLLER_INPUTS", "Controller"]

CONTROLLER_INPUTS = ("tau_ref", *SENSED_NAMES)
"""Inputs of every controller: the torque reference [Nm] and the sensed signals."""


class Controller(ABC):
    """Base of the torque controllers (see the module docstring for the protocol)."""

    KIND: ClassVar[int]
    """Compiled law code (:mod:`nsea_control.controllers.layout`)."""
    name: str
    profile: Profile
    current_limit_A: float

    def __post_init__(self) -> None:
        limit = self.current_limit_A
        if not (limit > 0) or math.isnan(limit):
            raise ConfigError(
                "current_limit_A", f"{limit!r} must be positive", "value > 0 [A]", "argument"
            )

    # --- protocol ---------------------------------------------------------------------------
    @property
    def sampled(self) -> bool:
        """``True`` when the controller runs at a rate with zero-order hold."""
        return False

    @property
    def rate_hz(self) -> float | None:
        """Controller rate [Hz] (``None``: continuous)."""
        return None

    @property
    def n_law_states(self) -> int:
        """States of the law itself (integrators, observers)."""
        return 0

    @property
    def n_states(self) -> int:
        """All controller states (the sampled front-end's, then the law's)."""
        return self.n_law_states

    @property
    def continuous(self) -> Controller:
        """The continuous law (itself, or the law a sampled controller samples)."""
        return self

    def sampled_at(
        self, rate_hz: float, derivative_filter_hz: float = 50.0, *,
        rate_estimate: str = "difference",
    ) -> Controller:  # fmt: skip
        """This law run at ``rate_hz`` with zero-order hold (see :class:`Sampled`)."""
        from .sampled import Sampled

        return Sampled(law=self.continuous, rate_hz=rate_hz,
                       derivative_filter_hz=derivative_filter_hz,
                       rate_estimate=rate_estimate)  # fmt: skip

    def with_options(self, **changes: Any) -> Controller:
        """A copy with fields replaced (``current_limit_A=...``, ``profile=...``, ``name=...``)."""
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]

    @abstractmethod
    def _pack_law(self, cf: np.ndarray, blob: Blob) -> None:
        """Write the law's block of the parameter row."""

    def _describe_law(self) -> dict[str, Any]:
        return {}

    def describe(self) -> dict[str, Any]:
        """Flat JSON-serialisable description."""
        return {
            "name": self.name,
            "controller": type(self).__name__,
            "sampled": self.sampled,
            "rate_hz": self.rate_hz,
            "current_limit_A": self.current_limit_A,
            **self._describe_law(),
            "profile": self.profile.describe(),
        }

    # --- compiled form ---------------------------------------------------------------------
    def pack(self, blob: Blob) -> np.ndarray:
        """Parameter row of this controller (floats, :mod:`.layout`), its tables added to
        ``blob``."""
        cf = np.zeros(N_CF)
        cf[CF_KIND] = self.KIND
        cf[CF_LIMIT] = self.current_limit_A
        d = spring_data(self.profile)
        pack_spring(cf, CF_SPRING, d, blob.add(d.table))
        cf[CF_N_LAW] = self.n_law_states
        self._pack_law(cf, blob)
        return cf

    @cached_property
    def _packed(self) -> tuple[np.ndarray, np.ndarray]:
        blob = Blob()
        cf = self.pack(blob)
        return cf, blob.array()

    # --- Python evaluation of the compiled law ---------------------------------------------
    def initial_state(self, y, tau_ref: float) -> np.ndarray:
        """Controller states at the start of a run with sensed signals ``y`` and reference
        (continuous: the law's state; sampled: the filter states, then the law's)."""
        from .kernels import control_start_eval

        cf, blob = self._packed
        out = np.zeros(1 + N_D)
        control_start_eval(cf, blob, np.asarray(y, dtype=float), float(tau_ref), out)
        return out[1 : 1 + self.n_states] if self.sampled else out[: self.n_states]

    def output(self, y, tau_ref: float, z=None) -> tuple[float, np.ndarray]:
        """Continuous law: command [A] and state derivative from sensed ``y`` and reference.

        Examples
        --------
        >>> from nsea_control import Config
        >>> from nsea_control.build import scheduled_controller
        >>> gs = scheduled_controller(Config())
        >>> alpha = float(gs.profile.alpha_of_tau(5.0))
        >>> u, _ = gs.output([alpha, 0.0, 0.0, 0.0, 0.0, 0.0], 5.0)
        >>> round(u * 5.25e-2 * 43, 9)      # equilibrium: g_m n i = tau
        5.0
        """
        from .kernels import control_output_eval

        cf, blob = self._packed
        z0 = 0.0 if z is None or not self.n_states else float(np.asarray(z, dtype=float)[0])
        u, dz = control_output_eval(cf, blob, np.asarray(y, dtype=float), float(tau_ref), z0)
        return float(u), np.array([dz])[: self.n_states]

    def linearize(self, y0, tau_ref0: float, z0=None) -> ct.StateSpace:
        """Small-signal controller at ``(y0, tau_ref0, z0)`` from the compiled law.

        Returns
        -------
        control.StateSpace
            Inputs :data:`CONTROLLER_INPUTS`, output ``u`` [A]; continuous, or discrete with
            ``dt`` the sample period for a sampled controller.
        """
        import control as ct

        nz = self.n_states
        z0 = self.initial_state(y0, tau_ref0) if z0 is None else np.asarray(z0, dtype=float)
        v0 = np.concatenate([z0, [tau_ref0], np.asarray(y0, dtype=float)])

        def f(v):
            z, r, y = v[:nz], v[nz], v[nz + 1 :]
            u, znext = self._step_map(y, r, z)
            return np.concatenate([znext, [u]])

        J = jacobian(f, v0, np.concatenate([np.ones(nz), np.ones(1 + N_Y)]))
        A, B, C, D = J[:nz, :nz], J[:nz, nz:], J[nz:, :nz], J[nz:, nz:]
        dt = 1.0 / self.rate_hz if self.sampled else 0
        return ct.ss(
            A, B, C, D, dt, inputs=list(CONTROLLER_INPUTS), outputs=["u"],
            states=[f"z{j}" for j in range(nz)], name=self.name,
        )  # fmt: skip

    def _step_map(self, y, r, z) -> tuple[float, np.ndarray]:
        """``(u, dz)`` of the continuous law (a sampled controller returns ``(u, z_next)``)."""
        return self.output(y, r, z)
