"""The output side: fixed (``q = 0``), an imposed motion ``q(t)``, or a load.

The output enters the motor-side state through the relative angle ``delta = theta - n q``:
``delta' = omega - n q'``. A fixed or imposed output's motion is a signal of the run
(:mod:`nsea_control.sim.signals`), delivered as the output angle ``q`` and rate ``q_dot``. A load
(:class:`Load`) moves under the spring torque: its angle and speed are states of the model
(``X_Q``, ``X_QD``), and the motion signal is not used::

    q' = q_dot
    J_L q_dot' = tau(alpha) - b_L q_dot - k_env q + tau_d

(``b_L`` viscous damping of the load, ``k_env`` an environment spring about ``q = 0``, a contact,
``tau_d`` a constant disturbance torque on the load). The paper's fixed output is the limit
``J_L -> inf`` of a load (a test checks it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from .._jit import njit_inline, tuple_setitem
from .layout import (
    LOAD_STATE_NAMES,
    LOAD_STATE_UNITS,
    PF_B_L,
    PF_INV_J_L,
    PF_K_ENV,
    PF_N,
    PF_OUTPUT,
    PF_TAU_D,
    X_Q,
    X_QD,
)

__all__ = [
    "OUTPUT_FIXED",
    "OUTPUT_IMPOSED",
    "OUTPUT_LOAD",
    "FixedOutput",
    "ImposedMotion",
    "Load",
    "load_acceleration",
    "output_motion",
    "output_rates",
    "relative_rate",
]

OUTPUT_FIXED = 0
OUTPUT_IMPOSED = 1
OUTPUT_LOAD = 2


@dataclass(frozen=True)
class FixedOutput:
    """The output is clamped: ``q = 0``.

    The simulator holds the output still (a motion given with it is refused); at the model
    level ``q`` and ``q_dot`` stay inputs, as for every output side, so that
    :meth:`~nsea_control.model.ActuatorModel.linearize` has the same inputs whatever the output:
    their columns say what moving the clamp would do, at the operating point ``q = q_dot = 0``."""

    states: ClassVar[tuple[str, ...]] = ()
    units: ClassVar[tuple[str, ...]] = ()

    def pack(self, pf) -> None:
        """Write the output side's slots of a plant parameter row."""
        pf[PF_OUTPUT] = OUTPUT_FIXED

    def rest(self, tau: float, q: float) -> tuple[float, ...]:
        """The output side's states at rest with the spring carrying ``tau`` [Nm] (none)."""
        return ()


@dataclass(frozen=True)
class ImposedMotion:
    """The output follows a motion ``q(t)`` given to the simulation as a signal."""

    states: ClassVar[tuple[str, ...]] = ()
    units: ClassVar[tuple[str, ...]] = ()

    def pack(self, pf) -> None:
        """Write the output side's slots of a plant parameter row."""
        pf[PF_OUTPUT] = OUTPUT_IMPOSED

    def rest(self, tau: float, q: float) -> tuple[float, ...]:
        """The output side's states at rest (none: the motion is a signal)."""
        return ()


@dataclass(frozen=True)
class Load:
    """The output drives a load: inertia, damping, environment stiffness, disturbance torque.

    Examples
    --------
    >>> Load(J_L=0.01, k_env=100.0).rest(5.0, 0.0)   # the environment spring holds 5 Nm
    (0.05, 0.0)
    """

    J_L: float
    """Load inertia [kg m^2], finite and > 0."""
    b_L: float = 0.0
    """Viscous damping of the load [Nms/rad]."""
    k_env: float = 0.0
    """Environment stiffness about ``q = 0`` [Nm/rad] (0: none, a free load)."""
    tau_d: float = 0.0
    """Constant disturbance torque on the load [Nm]."""
    states: ClassVar[tuple[str, ...]] = LOAD_STATE_NAMES
    units: ClassVar[tuple[str, ...]] = LOAD_STATE_UNITS

    def __post_init__(self) -> None:
        if not (math.isfinite(self.J_L) and self.J_L > 0):
            raise ValueError(f"Load.J_L must be finite and positive, got {self.J_L!r}")

    def pack(self, pf) -> None:
        """Write the output side's slots of a plant parameter row."""
        pf[PF_OUTPUT] = OUTPUT_LOAD
        pf[PF_INV_J_L] = 1.0 / self.J_L
        pf[PF_B_L] = self.b_L
        pf[PF_K_ENV] = self.k_env
        pf[PF_TAU_D] = self.tau_d

    def rest(self, tau: float, q: float) -> tuple[float, float]:
        """``(q, q_dot)`` at rest with the spring carrying ``tau`` [Nm]: the environment spring
        holds ``tau + tau_d``; a free load rests only where ``tau + tau_d = 0`` (``q`` kept)."""
        if self.k_env > 0.0:
            return (tau + self.tau_d) / self.k_env, 0.0
        return q, 0.0


@njit_inline
def relative_rate(p, omega, q_dot):
    """``delta' = omega - n q'`` [rad/s]."""
    return omega - p[PF_N] * q_dot


@njit_inline
def output_motion(p, s, q, q_dot):
    """The output's angle [rad] and rate [rad/s] at the state ``s``: a load's states, else the
    motion signal's ``q``, ``q_dot`` (zero for a fixed output)."""
    if p[PF_OUTPUT] == OUTPUT_LOAD:
        return s[X_Q], s[X_QD]
    return q, q_dot


@njit_inline
def load_acceleration(p, tau, q, q_dot):
    """``q_dot'`` [rad/s^2] of the load under the spring torque ``tau`` [Nm]."""
    return (tau - p[PF_B_L] * q_dot - p[PF_K_ENV] * q + p[PF_TAU_D]) * p[PF_INV_J_L]


@njit_inline
def output_rates(p, s, ds, tau):
    """``ds`` with the output side's state rates set (a load's ``q'`` and ``q_dot'``)."""
    if p[PF_OUTPUT] == OUTPUT_LOAD:
        ds = tuple_setitem(ds, X_Q, s[X_QD])
        ds = tuple_setitem(ds, X_QD, load_acceleration(p, tau, s[X_Q], s[X_QD]))
    return ds
