"""The motor with its drive: rotor dynamics (eq 7) and the current the drive delivers.

Rotor, motor side, with the drive's current ``i`` [A], the spring torque reflected through the
gearbox ``tau_gear`` [Nm] and the friction torque ``tau_f`` [Nm]::

    I_m omega' = g_m i - tau_gear - tau_f

The paper's drive is an ideal current source: the current follows the command ``u`` [A] at once,
up to the drive's current limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._jit import njit_inline
from .layout import PF_DRIVE_LIMIT, PF_G_M, PF_INV_I_M

__all__ = ["IdealCurrentSource", "Motor", "drive_current", "rotor_acceleration"]


@dataclass(frozen=True)
class Motor:
    """Motor constants."""

    I_m: float
    """Rotor inertia [kg m^2]."""
    g_m: float
    """Torque constant [Nm/A]."""

    def pack(self, pf) -> None:
        """Write the motor's slots of a plant parameter row."""
        pf[PF_INV_I_M] = 1.0 / self.I_m
        pf[PF_G_M] = self.g_m


@dataclass(frozen=True)
class IdealCurrentSource:
    """Drive that delivers the commanded current at once, clipped to ``current_limit_A``."""

    current_limit_A: float = math.inf
    """Largest current the drive delivers [A] (``inf``: none)."""

    def pack(self, pf) -> None:
        """Write the drive's slots of a plant parameter row."""
        pf[PF_DRIVE_LIMIT] = self.current_limit_A


@njit_inline
def drive_current(p, u):
    """Current [A] delivered for the command ``u`` [A]."""
    limit = p[PF_DRIVE_LIMIT]
    return min(max(u, -limit), limit)


@njit_inline
def rotor_acceleration(p, i, tau_gear, tau_f):
    """``omega'`` [rad/s^2] from current [A], reflected spring torque and friction [Nm]."""
    return (p[PF_G_M] * i - tau_gear - tau_f) * p[PF_INV_I_M]
