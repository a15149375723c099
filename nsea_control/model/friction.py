"""Motor-side friction: viscous, ``tau_f = R_m omega`` (eq 7)."""

from __future__ import annotations

from dataclasses import dataclass

from .._jit import njit_inline
from .layout import PF_R_M

__all__ = ["ViscousFriction", "friction_torque"]


@dataclass(frozen=True)
class ViscousFriction:
    """Viscous friction on the motor side."""

    R_m: float
    """Viscous coefficient [Nms/rad]."""

    def pack(self, pf) -> None:
        """Write the friction's slots of a plant parameter row."""
        pf[PF_R_M] = self.R_m


@njit_inline
def friction_torque(p, omega):
    """Friction torque [Nm] opposing the motor speed ``omega`` [rad/s]."""
    return p[PF_R_M] * omega
