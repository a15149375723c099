"""The LMI programmes of the rate certificate: assembled in numpy, solved by Clarabel or SCS.

Unknowns: ``P(xi) = sum_j xi^j P_j`` (``j <= degree``, ``xi = (k - k_c)/k_h`` in ``[-1, 1]``)
in balanced, time-normalised coordinates, and a margin ``t``; maximise ``t`` subject to, at every
solve-grid point ``xi_i``::

    continuous:  -(A_i' P_i + P_i A_i + r_is dP_i) - t I >= 0  (s = +-, r_is = +-nu_i/(omega0 k_h))
    sampled:     -(Ad_i' Q_is Ad_i - P_i) - t I >= 0           (Q_is = P at clip(k_i -+ h_i))
    both:        P - t I >= 0,  I - P >= 0 (at the ends for constant and affine P, where that
                 bounds the whole interval; at every grid point for quadratic P, but for
                 I - P >= 0 of a sampled one: with P_2 >= 0, P is convex in xi, so its ends
                 bound it, the same feasible set with 29 fewer blocks)
    sampled quadratic: P_2 >= 0

``dP`` is ``dP/dxi``. Every block is affine in ``y = [svec P_0, ..., svec P_degree, t]``:
``vec(M_b) = G_b y + c_b``, with ``G`` assembled in numpy from the family's matrices and the rate.

Two engines solve the same programme. ``"direct"`` (default) hands it to Clarabel's or SCS's own
API (``A y + s = b``, ``s`` in PSD-triangle cones); ``"cvxpy"`` states it in cvxpy and lets cvxpy
call the solver. They agree (a test pins them); the direct one skips cvxpy's canonicalisation,
which costs about a second per solve for a few dozen small LMIs, i.e. most of a bisection.
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse

__all__ = ["ENGINES", "Programme", "assemble", "solve"]

ENGINES = ("direct", "cvxpy")
"""Ways to reach the solver: its own API, or through cvxpy."""


def _basis(n: int) -> np.ndarray:
    """Symmetric basis ``E_m`` of the upper triangle, shape (n(n+1)/2, n, n)."""
    rows, cols = np.triu_indices(n)
    E = np.zeros((rows.size, n, n))
    E[np.arange(rows.size), rows, cols] = 1.0
    E[np.arange(rows.size), cols, rows] = 1.0
    return E


@dataclass(frozen=True)
class Programme:
    """Shape of an LMI programme: ``maximise t`` over ``y`` with blocks ``G_b y + c_b >= 0``."""

    n: int
    """State dimension."""
    n_grid: int
    """Solve-grid points."""
    degree: int
    """Degree of P in xi (0 common, 1 affine, 2 quadratic)."""
    sampled: bool
    """Discrete-time LMI."""

    @property
    def n_vertices(self) -> int:
        """Rate vertices per grid point (none needed for a constant P)."""
        return 2 if self.degree else 1

    @property
    def n_y(self) -> int:
        """Unknowns: the svec of every ``P_j`` and ``t``."""
        return self.n * (self.n + 1) // 2 * (self.degree + 1) + 1

    @property
    def xi(self) -> np.ndarray:
        """Solve grid in ``[-1, 1]``, shape (n_grid,)."""
        return np.linspace(-1.0, 1.0, self.n_grid)

    @property
    def xi_lower(self) -> np.ndarray:
        """Where ``P >= t I`` is imposed: the interval's ends for a constant or affine P
        (``min eig P`` is concave along an affine P, so the ends bound the whole interval),
        every grid point for a quadratic one."""
        return self.xi if self.degree == 2 else np.array([-1.0, 1.0])

    @property
    def xi_upper(self) -> np.ndarray:
        """Where ``P <= I`` is imposed: the ends for a constant or affine P (``max eig P`` is
        convex along it) and for a sampled quadratic one (``P_2 >= 0`` makes ``P`` convex in
        xi), every grid point for a continuous quadratic one."""
        return self.xi if (self.degree == 2 and not self.sampled) else np.array([-1.0, 1.0])

    def blocks(self) -> list[tuple[int, int]]:
        """``(first row, size)`` of every block, in assembly order."""
        n_b = self.xi_lower.size + self.xi_upper.size
        sizes = [self.n] * (self.n_grid * self.n_vertices + n_b)
        sizes += [self.n] if (self.sampled and self.degree == 2) else []
        starts = np.concatenate([[0], np.cumsum(np.square(sizes))[:-1]])
        return list(zip(starts.astype(int).tolist(), sizes, strict=True))

    def constant(self) -> np.ndarray:
        """``c``: zero but for the ``I`` of the ``I - P_i >= 0`` blocks, shape (rows,)."""
        blocks = self.blocks()
        c = np.zeros(sum(m * m for _, m in blocks))
        first_upper = self.n_grid * self.n_vertices + self.xi_lower.size
        for r0, m in blocks[first_upper : first_upper + self.xi_upper.size]:
            c[r0 : r0 + m * m] = np.eye(m).ravel()
        return c

    def coefficients(self, y: np.ndarray) -> list[np.ndarray]:
        """``[P_0, ..., P_degree]`` from a solution vector ``y``."""
        E = _basis(self.n)
        ns = E.shape[0]
        return [np.tensordot(y[j * ns : (j + 1) * ns], E, axes=1) for j in range(self.degree + 1)]


def _powers(xi: np.ndarray, degree: int, derivative: int = 0) -> np.ndarray:
    """``d^derivative/dxi (xi^j)`` for j = 0..degree, shape (m, degree+1)."""
    out = np.zeros((xi.size, degree + 1))
    for j in range(derivative, degree + 1):
        coef = 1.0 if derivative == 0 else float(j)
        out[:, j] = coef * xi ** (j - derivative)
    return out


def _continuous_blocks(prog: Programme, A: np.ndarray, r: np.ndarray, E: np.ndarray):
    """Coefficient tensors (blocks, m*m, n_y) of the continuous programme."""
    N, n, d = prog.n_grid, prog.n, prog.degree
    pw, dpw = _powers(prog.xi, d), _powers(prog.xi, d, 1)
    lyap = np.einsum("iba,mbc->imac", A, E) + np.einsum("mab,ibc->imac", E, A)  # (N, ns, n, n)
    V = prog.n_vertices
    coef = np.zeros((N, V, d + 1, E.shape[0], n, n))
    for s in range(V):
        coef[:, s] = -pw[:, :, None, None, None] * lyap[:, None]
        coef[:, s] -= (r[:, s, None] * dpw)[:, :, None, None, None] * E[None, None]
    vert = coef.reshape(N * V, -1, n, n)
    vert = np.concatenate([vert, np.broadcast_to(-np.eye(n), (N * V, 1, n, n))], axis=1)
    return [vert, *_bound_blocks(prog, E, n)]


def _bound_blocks(prog: Programme, E: np.ndarray, n: int):
    """``P_i - t I`` at ``xi_lower`` and ``I - P_i`` at ``xi_upper`` (constant part in
    ``c``), shape (N, n_y, n, n) each."""

    def P_at(xi):
        pw = _powers(xi, prog.degree)
        return (pw[:, :, None, None, None] * E[None, None]).reshape(xi.size, -1, n, n)

    P, Q = P_at(prog.xi_lower), P_at(prog.xi_upper)
    lower = np.concatenate([P, np.broadcast_to(-np.eye(n), (P.shape[0], 1, n, n))], axis=1)
    upper = np.concatenate([-Q, np.zeros((Q.shape[0], 1, n, n))], axis=1)
    return lower, upper


def _sampled_blocks(prog: Programme, A: np.ndarray, xq: np.ndarray, E: np.ndarray):
    """Coefficient tensors of the sampled programme; ``xq`` shape (N, vertices)."""
    N, n, d, V = prog.n_grid, prog.n, prog.degree, prog.n_vertices
    pw = _powers(prog.xi, d)
    AEA = np.einsum("iba,mbc,icd->imad", A, E, A)  # Ad_i' E_m Ad_i, (N, ns, n, n)
    coef = np.zeros((N, V, d + 1, E.shape[0], n, n))
    for s in range(V):
        cq = _powers(xq[:, s], d)  # (N, d+1)
        coef[:, s] = pw[:, :, None, None, None] * E[None, None]
        coef[:, s] -= cq[:, :, None, None, None] * AEA[:, None]
    vert = coef.reshape(N * V, -1, n, n)
    vert = np.concatenate([vert, np.broadcast_to(-np.eye(n), (N * V, 1, n, n))], axis=1)
    blocks = [vert, *_bound_blocks(prog, E, n)]
    if d == 2:
        ns = E.shape[0]
        P2 = np.zeros((1, (d + 1) * ns + 1, n, n))
        P2[0, 2 * ns : 3 * ns] = E
        blocks.append(P2)
    return blocks


def assemble(prog: Programme, A: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """``G`` for matrices ``A`` (shape (N, n, n), balanced and normalised) and the rate data:
    ``r_is`` (continuous) or ``xi`` of ``Q_is`` (sampled), shape (N, 2) [-]."""
    E = _basis(prog.n)
    build = _sampled_blocks if prog.sampled else _continuous_blocks
    parts = build(prog, A, rate, E)
    rows = [np.moveaxis(p, 1, -1).reshape(-1, p.shape[1]) for p in parts]
    return np.concatenate(rows, axis=0)


@functools.lru_cache(maxsize=32)
def _svec_rows(blocks: tuple[tuple[int, int], ...], order: str) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``vec(M)`` (C order) and scales for the solver's triangle vectorisation:
    Clarabel takes the upper triangle by columns, SCS the lower one; off-diagonals times
    sqrt(2) in both."""
    rows, scales = [], []
    for r0, m in blocks:
        i, j = np.triu_indices(m) if order == "upper" else np.tril_indices(m)
        by_column = np.lexsort((i, j))
        i, j = i[by_column], j[by_column]
        rows.append(r0 + i * m + j)
        scales.append(np.where(i == j, 1.0, np.sqrt(2.0)))
    return np.concatenate(rows), np.concatenate(scales)


