"""What a controller sees: the sensed signals (exact sensing in the paper's model).

Exact sensing passes the physical deflection and speeds; encoder quantisation, noise and delay
(the actuator as built) replace this component, never the controller's code.
"""

from __future__ import annotations

from dataclasses import dataclass

from .._jit import njit_inline
from .gearbox import deflection
from .layout import PF_INV_N, PF_N, X_DELTA, X_OMEGA

__all__ = ["ExactSensing", "sense"]


@dataclass(frozen=True)
class ExactSensing:
    """The controller reads the physical deflection, its rate and the speeds."""

    def pack(self, pf) -> None:
        """Exact sensing has no parameters."""


@njit_inline
def sense(p, s, q, q_dot):
    """The sensed signals ``(alpha, alpha_dot, omega, theta, q, q_dot)`` (the ``Y_*`` order) of
    the state ``s`` with the output at ``q`` [rad], ``q_dot`` [rad/s]."""
    omega = s[X_OMEGA]
    return (deflection(p, s[X_DELTA]), omega * p[PF_INV_N] - q_dot, omega,
            s[X_DELTA] + p[PF_N] * q, q, q_dot)  # fmt: skip
