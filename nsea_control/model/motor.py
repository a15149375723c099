"""The motor with its drive: rotor dynamics (eq 7), and the current the drive delivers.

Rotor, motor side, with the winding current ``i`` [A], the spring torque reflected through the
gearbox ``tau_gear`` [Nm] and the friction torque ``tau_f`` [Nm]::

    I_m omega' = g_m i - tau_gear - tau_f

The paper's drive is an ideal current source (:class:`IdealCurrentSource`): the current follows
the command ``u`` [A] at once, up to the drive's current limit. The actuator as built has motor
electrics and a current loop on them (:class:`CurrentLoopDrive`)::

    L i' = v - R_w i - k_e omega            (k_e = g_m in SI units)
    e = clip(u, +-i_max) - i
    v = clip(K_p e + xi, +-V_bus)           (averaged PWM: the bridge's output voltage)
    xi <- xi + K_i T_d e                    (at the loop's samples, period T_d)

with conditional integration (``xi`` holds while the voltage is saturated in the direction of
the error: no wind-up). The gains cancel the winding's pole, ``K_p = 2 pi f_c L`` and
``K_i = 2 pi f_c R_w``, so the closed current loop is first order of bandwidth ``f_c``. The
voltage is held between the loop's samples (zero-order hold); the integrator takes the samples
(:mod:`nsea_control.sim.integrator`). Everything that needs the loop without its sampling
(rest states, linearisation, the step guard) reads the same law in continuous time,
``xi' = K_i e``: the limit of a fast loop, which has the same rest states. Back-EMF limits the
current at speed: the no-load speed is ``V_bus / k_e``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

from .._jit import clip, njit_inline, tuple_setitem
from .layout import (
    DRIVE_STATE_NAMES,
    DRIVE_STATE_UNITS,
    PF_DRIVE,
    PF_DRIVE_LIMIT,
    PF_DRIVE_TS,
    PF_G_M,
    PF_INV_I_M,
    PF_INV_L,
    PF_K_E,
    PF_KI,
    PF_KP,
    PF_R_W,
    PF_V_BUS,
    PF_X_I,
)

__all__ = [
    "DRIVE_CURRENT_LOOP",
    "DRIVE_IDEAL",
    "CurrentLoopDrive",
    "IdealCurrentSource",
    "Motor",
    "drive_current",
    "drive_rates",
    "drive_sample",
    "rotor_acceleration",
]

DRIVE_IDEAL = 0
DRIVE_CURRENT_LOOP = 1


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
    states: ClassVar[tuple[str, ...]] = ()
    units: ClassVar[tuple[str, ...]] = ()

    def pack(self, pf) -> None:
        """Write the drive's slots of a plant parameter row."""
        pf[PF_DRIVE] = DRIVE_IDEAL
        pf[PF_DRIVE_LIMIT] = self.current_limit_A

    def rest(self, i: float, omega: float) -> tuple[float, ...]:
        """The drive's states at rest (none)."""
        return ()

    def unlimited(self) -> IdealCurrentSource:
        """The drive without its current limit."""
        return IdealCurrentSource()