def _clarabel(prog: Programme, G: np.ndarray, c: np.ndarray):
    import clarabel

    rows, sc = _svec_rows(tuple(prog.blocks()), "upper")
    A = scipy.sparse.csc_matrix(-G[rows] * sc[:, None])
    q = np.zeros(prog.n_y)
    q[-1] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    cones = [clarabel.PSDTriangleConeT(m) for _, m in prog.blocks()]
    P = scipy.sparse.csc_matrix((prog.n_y, prog.n_y))
    sol = clarabel.DefaultSolver(P, q, A, c[rows] * sc, cones, settings).solve()
    status = str(sol.status)
    ok = status in ("Solved", "AlmostSolved")
    return status, ok, (np.asarray(sol.x, dtype=float) if ok else None)


def _scs(prog: Programme, G: np.ndarray, c: np.ndarray):
    import scs

    rows, sc = _svec_rows(tuple(prog.blocks()), "lower")
    data = {"A": scipy.sparse.csc_matrix(-G[rows] * sc[:, None]), "b": c[rows] * sc,
            "c": np.zeros(prog.n_y)}  # fmt: skip
    data["c"][-1] = -1.0
    cone = {"s": [m for _, m in prog.blocks()]}
    sol = scs.SCS(data, cone, verbose=False, eps_abs=1e-6, eps_rel=1e-6, max_iters=20_000).solve()
    status = str(sol["info"]["status"])
    ok = status in ("solved", "solved_inaccurate")
    return status, ok, (np.asarray(sol["x"], dtype=float) if ok else None)


