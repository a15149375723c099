"""The compiled controller dispatch: every law's start, continuous output and sample hook.

The integrator calls these with a controller's parameter row ``c`` (a tuple), the shared blob,
the sensed signals ``y`` (a tuple, the ``Y_*`` order) and the reference ``r``; they dispatch on
the law's ``KIND``. Registering a new law is one branch in each. A compiled C controller
(``KIND_C``, :mod:`nsea_control.codegen`) is called through its hooks' addresses instead. The
``*_eval`` functions are their array forms for Python callers (the controller objects'
``output``, ``sample``, ``initial_state`` and ``linearize``).
"""

from __future__ import annotations

import numpy as np

from .._jit import (
    ROW48,
    call_io_function,
    clip,
    njit,
    njit_inline,
    row_tuple,
    tables_address,
    tuple_from,
    tuple_setitem,
)
from .dob import dob_command, dob_compensation, dob_rate, dob_step
from .estimator import continuous_estimate, sampled_estimate, start_sampled_estimate
from .layout import (
    C_IO_REF,
    C_IO_SIZE,
    C_IO_Y,
    CF_C_SAMPLE,
    CF_C_START,
    CF_KIND,
    CF_LIMIT,
    CF_SAME_SPRING,
    CF_SAMPLED,
    CF_TS,
    D_LAW,
    KIND_C,
    KIND_DOB,
    KIND_LQR,
    KIND_PID,
    N_D,
)
from .lqr import lqr_current
from .pid import pid_current, pid_integrating

__all__ = [
    "D_ZERO",
    "control_output",
    "control_output_eval",
    "control_sample",
    "control_sample_eval",
    "control_start",
    "control_start_eval",
]

D_ZERO = (0.0,) * N_D
"""The sampled states at zero."""
Y_ZERO = (0.0,) * 6
"""Sensed signals at zero (the tuple type of ``y``)."""


@njit_inline
def _saturate(c, u):
    """The command ``u`` [A] clipped at the controller's current limit."""
    return clip(u, c[CF_LIMIT])


@njit_inline
def _call_c(function, y, r, d):
    """A compiled C controller's hook on ``(y, r, d)``: ``(its return value, d after it)``."""
    io = np.zeros(C_IO_SIZE)
    for j in range(N_D):
        io[j] = d[j]
    for j in range(len(y)):
        io[C_IO_Y + j] = y[j]
    io[C_IO_REF] = r
    u = call_io_function(int(function), io.ctypes.data)
    return u, tuple_from(io, d)


@njit_inline
def control_start(c, blob, y, r):
    """``(z, d)``: the continuous law state and the sampled states at the start of a run."""
    d = D_ZERO
    if c[CF_KIND] == KIND_C:
        return 0.0, _call_c(c[CF_C_START], y, r, d)[1]
    if c[CF_SAMPLED] > 0.0:
        d = start_sampled_estimate(c, blob, y, d)
    z = 0.0
    if c[CF_KIND] == KIND_DOB:
        z = -dob_compensation(c, y, 0.0)  # d_hat = 0 at the start
    return z, tuple_setitem(d, D_LAW, z)


@njit_inline
def control_output(c, blob, y, r, z, plant_tk):
    """Continuous controller: ``(u [A], dz)`` with ``z`` the law state (``plant_tk``: the
    plant's spring torque and stiffness now, for the same-spring estimate)."""
    tau_hat, k_hat, rate = continuous_estimate(c, blob, y, plant_tk)
    kind = c[CF_KIND]
    if kind == KIND_LQR:
        return _saturate(c, lqr_current(c, blob, r, tau_hat, k_hat, rate)), 0.0
    if kind == KIND_PID:
        u_raw, e = pid_current(c, r, tau_hat, rate, z)
        return _saturate(c, u_raw), e if pid_integrating(c, u_raw, e) else 0.0
    u = dob_command(c, lqr_current(c, blob, r, tau_hat, k_hat, rate), dob_compensation(c, y, z))
    return u, dob_rate(c, y, z, u, tau_hat)


@njit_inline
def control_sample(c, blob, y, r, d):
    """Sampled controller at a sample instant: ``(u [A], d_next)``, the command to hold."""
    kind = c[CF_KIND]
    if kind == KIND_C:
        return _call_c(c[CF_C_SAMPLE], y, r, d)
    tau_hat, k_hat, rate, d = sampled_estimate(c, blob, y, d)
    if kind == KIND_LQR:
        return _saturate(c, lqr_current(c, blob, r, tau_hat, k_hat, rate)), d
    z = d[D_LAW]
    if kind == KIND_PID:
        u_raw, e = pid_current(c, r, tau_hat, rate, z)
        if pid_integrating(c, u_raw, e):
            z = z + c[CF_TS] * e
        return _saturate(c, u_raw), tuple_setitem(d, D_LAW, z)
    u = dob_command(c, lqr_current(c, blob, r, tau_hat, k_hat, rate), dob_compensation(c, y, z))
    return u, tuple_setitem(d, D_LAW, dob_step(c, y, z, u, tau_hat))


@njit
def control_start_eval(cf, blob, y, r, out):
    """Array form of :func:`control_start`: ``out = [z, *d]``."""
    blob = tables_address(blob)
    c = row_tuple(cf, ROW48)
    z, d = control_start(c, blob, tuple_from(y, Y_ZERO), r)
    out[0] = z
    for j in range(N_D):
        out[1 + j] = d[j]


@njit
def control_output_eval(cf, blob, y, r, z):
    """Array form of :func:`control_output` (the belief evaluated, never shared): ``(u, dz)``."""
    blob = tables_address(blob)
    c = row_tuple(cf, ROW48)
    yt = tuple_from(y, Y_ZERO)
    c = tuple_setitem(c, CF_SAME_SPRING, 0.0)  # estimate from the belief itself
    return control_output(c, blob, yt, r, z, (0.0, 0.0))


@njit
def control_sample_eval(cf, blob, y, r, d):
    """Array form of :func:`control_sample`: returns ``u``, advances the array ``d``."""
    blob = tables_address(blob)
    c = row_tuple(cf, ROW48)
    u, dn = control_sample(c, blob, tuple_from(y, Y_ZERO), r, tuple_from(d, D_ZERO))
    for j in range(N_D):
        d[j] = dn[j]
    return u
