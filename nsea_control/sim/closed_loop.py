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
    ROW56,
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
from ..model.motor import drive_sample
from ..model.output import output_motion
from ..model.sensors import exact_rows, sense

__all__ = [
    "closed_loop_batch",
    "closed_loop_derivative",
    "closed_loop_packed",
    "closed_loop_rows",
    "closed_loop_scenarios",
    "drive_sample_row",
    "loop_command",
]


@njit_inline
def loop_command(p, c, blob, s, r, q, q_dot, hold):
    """``(u, dz, y, spring, q, q_dot)``: the controller's command [A] and law-state rate at the
    state ``s`` (see :func:`closed_loop_derivative`), with what it was formed from."""
    q, q_dot = output_motion(p, s, q, q_dot)
    y = sense(p, s, q, q_dot)
    spring = plant_spring(p, blob, s)  # shared with a controller that believes this spring
    if hold[0]:
        u, dz = hold[1], 0.0
    else:
        u, dz = control_output(c, blob, y, r, s[len(s) - 2], spring)
    return u, dz, y, spring, q, q_dot


@njit_inline
def closed_loop_derivative(p, c, blob, s, r, q, q_dot, hold):
    """``(ds, tau, i, u, y, q, q_dot, v)`` at state ``s`` for reference ``r`` [Nm], the motion
    signal at ``q``, ``q_dot``; ``hold = (sampled, held command, drive sampled, held
    voltage)``: a sampled controller's command is held, and so is a sampled current loop's
    voltage (else the loop runs in continuous time).

    ``tau`` is the spring torque [Nm], ``i`` the winding current [A], ``u`` the command [A],
    ``y`` the sensed signals, ``q``, ``q_dot`` the output's angle and rate (a load's states, else
    the signal's), ``v`` the winding voltage [V] (NaN for an ideal current source).
    """
    u, dz, y, spring, q, q_dot = loop_command(p, c, blob, s, r, q, q_dot, hold)
    ds, i, v = plant_dynamics(p, s, u, q_dot, spring, (hold[2], hold[3]))
    return tuple_setitem(ds, len(s) - 2, dz), spring[0], i, u, y, q, q_dot, v


@njit
def closed_loop_batch(pf, cf, blob, X, Z, signals, hold, template, DS, OUT):
    """Array form for Python callers, one closed-loop evaluation per row.

    Parameters: the rows ``pf``, ``cf``, the blob, plant states ``X`` (m, n_x), law states ``Z``
    (m,), ``signals`` (m, 3) = ``(tau_ref, q, q_dot)``, ``hold = (sampled, held command, drive
    sampled, held voltage)``, the state template; fills ``DS`` (m, n_x + 1) with ``[dx, dz]``
    and ``OUT`` (m, 6) with ``(tau, i, u, q, q_dot, v)``.
    """
    blob = tables_address(blob)
    p, c = row_tuple(pf, ROW56), row_tuple(cf, ROW48)
    n = X.shape[1]
    zi = len(template) - 2
    for row in range(X.shape[0]):
        s = tuple_setitem(padded_tuple(X[row], n, template), zi, Z[row])
        r, q, q_dot = signals[row, 0], signals[row, 1], signals[row, 2]
        ds, tau, i, u, _, q, q_dot, v = closed_loop_derivative(p, c, blob, s, r, q, q_dot, hold)
        for j in range(n):
            DS[row, j] = ds[j]
        DS[row, n] = ds[zi]
        OUT[row, 0], OUT[row, 1], OUT[row, 2] = tau, i, u
        OUT[row, 3], OUT[row, 4], OUT[row, 5] = q, q_dot, v


@njit
def closed_loop_scenarios(pf, cf, blob, X, signals, template, DS):
    """Plant derivatives ``DS`` (m, n_x) of ``m`` scenarios, each with its own rows ``pf[j]``,
    ``cf[j]`` (continuous law, law state zero) at state ``X[j]`` and ``signals[j] = (tau_ref, q,
    q_dot)``: the batch form the equilibrium solver iterates on."""
    blob = tables_address(blob)
    n = X.shape[1]
    for row in range(X.shape[0]):
        p, c = row_tuple(pf[row], ROW56), row_tuple(cf[row], ROW48)
        s = padded_tuple(X[row], n, template)
        ds = closed_loop_derivative(p, c, blob, s, signals[row, 0], signals[row, 1],
                                    signals[row, 2], (False, 0.0, False, 0.0))[0]  # fmt: skip
        for j in range(n):
            DS[row, j] = ds[j]


@njit
def drive_sample_row(pf, cf, blob, x, z, signals, hold, template, out):
    """Array form of a current loop's sample (:func:`~nsea_control.model.motor.drive_sample`)
    on the controller's command at the plant state ``x`` with law state ``z`` and ``signals =
    (tau_ref, q, q_dot)``: fills ``out`` with the plant state after the sample, returns the
    voltage to hold [V]."""
    blob = tables_address(blob)
    p, c = row_tuple(pf, ROW56), row_tuple(cf, ROW48)
    n = x.size
    s = tuple_setitem(padded_tuple(x, n, template), len(template) - 2, z)
    u = loop_command(p, c, blob, s, signals[0], signals[1], signals[2], hold)[0]
    v, s = drive_sample(p, s, u)
    for j in range(n):
        out[j] = s[j]
    return v


def closed_loop_rows(model, controller, X, Z, signals, *, held=None):
    """Closed-loop derivatives ``(DS, OUT)`` at the rows ``X`` (see :func:`closed_loop_batch`);
    ``held``: the held command of a sampled controller (``None``: its continuous law runs).

    The encoders are read exactly here (the linearised loop and the rest state: quantisation
    linearises to identity)."""
    from ..model import Blob

    blob = Blob()
    pf = exact_rows(model.pack(blob))
    cf = (controller if held is not None else controller.continuous).pack(blob)
    return closed_loop_packed((pf, cf, blob.array()), model.n_states, X, Z, signals, held=held)


def closed_loop_packed(rows, n_states, X, Z, signals, *, held=None):
    """:func:`closed_loop_rows` of rows packed already: ``rows = (pf, cf, tables)`` (the plant's
    with exact sensing), ``n_states`` the plant's."""
    X = np.ascontiguousarray(X, dtype=float)
    m = X.shape[0]
    DS, OUT = np.zeros((m, X.shape[1] + 1)), np.zeros((m, 6))
    hold = (held is not None, 0.0 if held is None else float(held), False, 0.0)
    closed_loop_batch(*rows, X, np.ascontiguousarray(Z, dtype=float),
                      np.ascontiguousarray(signals, dtype=float), hold,
                      state_template(n_states), DS, OUT)  # fmt: skip
    return DS, OUT
