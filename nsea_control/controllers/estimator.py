"""The torque front-end every torque controller shares: what it believes the spring carries.

From the sensed deflection ``alpha`` the controller's own model of the spring (its profile,
normally the plant's) gives the torque estimate ``tau_hat = tau(alpha)`` and the stiffness
estimate ``k_hat = k(alpha)``. The torque-rate estimate is

- continuous: ``tau_hat_dot = k_hat alpha_dot`` from the sensed deflection rate;
- sampled at period ``Ts``: a first-order filtered difference of the torque estimate,
  ``d_j = f d_(j-1) + (1 - f)(tau_hat_j - tau_hat_(j-1))/Ts`` with ``f = exp(-2 pi f_c Ts)``,
  started at rest (``d_0 = k_hat alpha_dot``, ``tau_hat_(-1) = tau_hat_0 - d_0 Ts``);
  or, with the sensed rate (``CF_RATE_SENSED``), ``k_hat alpha_dot`` read at the sample from the
  sensed deflection rate: the sampled state ``[tau, tau_dot]`` that a sampled-data (discrete
  LQR) design feeds back.

At a sample the torque reading carries the torque sensor's noise (``D_TAU_NOISE``, set by the
integrator from the plant's sensors); the rate estimates see it through the difference.

When the belief is the plant's spring and the sensing is exact (``CF_SAME_SPRING``), the
continuous estimates are the plant's own torque and stiffness at that deflection, evaluated once.
"""

from __future__ import annotations

from .._jit import njit_inline, tuple_setitem
from ..model.layout import Y_ALPHA, Y_ALPHA_DOT
from ..model.spring import spring_eval
from .layout import (
    CF_FILTER,
    CF_RATE_SENSED,
    CF_SAME_SPRING,
    CF_SPRING,
    CF_SPRING_C0,
    CF_SPRING_C1,
    CF_SPRING_C2,
    CF_SPRING_LEN,
    CF_SPRING_OFF,
    CF_TS,
    D_RATE,
    D_TAU_NOISE,
    D_TAU_PREV,
)

__all__ = ["belief", "continuous_estimate", "sampled_estimate", "start_sampled_estimate"]


@njit_inline
def belief(c, blob, alpha):
    """The controller's ``(tau_hat [Nm], k_hat [Nm/rad])`` at the deflection ``alpha`` [rad]."""
    return spring_eval(c[CF_SPRING], c[CF_SPRING_C0], c[CF_SPRING_C1], c[CF_SPRING_C2],
                       c[CF_SPRING_OFF], c[CF_SPRING_LEN], blob, alpha)  # fmt: skip


@njit_inline
def continuous_estimate(c, blob, y, plant_tk):
    """``(tau_hat, k_hat, tau_hat_dot)`` of a continuous controller from the sensed ``y``;
    ``plant_tk`` is the plant's ``(tau, k)`` at the same instant."""
    if c[CF_SAME_SPRING] > 0.0:
        tau_hat, k_hat = plant_tk
    else:
        tau_hat, k_hat = belief(c, blob, y[Y_ALPHA])
    return tau_hat, k_hat, k_hat * y[Y_ALPHA_DOT]


@njit_inline
def start_sampled_estimate(c, blob, y, d):
    """The filtered difference started at rest with the current deflection rate."""
    tau_hat, k_hat = belief(c, blob, y[Y_ALPHA])
    d0 = k_hat * y[Y_ALPHA_DOT]
    d = tuple_setitem(d, D_RATE, d0)
    return tuple_setitem(d, D_TAU_PREV, tau_hat - d0 * c[CF_TS])


@njit_inline
def sampled_estimate(c, blob, y, d):
    """``(tau_hat, k_hat, tau_hat_dot, d_next)`` at a sample; ``d`` the sampled states.

    The torque reading is the belief at the sensed deflection plus the sensor noise of this
    sample ``d[D_TAU_NOISE]`` (0 under exact sensing); the stiffness estimate has no noise."""
    tau_hat, k_hat = belief(c, blob, y[Y_ALPHA])
    tau_hat = tau_hat + d[D_TAU_NOISE]
    if c[CF_RATE_SENSED] > 0.0:
        rate = k_hat * y[Y_ALPHA_DOT]
    else:
        f = c[CF_FILTER]
        rate = f * d[D_RATE] + (1.0 - f) * (tau_hat - d[D_TAU_PREV]) / c[CF_TS]
    d = tuple_setitem(d, D_RATE, rate)
    return tau_hat, k_hat, rate, tuple_setitem(d, D_TAU_PREV, tau_hat)
