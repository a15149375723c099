"""The closed loop of plant and controller: one compiled derivative for every path.

:func:`closed_loop_derivative` is what the batch integrator evaluates at every RK4 stage, what the
scipy reference integrates, what the equilibrium solver zeroes and what the step guard
linearises: the plant's right-hand side (:func:`~nsea_control.model.actuator.plant_rhs`, in
its two halves: the spring, then the dynamics) driven by the controller's command
(:func:`~nsea_control.controllers.kernels.control_output` when continuous, the held command when
sampled). The stacked state is a tuple: the plant's states first, the continuous
law's state second to last (advanced only when the controller is continuous).
"""

from __future__ import annotations

import numpy as np

from .._jit import (
    ROW48,
    njit,
    njit_inline,
    padded_tuple,
    row_tuple,
    state_template,
    tables_address,
    tuple_setitem,
)
from ..controllers.kernels import control_output
from ..model.actuator import plant_dynamics, plant_spring
from ..model.output import output_motion
from ..model.sensors import exact_rows, sense

__all__ = ["closed_loop_batch", "closed_loop_derivative", "closed_loop_rows"]


@njit_inline
def closed_loop_derivative(p, c, blob, s, r, q, q_dot, hold):
    """``(ds, tau, i, u, y, q, q_dot)`` at state ``s`` for reference ``r`` [Nm], the motion
    signal at ``q``, ``q_dot``; ``hold = (sampled, held command)``: a sampled controller's
    command is held.

    ``tau`` is the spring torque [Nm], ``i`` the current delivered [A], ``u`` the command [A],
    ``y`` the sensed signals, ``q``, ``q_dot`` the output's angle and rate (a load's states, else
    the signal's).
    """
    q, q_dot = output_motion(p, s, q, q_dot)
    y = sense(p, s, q, q_dot)
    zi = len(s) - 2
    spring = plant_spring(p, blob, s)  # shared with a controller that believes this spring
    if hold[0]:
        u, dz = hold[1], 0.0
    else:
        u, dz = control_output(c, blob, y, r, s[zi], spring)
    ds, i = plant_dynamics(p, s, u, q_dot, spring)
    return tuple_setitem(ds, zi, dz), spring[0], i, u, y, q, q_dot


@njit
def closed_loop_batch(pf, cf, blob, X, Z, signals, hold, template, DS, OUT):
    """Array form for Python callers, one closed-loop evaluation per row.

    Parameters: the rows ``pf``, ``cf``, the blob, plant states ``X`` (m, n_x), law states ``Z``
    (m,), ``signals`` (m, 3) = ``(tau_ref, q, q_dot)``, ``hold = (sampled, held command)``, the
    state template; fills ``DS`` (m, n_x + 1) with ``[dx, dz]`` and ``OUT`` (m, 5) with
    ``(tau, i, u, q, q_dot)``.
    """
    blob = tables_address(blob)
    p, c = row_tuple(pf, ROW48), row_tuple(cf, ROW48)
    n = X.shape[1]
    zi = len(template) - 2
    for row in range(X.shape[0]):
        s = tuple_setitem(padded_tuple(X[row], n, template), zi, Z[row])
        r, q, q_dot = signals[row, 0], signals[row, 1], signals[row, 2]
        ds, tau, i, u, _, q, q_dot = closed_loop_derivative(p, c, blob, s, r, q, q_dot, hold)
        for j in range(n):
            DS[row, j] = ds[j]
        DS[row, n] = ds[zi]
        OUT[row, 0], OUT[row, 1], OUT[row, 2] = tau, i, u
        OUT[row, 3], OUT[row, 4] = q, q_dot


@njit
def closed_loop_scenarios(pf, cf, blob, X, signals, template, DS):
    """Plant derivatives ``DS`` (m, n_x) of ``m`` scenarios, each with its own rows ``pf[j]``,
    ``cf[j]`` (continuous law, law state zero) at state ``X[j]`` and ``signals[j] = (tau_ref, q,
    q_dot)``: the batch form the equilibrium solver iterates on."""
    blob = tables_address(blob)
    n = X.shape[1]
    for row in range(X.shape[0]):
        p, c = row_tuple(pf[row], ROW48), row_tuple(cf[row], ROW48)
        s = padded_tuple(X[row], n, template)
        ds, _, _, _, _, _, _ = closed_loop_derivative(p, c, blob, s, signals[row, 0],
                                                      signals[row, 1], signals[row, 2],
                                                      (False, 0.0))  # fmt: skip
        for j in range(n):
            DS[row, j] = ds[j]


def closed_loop_rows(model, controller, X, Z, signals, *, held=None):
    """Closed-loop derivatives ``(DS, OUT)`` at the rows ``X`` (see :func:`closed_loop_batch`);
    ``held``: the held command of a sampled controller (``None``: its continuous law runs).

    The encoders are read exactly here (the linearised loop and the rest state: quantisation
    linearises to identity)."""
    from ..model import Blob

    blob = Blob()
    pf = exact_rows(model.pack(blob))
    cf = (controller if held is not None else controller.continuous).pack(blob)
    X = np.ascontiguousarray(X, dtype=float)
    m = X.shape[0]
    DS, OUT = np.zeros((m, X.shape[1] + 1)), np.zeros((m, 5))
    hold = (held is not None, 0.0 if held is None else float(held))
    closed_loop_batch(pf, cf, blob.array(), X, np.ascontiguousarray(Z, dtype=float),
                      np.ascontiguousarray(signals, dtype=float), hold,
                      state_template(model.n_states), DS, OUT)  # fmt: skip
    return DS, OUT
