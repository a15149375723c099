"""Initial states: the closed loop at rest at the torque reference.

The paper's plant under a controller that believes the plant's spring rests where the spring
carries the reference: ``delta = n alpha(tau_ref)``, ``omega = n q_dot``. The closed-loop
derivative (:func:`~nsea_control.sim.closed_loop.closed_loop_batch`, the same compiled function
the integrator runs) judges that guess; when it is not at rest (model mismatch: the controller's
spring differs from the plant's, so the rest state is where the *estimate* equals the reference;
or a component that needs a holding current), the derivative is zeroed from the guess.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import root

from .._jit import state_template
from ..controllers import Controller
from ..controllers.layout import CF_LIMIT, CF_SAMPLED
from ..exceptions import SimulationError
from ..model import ActuatorModel
from ..model.layout import PF_DRIVE_LIMIT, PF_V_BUS
from .closed_loop import closed_loop_rows, closed_loop_scenarios

__all__ = ["equilibrium_rows", "equilibrium_state", "equilibrium_states"]

_TOL = 1e-9
"""A state is at rest when every derivative is below ``_TOL`` times its scale (the derivative one
newton-metre of spring torque away from the guess, plus one)."""


def _unlimited(controller: Controller) -> Controller:
    """The continuous law without its current limit: the rest state the loop is designed for
    (a level the limit makes unreachable starts there and shows the limit in its run)."""
    law = controller.continuous
    if law.current_limit_A == float("inf"):
        return law
    return law.with_options(current_limit_A=float("inf"))


def equilibrium_state(
    model: ActuatorModel, controller: Controller, tau_ref: float, q: float = 0.0,
    q_dot: float = 0.0,
) -> np.ndarray:  # fmt: skip
    """Plant state at rest under the controller at the reference ``tau_ref`` [Nm].

    Parameters
    ----------
    model : ActuatorModel
    controller : Controller
        A sampled controller rests like its continuous law.
    tau_ref : float
        Constant torque reference [Nm].
    q, q_dot : float
        Output angle [rad] and rate [rad/s] at the start (a moving output has no rest state:
        the paper's guess is returned).

    Returns
    -------
    ndarray, shape (model.n_states,)
    """
    model = model.without_limits()
    x = model.state_at_rest(tau_ref, q, q_dot)
    if q_dot != 0.0:
        return x
    controller = _unlimited(controller)
    nx = model.n_states

    def residual(v):
        DS, _ = closed_loop_rows(model, controller, np.asarray(v, dtype=float)[None], [0.0],
                                 [[float(tau_ref), q, 0.0]])  # fmt: skip
        return DS[0, :nx]

    scale = np.abs(residual(model.state_at_rest(tau_ref + 1.0, q, 0.0))) + 1.0
    if np.all(np.abs(residual(x)) <= _TOL * scale):
        return x
    sol = root(residual, x, method="hybr", options={"xtol": 1e-13})
    # hybr reports "not making good progress" once rounding dominates the residual: judge the
    # point it found by the residual itself, on the same scale as the guess above
    at_rest = np.all(np.isfinite(sol.x)) and np.all(np.abs(residual(sol.x)) <= _TOL * scale)
    if not at_rest:
        raise SimulationError(
            f"no rest state of controller '{controller.name}' at tau_ref = {tau_ref:g} Nm: "
            f"{sol.message}"
        )
    return sol.x


def equilibrium_states(model: ActuatorModel, controller: Controller, tau_ref, q, q_dot):
    """:func:`equilibrium_state` for arrays of references and output motions, shape (m, n_x):
    the paper's guesses are judged in one compiled pass and only those not at rest are solved."""
    tau_ref, q, q_dot = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (tau_ref, q, q_dot))
    )
    model = model.without_limits()
    X = model.states_at_rest(tau_ref.ravel(), q.ravel(), q_dot.ravel())
    controller = _unlimited(controller)
    sig = np.stack([tau_ref, q, np.zeros_like(q)], axis=1)
    res = closed_loop_rows(model, controller, X, np.zeros(len(X)), sig)[0][:, : X.shape[1]]
    X1 = X.copy()
    X1[:, 0] = model.states_at_rest(tau_ref.ravel() + 1.0, q.ravel(), q_dot.ravel())[:, 0]
    ref = closed_loop_rows(model, controller, X1, np.zeros(len(X)), sig)[0][:, : X.shape[1]]
    moving = q_dot != 0.0
    off = ~moving & np.any(np.abs(res) > _TOL * (np.abs(ref) + 1.0), axis=1)
    for j in np.flatnonzero(off):
        X[j] = equilibrium_state(model, controller, float(tau_ref[j]), float(q[j]), 0.0)
    return X


def equilibrium_rows(pf, cf, blob, X, X1, signals, n_x: int, *, max_iter: int = 25):
    """Rest states of many scenarios at once, each with its own packed rows (Newton's method).

    Parameters
    ----------
    pf, cf : ndarray, shape (m, N_PF), (m, N_CF)
        The scenarios' model and controller rows; the controllers run as their continuous,
        unlimited laws, the drives without their limits (the rest state the loop is designed
        for, as :func:`equilibrium_state`).
    blob : ndarray
        Their tables.
    X, X1 : ndarray, shape (m, n_x)
        The paper's guesses at the reference and at the reference + 1 Nm (the latter sets the
        scale of "at rest").
    signals : ndarray, shape (m, 3)
        ``(tau_ref, q, q_dot)`` of each scenario; a moving output keeps its guess.
    n_x : int
        Plant states.

    Returns
    -------
    X : ndarray, shape (m, n_x)
        The states; rows not found at rest keep their last iterate.
    at_rest : ndarray of bool, shape (m,)
    """
    cf = np.array(cf, dtype=float)
    cf[:, CF_SAMPLED], cf[:, CF_LIMIT] = 0.0, np.inf
    pf = np.array(pf, dtype=float)
    pf[:, PF_DRIVE_LIMIT], pf[:, PF_V_BUS] = np.inf, np.inf  # the drive's limits likewise
    template = state_template(n_x)
    X = np.array(X, dtype=float)
    signals = np.ascontiguousarray(signals, dtype=float)

    def F(states, idx):
        DS = np.zeros((idx.size, n_x))
        closed_loop_scenarios(pf[idx], cf[idx], blob, np.ascontiguousarray(states),
                              signals[idx], template, DS)  # fmt: skip
        return DS

    every = np.arange(X.shape[0])
    scale = _TOL * (np.abs(F(np.asarray(X1, dtype=float), every)) + 1.0)
    moving = signals[:, 2] != 0.0
    R = F(X, every)
    idx = np.flatnonzero(~moving & np.any(np.abs(R) > scale, axis=1))
    for _ in range(max_iter):
        if idx.size == 0:
            break
        Xa, Ra = X[idx], R[idx]
        J = np.empty((idx.size, n_x, n_x))
        for k in range(n_x):
            h = 1e-7 * np.maximum(1.0, np.abs(Xa[:, k]))
            Xp = Xa.copy()
            Xp[:, k] += h
            J[:, :, k] = (F(Xp, idx) - Ra) / h[:, None]
        with np.errstate(all="ignore"):
            step = np.linalg.solve(J, Ra[..., None])[..., 0]
        X[idx] = Xa - np.where(np.isfinite(step), step, 0.0)
        R[idx] = F(X[idx], idx)
        keep = np.any(np.abs(R[idx]) > scale[idx], axis=1) & np.all(np.isfinite(X[idx]), axis=1)
        idx = idx[keep]
    at_rest = moving | np.all(np.abs(R) <= scale, axis=1)
    return X, at_rest
