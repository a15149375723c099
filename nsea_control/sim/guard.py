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

from collections.abc import Sequence

import numpy as np

from ..controllers import Controller
from ..exceptions import SimulationError
from ..model import ActuatorModel, Blob
from ..model.sensors import exact_rows
from .closed_loop import closed_loop_packed, closed_loop_rows

__all__ = [
    "RK4_STABLE_STEP",
    "StepSizeError",
    "fastest_pole",
    "fastest_poles",
    "fastest_poles_many",
    "iter_fastest_poles",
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
_WEIGHTS = np.array([w for _, w in _STENCIL])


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
    law = controller.continuous
    X, Z, signals, h12 = _stencil(model, law, np.asarray(alpha, dtype=float), held)
    DS, _ = closed_loop_rows(model, law, X, Z, signals, held=0.0 if held else None)
    return _jacobians(DS, h12)


def _stencil(model: ActuatorModel, law: Controller, alpha: np.ndarray, held: bool):
    """The states where :func:`loop_jacobians` evaluates the loop: plant states ``X`` (rows),
    law states ``Z``, zero signals, and the divisor ``12 h`` of each point, shape (P, 1, n)."""
    nx = model.n_states
    n = nx if held else nx + law.n_states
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
    return (np.ascontiguousarray(flat[:, :nx]), np.ascontiguousarray(flat[:, nx]),
            np.zeros((len(flat), 3)), 12.0 * h[:, None, :n])  # fmt: skip


def _jacobians(DS: np.ndarray, h12: np.ndarray) -> np.ndarray:
    """The Jacobians (P, n, n) from the derivatives ``DS`` at the :func:`_stencil` states."""
    P, _, n = h12.shape
    DS = DS[:, :n].reshape(P, n, 4, n)  # [point, perturbed j, stencil, output i]
    return np.einsum("pjki,k->pij", DS, _WEIGHTS) / h12


def _window(spring, spans: np.ndarray):
    """The deflections where :func:`fastest_poles` linearises the loop on ``spring``, and
    which of them lie in the window of each span, shape (len(spans), P)."""
    margin = min(np.radians(0.5), 0.25 * (spring.alpha_max - spring.alpha_min))
    lo, hi = spring.alpha_min + margin, spring.alpha_max - margin
    t = np.minimum(spans, min(spring.tau_max, -spring.tau_min))
    a_lo = np.maximum(lo, spring.alpha_of_tau(-t))
    a_hi = np.minimum(hi, spring.alpha_of_tau(t))
    alpha = np.unique(np.concatenate([np.linspace(lo, hi, _N_POINTS), a_lo, a_hi]))
    inside = (alpha[None, :] >= a_lo[:, None] - 1e-15) & (alpha[None, :] <= a_hi[:, None] + 1e-15)
    return alpha, inside


def fastest_poles(model: ActuatorModel, controller: Controller, tau_spans) -> np.ndarray:
    """Largest closed-loop pole magnitude [rad/s] over the deflection window of each span.

    The window of a span holds the deflections where ``|tau| <= span`` [Nm] (``inf``: the whole
    range), at most up to 0.5 deg short of the range ends (the stiffness of ideal magnets is
    unbounded at contact). The loop is linearised at 65 deflections over the whole range and at
    the ends of every window.
    """
    return fastest_poles_many([(model, controller)], [tau_spans])[0]


def fastest_poles_many(pairs: Sequence[tuple[ActuatorModel, Controller]],
                       tau_spans: Sequence) -> list[np.ndarray]:  # fmt: skip
    """:func:`fastest_poles` of many ``(model, controller)`` pairs, each over its own spans:
    every model and law is packed once into one blob, the windows and stencils are shared by
    the pairs on the same spring and gearbox (a Monte Carlo's samples), and the eigenvalues of
    all the Jacobians of one size are one call (:func:`_largest_eigenvalues`); the poles of a
    pair do not depend on the pairs beside it."""
    blob = Blob()
    rows: dict[int, np.ndarray] = {}
    windows: dict[tuple, tuple] = {}
    stencils: dict[tuple, tuple] = {}
    jobs = []
    for (model, controller), spans in zip(pairs, tau_spans, strict=True):
        spans = np.atleast_1d(np.asarray(spans, dtype=float))
        law, held = controller.continuous, bool(controller.sampled)
        wkey = (id(model.spring), spans.tobytes())
        if wkey not in windows:
            windows[wkey] = _window(model.spring, spans)
        alpha = windows[wkey][0]
        n = model.n_states if held else model.n_states + law.n_states
        skey = (id(model.gearbox), wkey, model.n_states, n)
        if skey not in stencils:
            stencils[skey] = _stencil(model, law, alpha, held)
        if id(model) not in rows:
            rows[id(model)] = exact_rows(model.pack(blob))
        if id(law) not in rows:
            rows[id(law)] = law.pack(blob)
        jobs.append((model, law, held, windows[wkey][1], stencils[skey]))
    tables = blob.array()
    J = []
    for model, law, held, _, (X, Z, signals, h12) in jobs:
        DS, _ = closed_loop_packed((rows[id(model)], rows[id(law)], tables), model.n_states,
                                   X, Z, signals, held=0.0 if held else None)  # fmt: skip
        J.append(_jacobians(DS, h12))
    mags = _largest_eigenvalues(J)
    return [np.max(np.where(job[3], m[None, :], 0.0), axis=1)
            for m, job in zip(mags, jobs, strict=True)]  # fmt: skip


GUARD_BLOCK = 256
"""Pairs :func:`iter_fastest_poles` linearises in one go (memory: about 70 Jacobians each)."""


def iter_fastest_poles(pairs: Sequence[tuple[ActuatorModel, Controller]], tau_spans: Sequence):
    """:func:`fastest_poles` of each pair, in order, computed :data:`GUARD_BLOCK` pairs at a
    time (:func:`fastest_poles_many`). A block that LAPACK refuses (a non-finite Jacobian) is
    computed pair by pair, so that the refusal comes at the pair that causes it, after the
    pairs before it were yielded (and checked by the caller)."""
    for start in range(0, len(pairs), GUARD_BLOCK):
        block, spans = pairs[start : start + GUARD_BLOCK], tau_spans[start : start + GUARD_BLOCK]
        try:
            poles = fastest_poles_many(block, spans)
        except (np.linalg.LinAlgError, ValueError):
            poles = None
        for k, (pair, s) in enumerate(zip(block, spans, strict=True)):
            yield fastest_poles(*pair, s) if poles is None else poles[k]


def _largest_eigenvalues(J: list[np.ndarray]) -> list[np.ndarray]:
    """``max |eig|`` of each matrix of each stack in ``J``: one LAPACK call per matrix size
    (it takes the matrices one by one, so the numbers are those of a call per stack); 2 x 2
    matrices (two-state loops: a current-source drive under a static law) in closed form
    (:func:`_spectral_radius_2x2`, 6x faster, within 1e-12 of the largest entry of LAPACK's,
    tested; near a double pole, where both are ill-conditioned, they differ by up to about
    1e-8 relative) when finite."""
    out: list[np.ndarray | None] = [None] * len(J)
    for n in {j.shape[1] for j in J}:
        which = [k for k, j in enumerate(J) if j.shape[1] == n]
        stack = np.concatenate([J[k] for k in which])
        if n == 2 and np.all(np.isfinite(stack)):
            mags = _spectral_radius_2x2(stack)
        else:  # LAPACK refuses a non-finite matrix, as it always did
            mags = np.max(np.abs(np.linalg.eigvals(stack)), axis=1)
        for k, m in zip(which, np.split(mags, np.cumsum([len(J[k]) for k in which])[:-1]),
                        strict=True):  # fmt: skip
            out[k] = m
    return out


def _spectral_radius_2x2(J: np.ndarray) -> np.ndarray:
    """Largest eigenvalue magnitude of each finite 2 x 2 matrix of ``J`` (m, 2, 2): the
    eigenvalues are ``mean +- sqrt(disc)``, ``disc = ((a - d) / 2)^2 + b c`` (no cancellation
    against the determinant), each matrix scaled by its largest entry first (no overflow)."""
    s = np.max(np.abs(J.reshape(len(J), 4)), axis=1)
    s = np.where(s > 0.0, s, 1.0)
    A = J / s[:, None, None]
    a, b, c, d = A[:, 0, 0], A[:, 0, 1], A[:, 1, 0], A[:, 1, 1]
    mean = 0.5 * (a + d)
    disc = (0.5 * (a - d)) ** 2 + b * c
    root = np.sqrt(np.abs(disc))
    return s * np.where(disc >= 0.0, np.abs(mean) + root, np.hypot(mean, root))


def fastest_pole(model: ActuatorModel, controller: Controller, tau_span: float | None = None):
    """Largest closed-loop pole magnitude [rad/s] over one deflection window (see
    :func:`fastest_poles`; default: the whole range)."""
    return float(fastest_poles(model, controller, [np.inf if tau_span is None else tau_span])[0])
