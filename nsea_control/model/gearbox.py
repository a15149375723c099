"""The gearbox between motor and spring: ratio ``n``, optionally lossy and with backlash.

The paper's gearbox is rigid and lossless: the spring deflection is ``alpha = delta/n`` with
``delta = theta - n q``, and the spring torque ``tau`` reaches the motor as ``tau/n``. The
actuator as built (SPEC section 7) adds, each off by default:

Efficiency ``0 < eta <= 1``. The torque the motor feels depends on which way power flows through
the gear: motor driving the spring (``tau omega > 0``) the motor supplies ``tau/(n eta)``, the
spring driving the motor back (``tau omega < 0``) it receives ``tau eta/n``. The switch is
regularised on the motor speed (the gear's input speed against its housing; with the output fixed
this is ``delta'``) with a ``tanh`` of speed scale ``w_eps``, ``t = sign(tau) tanh(omega/w_eps)``::

    tau_gear = (tau/n) (1 + a t + b t^2),   a = (1/eta - eta)/2,   b = (1/eta + eta)/2 - 1

which is ``tau/(n eta)`` at ``t = 1`` and ``tau eta/n`` at ``t = -1``. The gear's loss, the
difference of the two powers, ``P_loss = tau_gear omega - tau omega/n``, is never negative (``a t
+ b t^2`` has the sign of ``t``, since ``b < a``). What the regularisation changes: below about
``w_eps`` the gear is between lossless (at rest: the rest states of a lossless gear are kept) and
its full loss, so at rest the loss adds a steep viscous term ``a |tau|/(n w_eps)`` on the motor
(a pole ``a |tau|/(n w_eps I_m)`` the RK4 step guard sees), and there is no true self-locking:
a back-driven gear creeps. The speed is the motor's, not ``delta'``: with a moving output the
power through the gear is ``tau omega/n``, and only that keeps the loss non-negative. ``|tau|``
makes the law continuous but not differentiable in ``tau`` at ``tau = 0`` while moving
(Lipschitz, which fixed-step RK4 integrates at a lower local order only on that step).

Backlash of total width ``b_l`` [rad, output side] between the gear output and the spring, whose
input is massless: the spring deflection is the dead zone of the gear-side deflection
``alpha_g = delta/n``::

    alpha = alpha_g - (b_l/2) sign(alpha_g)   for |alpha_g| > b_l/2,   0 inside

so the spring torque is ``tau(alpha)``: zero inside the gap, and the spring's stiffness outside.
The map is continuous (a massless input has no impact), with a kink at the contact: the right-hand
side stays Lipschitz, and RK4 loses order only on the steps that cross a contact (no smoothing is
applied, so the gap is exact). The encoders measure ``theta/n - q = alpha_g``, the gap included:
the controller's sensed deflection is ``alpha_g`` (:func:`deflection`), so backlash fools its
torque estimate, as on the hardware.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jit import njit_inline
from .friction import _tanh
from .layout import (
    PF_BACKLASH_HALF,
    PF_GEAR_INV_W_EPS,
    PF_GEAR_LOSS_1,
    PF_GEAR_LOSS_2,
    PF_INV_N,
    PF_N,
)

__all__ = ["Gearbox", "deflection", "reflected_torque", "spring_deflection"]


@dataclass(frozen=True)
class Gearbox:
    """The gearbox: ratio, efficiency and backlash (rigid and lossless by default).

    Examples
    --------
    >>> g = Gearbox(n=43.0, backlash=0.02)
    >>> g.input_deflection(np.array([-0.1, 0.0, 0.1])).round(3).tolist()
    [-0.11, 0.0, 0.11]
    """

    n: float
    """Gear ratio [-]."""
    efficiency: float = 1.0
    """Efficiency ``eta`` in each direction of power flow, ``0 < eta <= 1`` [-] (1: lossless)."""
    w_eps: float = 0.1
    """Motor-speed scale of the power-flow regularisation [rad/s] (used when ``eta < 1``)."""
    backlash: float = 0.0
    """Total width of the backlash at the output [rad] (0: none)."""

    def __post_init__(self) -> None:
        if not 0.0 < self.efficiency <= 1.0:
            raise ValueError(f"Gearbox.efficiency must be in (0, 1], got {self.efficiency!r}")
        if not self.w_eps > 0.0:
            raise ValueError(f"Gearbox.w_eps must be positive, got {self.w_eps!r}")
        if not self.backlash >= 0.0:
            raise ValueError(f"Gearbox.backlash must be >= 0, got {self.backlash!r}")

    def pack(self, pf) -> None:
        """Write the gearbox's slots of a plant parameter row."""
        eta = self.efficiency
        pf[PF_N] = self.n
        pf[PF_INV_N] = 1.0 / self.n
        pf[PF_GEAR_LOSS_1] = 0.5 * (1.0 / eta - eta)
        pf[PF_GEAR_LOSS_2] = 0.5 * (1.0 / eta + eta) - 1.0
        pf[PF_GEAR_INV_W_EPS] = 1.0 / self.w_eps
        pf[PF_BACKLASH_HALF] = 0.5 * self.backlash

    def input_deflection(self, alpha) -> np.ndarray:
        """Gear-side deflection ``alpha_g`` [rad] at which the spring is deflected by ``alpha``
        [rad]: ``alpha + (b_l/2) sign(alpha)`` (the middle of the gap at ``alpha = 0``)."""
        alpha = np.asarray(alpha, dtype=float)
        return alpha + 0.5 * self.backlash * np.sign(alpha)

    def input_range(self, alpha_min: float, alpha_max: float) -> tuple[float, float]:
        """The gear-side deflections [rad] that keep the spring in ``[alpha_min, alpha_max]``."""
        h = 0.5 * self.backlash
        return alpha_min - h, alpha_max + h


@njit_inline
def deflection(p, delta):
    """Gear-side deflection ``alpha_g = delta/n`` [rad] from the relative motor angle ``delta =
    theta - n q`` [rad]: what the encoders measure, ``theta/n - q`` (the backlash included)."""
    return delta * p[PF_INV_N]


@njit_inline
def spring_deflection(p, delta):
    """Spring deflection ``alpha`` [rad]: the dead zone of :func:`deflection` (backlash)."""
    alpha = delta * p[PF_INV_N]
    h = p[PF_BACKLASH_HALF]
    if h == 0.0:
        return alpha
    if alpha > h:
        return alpha - h
    if alpha < -h:
        return alpha + h
    return 0.0


@njit_inline
def reflected_torque(p, tau, omega):
    """Spring torque ``tau`` [Nm] as the motor feels it [Nm] at motor speed ``omega`` [rad/s]:
    ``tau/n`` through a lossless gear, else with the loss of the power flow's direction."""
    a = p[PF_GEAR_LOSS_1]
    if a == 0.0:
        return tau * p[PF_INV_N]
    t = _tanh(omega * p[PF_GEAR_INV_W_EPS])
    return (tau + a * abs(tau) * t + p[PF_GEAR_LOSS_2] * tau * (t * t)) * p[PF_INV_N]
