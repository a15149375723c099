"""The gearbox between motor and spring: ratio ``n``, rigid (``alpha = theta/n - q``)."""

from __future__ import annotations

from dataclasses import dataclass

from .._jit import njit_inline
from .layout import PF_INV_N, PF_N

__all__ = ["Gearbox", "deflection", "reflected_torque"]


@dataclass(frozen=True)
class Gearbox:
    """A rigid, lossless gearbox."""

    n: float
    """Gear ratio [-]."""

    def pack(self, pf) -> None:
        """Write the gearbox's slots of a plant parameter row."""
        pf[PF_N] = self.n
        pf[PF_INV_N] = 1.0 / self.n


@njit_inline
def deflection(p, delta):
    """Spring deflection ``alpha`` [rad] from the relative motor angle ``theta - n q`` [rad]."""
    return delta * p[PF_INV_N]


@njit_inline
def reflected_torque(p, tau):
    """Spring torque ``tau`` [Nm] as seen on the motor side [Nm]."""
    return tau * p[PF_INV_N]
