"""The output side: fixed (``q = 0``) or an imposed motion ``q(t)``.

The output enters the motor-side state through the relative angle ``delta = theta - n q``:
``delta' = omega - n q'``. The motion itself is a signal of the run
(:mod:`nsea_control.sim.signals`), delivered as the output angle ``q`` and rate ``q_dot``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .._jit import njit_inline
from .layout import PF_N, PF_OUTPUT

__all__ = ["OUTPUT_FIXED", "OUTPUT_IMPOSED", "FixedOutput", "ImposedMotion", "relative_rate"]

OUTPUT_FIXED = 0
OUTPUT_IMPOSED = 1


@dataclass(frozen=True)
class FixedOutput:
    """The output is clamped: ``q = 0``."""

    def pack(self, pf) -> None:
        """Write the output side's slots of a plant parameter row."""
        pf[PF_OUTPUT] = OUTPUT_FIXED


@dataclass(frozen=True)
class ImposedMotion:
    """The output follows a motion ``q(t)`` given to the simulation as a signal."""

    def pack(self, pf) -> None:
        """Write the output side's slots of a plant parameter row."""
        pf[PF_OUTPUT] = OUTPUT_IMPOSED


@njit_inline
def relative_rate(p, omega, q_dot):
    """``delta' = omega - n q'`` [rad/s]."""
    return omega - p[PF_N] * q_dot
