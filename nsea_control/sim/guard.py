"""The RK4 step guard: refuse a step that fixed-step RK4 cannot integrate stably.

The closed loop is linearised (its compiled derivative, :mod:`.closed_loop`, differentiated
numerically) at rest at 65 deflections of a window; its fastest pole ``lambda`` must satisfy
``|lambda| dt <= 2.5`` (RK4's stability region reaches 2.78 on the negative real axis and 2.83 on
the imaginary axis). A sampled controller holds its command over a sample, so within a step the
integrator sees the plant alone (command held). The poles are those of
:meth:`~nsea_control.model.ActuatorModel.linearize` closed with
:meth:`~nsea_control.controllers.Controller.linearize` (a test holds them together).
"""

from __future__ import annotations

import numpy as np

from ..controllers import Controller
from ..exceptions import SimulationError
from ..model import ActuatorModel
from .closed_loop import closed_loop_rows

__all__ = [
    "RK4_STABLE_STEP",
    "StepSizeError",
    "fastest_pole",
    "fastest_poles",
    "loop_jacobians",
]

RK4_STABLE_STEP = 2.5
"""Largest ``|lambda| dt`` accepted for fixed-step RK4."""
_N_POINTS = 65


class StepSizeError(SimulationError):
    """The integration step is too large for fixed-step RK4 on a loop."""

    def __init__(self, dt: float, pole: float, name: str) -> None:
        self.dt, self.pole, self.name = dt, pole, name
        self.allowed_dt = RK4_STABLE_STEP / pole
        super().__init__(
            f"{dt:.3g} s is too large for fixed-step RK4 on controller '{name}', whose fastest "
            f"closed-loop pole is {pole:.4g} rad/s"
        )


_STENCIL = ((-2.0, 1.0), (-1.0, -8.0), (1.0, 8.0), (2.0, -1.0))


def loop_jacobians(
    model: ActuatorModel, controller: Controller, alpha: np.ndarray, *, held: bool
) -> np.ndarray:
    """Jacobians of the closed loop at rest at deflections ``alpha`` [rad] (fourth-order central
    differences of the compiled closed-loop derivative, all points in one compiled call).

    Parameters
    ----------
    held : bool
        ``True``: the command is held (the plant alone, states ``x``); ``False``: the
        continuous law closes the loop (states ``[x, z]``).

    Returns
    -------
    ndarray, shape (len(alpha), n, n)
    """
    nx = model.n_states
    law = controller.continuous
    n = nx if held else nx + law.n_states
    alpha = np.asarray(alpha, dtype=float)
    base = np.zeros((alpha.size, nx + 1))
    base[:, 0] = model.gearbox.n * model.gearbox.input_deflection(alpha)  # spring at alpha
    scale = np.ones(nx + 1)
    scale[0] = model.gearbox.n * 1e-2
    h = 1e-4 * np.maximum(np.abs(base), scale)  # (P, nx + 1)
    rows = np.repeat(base[:, None, None, :], n, axis=1).repeat(4, axis=2)  # (P, n, 4, nx + 1)
    for j in range(n):
        for k, (shift, _) in enumerate(_STENCIL):
            rows[:, j, k, j] += shift * h[:, j]
    flat = rows.reshape(-1, nx + 1)
    DS, _ = closed_loop_rows(model, law, flat[:, :nx], flat[:, nx], np.zeros((len(flat), 3)),
                             held=0.0 if held else None)  # fmt: skip
    DS = DS[:, :n].reshape(alpha.size, n, 4, n)  # [point, perturbed j, stencil, output i]
    weights = np.array([w for _, w in _STENCIL])
    J = np.einsum("pjki,k->pij", DS, weights) / (12.0 * h[:, None, :n])
    return J


def fastest_poles(model: ActuatorModel, controller: Controller, tau_spans) -> np.ndarray:
    """Largest closed-loop pole magnitude [rad/s] over the deflection window of each span.

    The window of a span holds the deflections where ``|tau| <= span`` [Nm] (``inf``: the whole
    range), at most up to 0.5 deg short of the range ends (the stiffness of ideal magnets is
    unbounded at contact). The loop is linearised at 65 deflections over the whole range and at
    the ends of every window.
    """
    spring = model.spring
    margin = min(np.radians(0.5), 0.25 * (spring.alpha_max - spring.alpha_min))
    lo, hi = spring.alpha_min + margin, spring.alpha_max - margin
    spans = np.atleast_1d(np.asarray(tau_spans, dtype=float))
    t = np.minimum(spans, min(spring.tau_max, -spring.tau_min))
    a_lo = np.maximum(lo, spring.alpha_of_tau(-t))
    a_hi = np.minimum(hi, spring.alpha_of_tau(t))
    alpha = np.unique(np.concatenate([np.linspace(lo, hi, _N_POINTS), a_lo, a_hi]))
    J = loop_jacobians(model, controller, alpha, held=controller.sampled)
    mags = np.max(np.abs(np.linalg.eigvals(J)), axis=1)
    inside = (alpha[None, :] >= a_lo[:, None] - 1e-15) & (alpha[None, :] <= a_hi[:, None] + 1e-15)
    return np.max(np.where(inside, mags[None, :], 0.0), axis=1)


def fastest_pole(model: ActuatorModel, controller: Controller, tau_span: float | None = None):
    """Largest closed-loop pole magnitude [rad/s] over one deflection window (see
    :func:`fastest_poles`; default: the whole range)."""
    return float(fastest_poles(model, controller, [np.inf if tau_span is None else tau_span])[0])
