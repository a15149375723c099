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

from ..controllers import Controller
from ..exceptions import SimulationError
from ..model import ActuatorModel
from .closed_loop import closed_loop_rows

__all__ = ["equilibrium_state", "equilibrium_states"]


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
    if np.all(np.abs(residual(x)) <= 1e-9 * scale):
        return x
    sol = root(residual, x, method="hybr", options={"xtol": 1e-14})
    if not sol.success or not np.all(np.isfinite(sol.x)):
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
    X = model.states_at_rest(tau_ref.ravel(), q.ravel(), q_dot.ravel())
    controller = _unlimited(controller)
    sig = np.stack([tau_ref, q, np.zeros_like(q)], axis=1)
    res = closed_loop_rows(model, controller, X, np.zeros(len(X)), sig)[0][:, : X.shape[1]]
    X1 = X.copy()
    X1[:, 0] = model.states_at_rest(tau_ref.ravel() + 1.0, q.ravel(), q_dot.ravel())[:, 0]
    ref = closed_loop_rows(model, controller, X1, np.zeros(len(X)), sig)[0][:, : X.shape[1]]
    moving = q_dot != 0.0
    off = ~moving & np.any(np.abs(res) > 1e-9 * (np.abs(ref) + 1.0), axis=1)
    for j in np.flatnonzero(off):
        X[j] = equilibrium_state(model, controller, float(tau_ref[j]), float(q[j]), 0.0)
    return X