def _cvxpy(prog: Programme, G: np.ndarray, c: np.ndarray, solver: str):
    import cvxpy as cp

    y = cp.Variable(prog.n_y)
    expr = G @ y + c
    cons = [cp.reshape(expr[r0 : r0 + m * m], (m, m), order="C") >> 0 for r0, m in prog.blocks()]
    problem = cp.Problem(cp.Maximize(y[prog.n_y - 1]), cons)
    problem.solve(solver=solver)
    status = str(problem.status)
    ok = status in ("optimal", "optimal_inaccurate") and y.value is not None
    return status, ok, (np.asarray(y.value, dtype=float) if ok else None)


def solve(prog: Programme, G: np.ndarray, solver: str, engine: str = "direct"):
    """Solve the programme ``G`` with ``solver`` (``"CLARABEL"`` or ``"SCS"``).

    Returns ``(status, ok, t, [P_j], note)``: the solver's own status, whether it reports a
    solution, the margin, the ``P_j`` and any warning text. Never raises for a solver failure
    (status ``"solver_error"``, the reason in ``note``).
    """
    c = prog.constant()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if engine == "cvxpy":
                status, ok, y = _cvxpy(prog, G, c, solver)
            else:
                status, ok, y = (_clarabel if solver == "CLARABEL" else _scs)(prog, G, c)
        except (ValueError, ArithmeticError, RuntimeError, np.linalg.LinAlgError) as exc:
            return "solver_error", False, None, None, f"{type(exc).__name__}: {exc}"
    note = "; ".join(str(w.message) for w in caught)
    if not ok or y is None or not np.all(np.isfinite(y)):
        return status, False, None, None, note
    return status, True, float(y[-1]), prog.coefficients(y), note