@dataclass(frozen=True)
class CurrentLoopDrive:
    """Motor electrics driven by a sampled PI current loop with a voltage limit (see the module
    docstring).

    Examples
    --------
    >>> d = CurrentLoopDrive(R_w=0.3, L=2e-4, k_e=0.0525, V_bus=24.0, bandwidth_hz=1000.0)
    >>> round(d.K_p, 4), round(d.K_i, 1), round(d.no_load_speed, 1)
    (1.2566, 1885.0, 457.1)
    """

    R_w: float
    """Winding resistance [Ohm]."""
    L: float
    """Winding inductance [H]."""
    k_e: float
    """Back-EMF constant [V s/rad] (the torque constant in SI units)."""
    V_bus: float
    """Bus voltage [V]: the drive's output saturates at ``+-V_bus`` (``inf``: never)."""
    rate_hz: float = 10_000.0
    """Sample rate of the current loop [Hz]."""
    bandwidth_hz: float = 1000.0
    """Bandwidth of the closed current loop the gains are set for [Hz]."""
    current_limit_A: float = math.inf
    """Largest current the drive is commanded [A] (``inf``: none)."""
    states: ClassVar[tuple[str, ...]] = DRIVE_STATE_NAMES
    units: ClassVar[tuple[str, ...]] = DRIVE_STATE_UNITS

    def __post_init__(self) -> None:
        for name in ("R_w", "L", "k_e", "V_bus", "rate_hz", "bandwidth_hz", "current_limit_A"):
            value = getattr(self, name)
            if not value > 0 or (math.isinf(value) and name not in ("current_limit_A", "V_bus")):
                raise ValueError(f"CurrentLoopDrive.{name} must be positive and finite, "
                                 f"got {value!r}")  # fmt: skip

    @property
    def K_p(self) -> float:
        """Proportional gain [V/A]."""
        return 2.0 * math.pi * self.bandwidth_hz * self.L

    @property
    def K_i(self) -> float:
        """Integral gain [V/(A s)]."""
        return 2.0 * math.pi * self.bandwidth_hz * self.R_w

    @property
    def Ts(self) -> float:
        """Sample period of the current loop [s]."""
        return 1.0 / self.rate_hz

    @property
    def no_load_speed(self) -> float:
        """Motor speed at which the back-EMF takes the whole bus voltage [rad/s]."""
        return self.V_bus / self.k_e

    @property
    def stall_current(self) -> float:
        """Largest current the bus drives through the winding at rest [A]."""
        return self.V_bus / self.R_w

    def pack(self, pf) -> None:
        """Write the drive's slots of a plant parameter row (the slot of its states is the
        model's: :meth:`~nsea_control.model.ActuatorModel.pack`)."""
        pf[PF_DRIVE] = DRIVE_CURRENT_LOOP
        pf[PF_DRIVE_LIMIT] = self.current_limit_A
        pf[PF_INV_L] = 1.0 / self.L
        pf[PF_R_W] = self.R_w
        pf[PF_K_E] = self.k_e
        pf[PF_V_BUS] = self.V_bus
        pf[PF_KP] = self.K_p
        pf[PF_KI] = self.K_i
        pf[PF_DRIVE_TS] = self.Ts

    def unlimited(self) -> CurrentLoopDrive:
        """The drive without its current and voltage limits (the loop the small-signal analysis
        linearises: saturation is a large-signal effect)."""
        return dataclasses.replace(self, V_bus=math.inf, current_limit_A=math.inf)

    def rest(self, i: float, omega: float) -> tuple[float, float]:
        """``(i, xi)`` at rest carrying the current ``i`` [A] at speed ``omega`` [rad/s]: no
        error, the integral holds the winding's voltage."""
        return i, self.R_w * i + self.k_e * omega


@njit_inline
def drive_current(p, s, u):
    """Current [A] in the winding for the command ``u`` [A] at the state ``s``."""
    if p[PF_DRIVE] == DRIVE_IDEAL:
        return clip(u, p[PF_DRIVE_LIMIT])
    return s[int(p[PF_X_I])]


@njit_inline
def _pi(p, s, u):
    """``(v, e, integrating)`` of the current loop at the state ``s`` for the command ``u``."""
    j = int(p[PF_X_I])
    e = clip(u, p[PF_DRIVE_LIMIT]) - s[j]
    v_raw = p[PF_KP] * e + s[j + 1]
    v_bus = p[PF_V_BUS]
    wound = (v_raw > v_bus and e > 0.0) or (v_raw < -v_bus and e < 0.0)
    return clip(v_raw, v_bus), e, not wound


@njit_inline
def drive_rates(p, s, ds, u, omega, held):
    """``(ds, v)``: ``ds`` with the drive's state rates set, and the winding voltage [V] (NaN
    for an ideal current source). ``held = (sampled, v)``: the loop's held voltage when it is
    sampled, else the loop runs in continuous time."""
    if p[PF_DRIVE] == DRIVE_IDEAL:
        return ds, math.nan
    j = int(p[PF_X_I])
    if held[0]:
        v, dxi = held[1], 0.0
    else:
        v, e, integrating = _pi(p, s, u)
        dxi = p[PF_KI] * e if integrating else 0.0
    di = (v - p[PF_R_W] * s[j] - p[PF_K_E] * omega) * p[PF_INV_L]
    return tuple_setitem(tuple_setitem(ds, j, di), j + 1, dxi), v


@njit_inline
def drive_sample(p, s, u):
    """The current loop's sample at the state ``s`` for the command ``u`` [A]: ``(v, s)``, the
    voltage to hold [V] and the state with the loop's integral advanced over the sample."""
    v, e, integrating = _pi(p, s, u)
    j = int(p[PF_X_I])
    if integrating:
        s = tuple_setitem(s, j + 1, s[j + 1] + p[PF_KI] * p[PF_DRIVE_TS] * e)
    return v, s


@njit_inline
def rotor_acceleration(p, i, tau_gear, tau_f):
    """``omega'`` [rad/s^2] from current [A], reflected spring torque and friction [Nm].

    Written as ``(g_m/I_m) i - (tau_gear + tau_f)/I_m`` (products of row slots are hoisted out
    of the step loop): the current, the last value of the loop to arrive, passes one product and
    one difference, not two differences and two products."""
    return (p[PF_G_M] * p[PF_INV_I_M]) * i - (tau_gear + tau_f) * p[PF_INV_I_M]
