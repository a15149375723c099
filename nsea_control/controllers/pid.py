"""PID torque controller with feed-forward, on the same torque front-end as the LQR laws.

::

    i = K_FF tau_ref + Kp e + Ki integral(e) - Kd tau_hat_dot,    e = tau_ref - tau_hat

The derivative acts on the measured torque rate (no derivative kick on reference steps). The
integrator stops while the command is saturated in the direction of the error (conditional
integration, against wind-up). Continuous: the integral is a state integrated with the plant;
sampled: it advances by ``Ts e`` after each sample's command.

:func:`nsea_control.build.pid_controller` tunes it from the LQR at a design stiffness: ``Kp = N1``,
``Kd = N2``, ``K_FF = N_FF - N1`` (so that without the integrator it is that LQR) and
``Ki = Kp / integral_time_s``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._jit import njit_inline
from ..model.blob import Blob
from ..profile import Profile
from .base import Controller
from .layout import CF_LAW, CF_LIMIT, KIND_PID

__all__ = ["PIDFeedForward", "pid_current", "pid_integrating"]

_KP, _KI, _KD, _KFF = CF_LAW, CF_LAW + 1, CF_LAW + 2, CF_LAW + 3


@njit_inline
def pid_current(c, r, tau_hat, tau_hat_dot, z):
    """Command before saturation [A] and the torque error [Nm]; ``z`` the integral [Nm s]."""
    e = r - tau_hat
    return c[_KFF] * r + c[_KP] * e + c[_KI] * z - c[_KD] * tau_hat_dot, e


@njit_inline
def pid_integrating(c, u, e):
    """Whether the integral runs: not while saturated in the error's direction."""
    limit = c[CF_LIMIT]
    return not ((u >= limit and e > 0.0) or (u <= -limit and e < 0.0))


@dataclass(frozen=True, kw_only=True)
class PIDFeedForward(Controller):
    """PID on the torque error with feed-forward on the reference (see the module docstring).

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import pid_controller
    >>> pid = pid_controller(Config())
    >>> pid.n_states, round(pid.Kp, 4), round(pid.K_FF, 5)
    (1, 4.0511, 0.44297)
    """

    KIND: ClassVar[int] = KIND_PID
    name: str = "pid"
    """Label."""
    profile: Profile
    """The controller's model of the spring."""
    Kp: float
    """Proportional gain [A/Nm]."""
    Ki: float
    """Integral gain [A/(Nm s)]."""
    Kd: float
    """Derivative gain on the torque rate [A s/Nm]."""
    K_FF: float
    """Feed-forward gain on the reference [A/Nm]."""
    current_limit_A: float = np.inf
    """Saturation of the current command [A]."""

    @property
    def n_law_states(self) -> int:
        return 1

    def _pack_law(self, cf, blob: Blob) -> None:
        cf[_KP], cf[_KI], cf[_KD], cf[_KFF] = self.Kp, self.Ki, self.Kd, self.K_FF

    def _describe_law(self) -> dict[str, Any]:
        return {"Kp": self.Kp, "Ki": self.Ki, "Kd": self.Kd, "K_FF": self.K_FF}
