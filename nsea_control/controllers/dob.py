"""Disturbance observer (DOB) on the motor side, around an LQR torque law.

The nominal motor model ``I_n omega' + R_n omega = g_n i - tau/n_n + d`` gives the disturbance
torque at the motor ``d`` [Nm]; the observer filters its inverse through a first-order Q-filter
``Q(s) = 1/(tau_q s + 1)``, ``tau_q = 1/(2 pi f_q)``::

    d_hat = Q(s) [I_n s omega + R_n omega - g_n i + tau_hat/n_n]

realised with one state ``xi`` and no derivative of the speed (``d_hat = xi + (I_n/tau_q) omega``)::

    xi' = -xi/tau_q + (R_n omega - g_n i + tau_hat/n_n)/tau_q - (I_n/tau_q^2) omega

and the command is the inner law's minus the compensation: ``i = i_LQR - d_hat/g_n``. The speed
is the sensed motor speed, ``i`` the (saturated) command itself. Sampled, the filter is
discretised exactly for inputs held over a sample (``xi_(j+1) = p xi_j + (1 - p) tau_q xi'_in``,
``p = exp(-Ts/tau_q)``). Everything the DOB cannot tell from the nominal model (friction, load
torque, a wrong inertia, a spring that differs from the controller's profile) is compensated
below ``f_q``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._jit import clip, njit_inline
from ..exceptions import ConfigError
from ..model.blob import Blob
from ..model.layout import Y_OMEGA
from ..profile import Profile
from .base import Controller
from .layout import CF_LIMIT, CF_TS, KIND_DOB
from .lqr import LQR_END, FixedGainLQR, GainScheduledLQR

__all__ = ["DisturbanceObserver", "dob_command", "dob_compensation", "dob_rate", "dob_step"]

_TAU_Q, _I_N, _R_N, _G_N, _INV_N = LQR_END, LQR_END + 1, LQR_END + 2, LQR_END + 3, LQR_END + 4


@njit_inline
def dob_compensation(c, y, xi):
    """Disturbance estimate ``d_hat`` [Nm] from the filter state and the sensed speed."""
    return xi + c[_I_N] / c[_TAU_Q] * y[Y_OMEGA]


@njit_inline
def dob_rate(c, y, xi, u, tau_hat):
    """``xi'`` of the filter for the applied command ``u`` [A]."""
    tq = c[_TAU_Q]
    omega = y[Y_OMEGA]
    v = c[_R_N] * omega - c[_G_N] * u + tau_hat * c[_INV_N]
    return (v - xi) / tq - c[_I_N] / (tq * tq) * omega


@njit_inline
def dob_step(c, y, xi, u, tau_hat):
    """The filter state after one sample with the held command ``u`` [A] (exact for held
    inputs)."""
    tq = c[_TAU_Q]
    return xi + (1.0 - math.exp(-c[CF_TS] / tq)) * tq * dob_rate(c, y, xi, u, tau_hat)


@njit_inline
def dob_command(c, u_inner, d_hat):
    """Inner command minus the compensation, saturated [A]."""
    return clip(u_inner - d_hat / c[_G_N], c[CF_LIMIT])


@dataclass(frozen=True, kw_only=True)
class DisturbanceObserver(Controller):
    """An LQR law with a motor-side disturbance observer (see the module docstring).

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import dob_controller
    >>> dob = dob_controller(Config(), cutoff_hz=30.0)
    >>> dob.name, dob.n_states, dob.inner.name
    ('dob', 1, 'gs')
    """

    KIND: ClassVar[int] = KIND_DOB
    name: str = "dob"
    """Label."""
    inner: GainScheduledLQR | FixedGainLQR
    """The torque law whose command the observer corrects."""
    cutoff_hz: float
    """Cut-off of the Q-filter [Hz]."""
    I_m: float
    """Nominal rotor inertia [kg m^2]."""
    R_m: float
    """Nominal motor-side viscous friction [Nms/rad]."""
    g_m: float
    """Nominal torque constant [Nm/A]."""
    n: float
    """Nominal gear ratio [-]."""
    current_limit_A: float = np.inf
    """Saturation of the current command [A]."""

    def __post_init__(self) -> None:
        if not self.cutoff_hz > 0 or math.isinf(self.cutoff_hz):
            raise ConfigError("cutoff_hz", f"{self.cutoff_hz!r} must be positive and finite",
                              "value > 0 [Hz]", "argument")  # fmt: skip
        super().__post_init__()

    @property
    def profile(self) -> Profile:  # type: ignore[override]
        return self.inner.profile

    @property
    def n_law_states(self) -> int:
        return 1

    def _pack_law(self, cf, blob: Blob) -> None:
        self.inner._pack_law(cf, blob)
        cf[_TAU_Q] = 1.0 / (2.0 * math.pi * self.cutoff_hz)
        cf[_I_N], cf[_R_N], cf[_G_N], cf[_INV_N] = self.I_m, self.R_m, self.g_m, 1.0 / self.n

    def _describe_law(self) -> dict[str, Any]:
        return {"inner": self.inner.describe(), "cutoff_hz": self.cutoff_hz,
                "I_m": self.I_m, "R_m": self.R_m, "g_m": self.g_m, "n": self.n}  # fmt: skip
