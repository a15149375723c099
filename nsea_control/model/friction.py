"""Motor-side friction: viscous (eq 7), optionally with Coulomb and Stribeck terms.

The paper's friction is viscous, ``tau_f = R_m omega`` (:class:`ViscousFriction`). The actuator
as built adds Coulomb friction ``tau_c`` and the Stribeck excess ``tau_s - tau_c`` that fades
above the Stribeck speed ``w_s`` (:class:`StribeckFriction`), with the sign of the speed
regularised by a ``tanh`` of velocity scale ``w_eps``::

    tau_f = (tau_c + (tau_s - tau_c) exp(-(omega/w_s)^2)) tanh(omega/w_eps) + R_m omega

What the regularisation changes: there is no true sticking. Below breakaway the rotor creeps at
about ``w_eps artanh(tau/tau_s)`` (a steep viscous law of slope ``tau_s/w_eps`` at rest, which
the RK4 step guard sees as a fast pole ``tau_s/(w_eps I_m)``), and the breakaway torque is the
peak of ``tau_f`` on the creep branch, a little off ``tau_s``
(:meth:`StribeckFriction.breakaway_torque`; within 1 % of ``tau_s`` when ``w_eps`` is small
beside ``w_s`` and ``R_m w_s`` small beside ``tau_s``, e.g. the defaults ``w_eps = w_s/50``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import ROW56, njit, njit_inline, row_tuple
from .layout import N_PF, PF_FRICTION, PF_INV_W_EPS, PF_INV_W_S, PF_R_M, PF_TAU_C, PF_TAU_SC

__all__ = [
    "FRICTION_STRIBECK",
    "FRICTION_VISCOUS",
    "StribeckFriction",
    "ViscousFriction",
    "friction_curve",
    "friction_torque",
]

FRICTION_VISCOUS = 0
FRICTION_STRIBECK = 1


@dataclass(frozen=True)
class ViscousFriction:
    """Viscous friction on the motor side."""

    R_m: float
    """Viscous coefficient [Nms/rad]."""

    def pack(self, pf) -> None:
        """Write the friction's slots of a plant parameter row."""
        pf[PF_R_M] = self.R_m
        pf[PF_FRICTION] = FRICTION_VISCOUS


@dataclass(frozen=True)
class StribeckFriction:
    """Viscous, Coulomb and Stribeck friction on the motor side, sign-regularised (see the
    module docstring).

    Examples
    --------
    >>> f = StribeckFriction(R_m=1.5e-4, tau_c=0.02, tau_s=0.03, w_s=1.0, w_eps=0.02)
    >>> abs(f.breakaway_torque() / f.tau_s - 1) < 0.01
    True
    """

    R_m: float
    """Viscous coefficient [Nms/rad]."""
    tau_c: float
    """Coulomb torque [Nm]."""
    tau_s: float
    """Static (breakaway) torque of the unregularised law [Nm], ``>= tau_c``."""
    w_s: float
    """Stribeck speed [rad/s]."""
    w_eps: float
    """Velocity scale of the sign regularisation [rad/s]."""

    def pack(self, pf) -> None:
        """Write the friction's slots of a plant parameter row."""
        pf[PF_R_M] = self.R_m
        pf[PF_FRICTION] = FRICTION_STRIBECK
        pf[PF_TAU_C] = self.tau_c
        pf[PF_TAU_SC] = self.tau_s - self.tau_c
        pf[PF_INV_W_S] = 1.0 / self.w_s
        pf[PF_INV_W_EPS] = 1.0 / self.w_eps

    def torque(self, omega) -> np.ndarray:
        """Friction torque [Nm] at motor speeds ``omega`` [rad/s] (the compiled law)."""
        return friction_curve(self, omega)

    def breakaway_torque(self) -> float:
        """The largest torque the regularised law holds on its creep branch [Nm]: the peak of
        ``tau_f(omega)`` for ``0 <= omega <= w_s`` (with no Stribeck drop, ``tau_f(w_s)``).

        A motor torque ramped slowly past it breaks the rotor away (a test holds the two
        together)."""
        w = np.linspace(0.0, self.w_s, 4001)
        f = self.torque(w)
        j = int(np.argmax(f))
        if 0 < j < w.size - 1:  # refine the peak by golden-section search
            from scipy.optimize import minimize_scalar

            res = minimize_scalar(lambda v: -float(self.torque(np.array([v]))[0]),
                                  bounds=(w[j - 1], w[j + 1]), method="bounded",
                                  options={"xatol": 1e-12 * self.w_s})  # fmt: skip
            return float(-res.fun)
        return float(f[j])


@njit_inline
def friction_torque(p, omega):
    """Friction torque [Nm] opposing the motor speed ``omega`` [rad/s]."""
    viscous = p[PF_R_M] * omega
    if p[PF_FRICTION] == FRICTION_VISCOUS:
        return viscous
    v = omega * p[PF_INV_W_S]
    static = p[PF_TAU_C] + p[PF_TAU_SC] * math.exp(-v * v)
    return static * _tanh(omega * p[PF_INV_W_EPS]) + viscous


@njit_inline
def _tanh(x):
    """``tanh(x)`` as ``1 - 2/(exp(2x) + 1)``: one exponential, about a third of the cost of
    ``math.tanh`` in compiled code; exact at 0 and +-1 in the tails, within 1e-16 absolute
    elsewhere. The exponent is capped at 40 (where the result is already 1.0 to the last bit)
    so that no overflow occurs, interpreted or compiled."""
    return 1.0 - 2.0 / (math.exp(min(2.0 * x, 40.0)) + 1.0)


@njit
def _friction_eval(pf, omega, out):
    p = row_tuple(pf, ROW56)
    for j in range(omega.size):
        out[j] = friction_torque(p, omega[j])


def friction_curve(component, omega) -> np.ndarray:
    """The compiled friction law of a friction component at speeds ``omega`` [rad/s]."""
    pf = np.zeros(N_PF)
    component.pack(pf)
    w = np.ascontiguousarray(np.atleast_1d(np.asarray(omega, dtype=float)).ravel())
    out = np.empty_like(w)
    _friction_eval(pf, w, out)
    return out.reshape(np.shape(omega))
