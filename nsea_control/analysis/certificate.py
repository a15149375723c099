"""Rate-bounded stability certificate of a quasi-LPV family (SPEC section 9).

Continuous family ``x' = A(k(t)) x`` with ``|k_dot| <= nu(k)``: ``V = x' P(k) x`` with
``P(k) > 0`` decreases along every such motion when, for every ``k`` in ``[k_min, k_max]``,

    ``L_+-(k) = A(k)' P(k) + P(k) A(k) +- nu(k) dP/dk < 0``

(``V' = x' (A'P + PA + k_dot dP/dk) x`` is affine in ``k_dot``, so the two vertices suffice).
Sampled family ``z_{j+1} = Ad(k_j) z_j`` (``k`` constant over a sample, the assumption of
:mod:`.lpv`) with ``|k_{j+1} - k_j| <= h(k_j)``: ``V_j = z_j' P(k_j) z_j`` decreases when

    ``Ad(k)' P(k') Ad(k) - P(k) < 0`` for ``k' = clip(k -+ h(k))`` (the interval's ends),

which covers every ``k'`` in between because the left side is affine (affine ``P``) or convex
(quadratic ``P`` with ``P_2 >= 0``, imposed) in ``k'``. ``P(k)`` is affine in ``k``, quadratic if
affine does not reach the target; ``P`` constant (the common-P test) needs no rate bound at all.

The rate bound is ``s w(k)``: :data:`UNIFORM` (``w = 1``, ``s = nu`` [Nm/(rad s)], SPEC's
``nu*``) or the actuator's own (:meth:`.rates.PhysicalRate.shape`: ``w = max |dk/dalpha|`` at
that stiffness, ``s`` = deflection rate [rad/s]). ``s*`` is found by bisection.

Gridding and the gap: the LMIs are solved (Clarabel, SCS as fallback; through the solvers' own
API or through cvxpy, :mod:`._lmi`) at ``n_grid`` points, then re-checked in numpy at
``refine`` times as many (the solve points included), and 4, 16, 64 times finer on the cells
where only the gap term fails (``P``'s own bounds carried down from the coarser cell). On a
re-check cell of width ``h`` the largest eigenvalue of ``L`` is Lipschitz (Weyl) with
``Lip <= 2 D Pmax + 2 Amax P'max + nu P''max`` (continuous) or
``2 D Admax Qmax + Admax^2 Q'max + P'max`` (sampled), with ``D`` the family's bound of
``||dA/dk||`` on the cell and the other norms bounded from the cell ends by the same argument;
so ``max L <= (L_a + L_b)/2 + Lip h/2`` (:func:`._numerics.cone_max`), and likewise
``min eig P >= (P_a + P_b)/2 - P'max h/2``. A rate is certified only if both bounds hold over
every cell: the verdict covers the interval, not the grid.

A sampled family without its own bound of ``|dA/dk|`` (``derivative_bound=None``, as every
sampled family of :func:`.lpv.paper_family`) has only the default estimate of it anyway:
``bound_safety`` times its largest value at a cell's ends and midpoint. For such a family the
Lipschitz constant is estimated the same way, one level up: ``bound_safety`` times the largest
``||dL/dk||`` (its Frobenius norm, an upper bound) at the cell's ends and midpoint, with
``dL/dk = dA' Q A + A' Q dA + A' dQ A - dP`` from the family's own ``dA/dk`` (with and without
the ``dQ`` term where ``k'`` may be clipped at the interval's ends). The norm product above
over-estimates that derivative 15-80 times on the paper's 200 Hz loops (its factors are not
aligned), which cost re-check grids 64 times finer than the solve grid's tenfold one; the
estimate rests on the family's own assumption (``dA/dk``, hence ``dL/dk``, varies by less than
``bound_safety`` within one re-check cell, at most 1/300 of the interval), and 4 or 16 times
finer grids close the gap (the finest one is not used for such families).
"""

from __future__ import annotations

import importlib.util
import math
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._lmi import ENGINES, Programme, assemble, solve
from ._numerics import Coordinates, cone_max, coordinates, spectral_norm
from .options import SOLVERS

__all__ = [
    "SOLVERS",
    "UNIFORM",
    "RateCertificate",
    "RateShape",
    "certify_at",
    "installed_solvers",
    "rate_certificate",
]

INSTALL_HINT = "pip install 'cvxpy>=1.5' clarabel scs"
_T_TOL = 1e-7


@dataclass(frozen=True)
class RateShape:
    """A rate bound ``|k_dot| <= s w(k)`` whose scale ``s`` the certificate maximises."""

    kind: str
    """``"stiffness rate"`` or ``"deflection rate"``."""
    unit: str
    """Unit of the scale ``s``."""
    weights: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    """``(lo, hi)`` shape (c,) -> ``max w`` over each cell [Nm/rad/s per unit of s];
    ``None``: ``w = 1``."""

    def cell_weights(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """``max w`` over each cell ``[lo, hi]``, shape (c,)."""
        if self.weights is None:
            return np.ones_like(lo)
        return np.asarray(self.weights(lo, hi), dtype=float)


UNIFORM = RateShape("stiffness rate", "Nm/(rad s)")
"""``|k_dot| <= nu`` at every stiffness: the scale is SPEC's ``nu``."""


@dataclass(frozen=True)
class RateCertificate:
    """Result of :func:`rate_certificate`. LMI quantities are in balanced coordinates with time
    in units of ``1/omega0`` (continuous families), so margins are relative [-]."""

    family: str
    """Name of the family."""
    sampled: bool
    """Sampled (discrete) family."""
    kind: str
    """What the rate bounds: ``"stiffness rate"`` or ``"deflection rate"``."""
    unit: str
    """Unit of ``rate`` and ``target``."""
    rate: float
    """Largest certified scale ``s*`` [unit]: ``inf`` with a common P, ``0`` when even frozen
    variation is not certified."""
    rate_is_lower_bound: bool
    """``True`` when the search stopped at its cap still certified (``rate`` is a floor)."""
    common_p: bool
    """A constant P works: certified for any rate of change of k."""
    degree: int | None
    """Degree of the P(k) behind ``rate`` (0 common, 1 affine, 2 quadratic; ``None``: none)."""
    target: float | None
    """Scale the actuator reaches [unit], if given."""
    certified: bool
    """``rate >= target`` (``rate > 0`` when no target)."""
    verdict: str
    """One line: ``"certified ..."`` or ``"not certified: <reason>"``."""
    solver: str
    """Solver of the reported solve (or the one that failed)."""
    status: str
    """Its status (``"optimal"``, ``"solver_error"``, ``"solver missing"``, ...)."""
    lmi_margin: float
    """Margin ``t`` of the LMIs at the solve grid [-]."""
    recheck_max_eig: float
    """Largest eigenvalue of the LMIs on the re-check grid, numpy [-] (< 0 holds)."""
    gap_bound: float
    """Upper bound of that eigenvalue over the whole interval [-] (< 0 certifies)."""
    P_min_eig_bound: float
    """Lower bound of ``min eig P(k)`` over the interval [-] (> 0 certifies)."""
    n_grid: int
    """Solve-grid points."""
    n_fine: int
    """Re-check grid points (``refine (n_grid - 1) + 1``)."""
    n_solves: int
    """SDP solves used."""
    runtime_s: float
    """Wall time [s]."""
    attempts: tuple[dict[str, Any], ...] = field(repr=False, default=())
    """Every solve: ``degree``, ``scale``, ``status``, ``margin``, ``verified``, ``reason``."""
    coefficients: tuple[np.ndarray, ...] = field(repr=False, default=())
    """``P_j`` of the reported certificate (balanced coordinates), shape (n, n) each."""
    coords: Coordinates | None = field(repr=False, default=None)
    """Coordinates of ``coefficients``."""

    def P(self, k: np.ndarray) -> np.ndarray:
        """The Lyapunov matrix in the family's own coordinates, ``V = x' P(k) x``, shape
        (m,) -> (m, n, n) (time normalisation does not change P)."""
        if not self.coefficients:
            raise ValueError("no certificate: the LMIs were not verified")
        c = self.coords
        xi = (np.atleast_1d(np.asarray(k, dtype=float)) - c.k_c) / c.k_h
        Ps = sum(xi[:, None, None] ** j * Pj for j, Pj in enumerate(self.coefficients))
        inv = 1.0 / c.scale
        return Ps * inv[None, :, None] * inv[None, None, :]

    def to_dict(self) -> dict[str, Any]:
        """Scalars, ``attempts`` and the coefficients as nested lists (JSON: inf as ``null``)."""
        keys = (
            "family", "sampled", "kind", "unit", "rate", "rate_is_lower_bound", "common_p",
            "degree", "target", "certified", "verdict", "solver", "status", "lmi_margin",
            "recheck_max_eig", "gap_bound", "P_min_eig_bound", "n_grid", "n_fine", "n_solves",
            "runtime_s",
        )  # fmt: skip
        out = {key: getattr(self, key) for key in keys}
        out["attempts"] = [dict(a) for a in self.attempts]
        out["P_coefficients"] = [c.tolist() for c in self.coefficients]
        out["state_scale"] = None if self.coords is None else self.coords.scale.tolist()
        return out

    def plot(self, ax=None):
        """Certified rate over k (:func:`nsea_control.plotting.plot_rate_certificates`)."""
        from ..plotting import plot_rate_certificates

        return plot_rate_certificates([self], ax=ax)


# --- the family on the two grids --------------------------------------------------------------
@dataclass(frozen=True)
class _Grids:
    """The family's matrices on the solve and re-check grids (balanced, normalised)."""

    coords: Coordinates
    k_fine: np.ndarray  # (F,)
    A_fine: np.ndarray  # (F, n, n)
    A_norm: np.ndarray  # (F,)
    D: np.ndarray | None  # (F-1,) bound of ||dA/dk|| per cell [per Nm/rad] (None: estimated)
    refine: int
    Ts: float | None
    estimate: _Estimate | None = None  # sampled families without a derivative bound

    @property
    def grid_index(self) -> np.ndarray:
        return np.arange(0, self.k_fine.size, self.refine)


@dataclass(frozen=True)
class _Estimate:
    """What the estimated Lipschitz constant of a sampled family needs (module docstring):
    ``dA/dk`` at the re-check points, ``A`` and ``dA/dk`` at the cells' midpoints (balanced)."""

    safety: float
    dA: np.ndarray  # (F, n, n)
    A_mid: np.ndarray  # (F-1, n, n)
    dA_mid: np.ndarray  # (F-1, n, n)


def _grids(family, n_grid: int, refine: int) -> _Grids:
    coords = coordinates(family)
    k_fine = np.linspace(family.k_min, family.k_max, refine * (n_grid - 1) + 1)
    A_fine = coords.matrices(family.A(k_fine))
    A_norm = spectral_norm(A_fine)
    if family.sampled and family.derivative_bound is None:
        mid = 0.5 * (k_fine[:-1] + k_fine[1:])
        dA, A_mid = coords.matrices(family.dA(k_fine)), coords.matrices(family.A(mid))
        est = _Estimate(float(family.bound_safety), dA, A_mid, coords.matrices(family.dA(mid)))
        return _Grids(coords, k_fine, A_fine, A_norm, None, refine, family.Ts, est)
    D = coords.bound_norm(family.dA_bound(k_fine[:-1], k_fine[1:]))
    return _Grids(coords, k_fine, A_fine, A_norm, D, refine, family.Ts)


_GRID_CACHE: dict[tuple[int, int, int], tuple[weakref.ref, _LazyGrids]] = {}


class _LazyGrids:
    """Re-check grids ``refine``, 4, 16 and 64 times ``refine`` finer than the solve grid, built
    on first use (``grid_set[0]`` also serves the solve)."""

    FACTORS = (1, 4, 16, 64)

    def __init__(self, family, n_grid: int, refine: int) -> None:
        self.family, self.n_grid, self.refine = family, n_grid, refine
        self._cache: dict[int, _Grids] = {}

    @classmethod
    def of(cls, family, n_grid: int, refine: int) -> _LazyGrids:
        """The grids of a family, shared by the certificates of one family (weakly cached)."""
        key = (id(family), n_grid, refine)
        hit = _GRID_CACHE.get(key)
        if hit is not None and hit[0]() is family:
            return hit[1]
        grids = cls(family, n_grid, refine)
        _GRID_CACHE[key] = (weakref.ref(family), grids)
        for stale in [k for k, (ref, _) in _GRID_CACHE.items() if ref() is None]:
            del _GRID_CACHE[stale]
        return grids

    def __len__(self) -> int:
        return len(self.FACTORS)

    def __getitem__(self, i: int) -> _Grids:
        if not 0 <= i < len(self.FACTORS):
            raise IndexError(i)
        if i not in self._cache:
            self._cache[i] = _grids(self.family, self.n_grid, self.refine * self.FACTORS[i])
        return self._cache[i]


def _steps(grids: _Grids, shape: RateShape, scale: float) -> np.ndarray:
    """Per re-check cell: the rate ``nu_c`` [Nm/(rad s)] (continuous) or the largest stiffness
    step over one sample ``h_c`` [Nm/rad] (sampled), for scale ``s``. For a sampled family,
    ``k`` moves at most ``r = Ts s max w`` in a sample, so ``h_c`` takes the largest ``w`` within
    ``r`` of the cell (a sliding maximum)."""
    k = grids.k_fine
    w = scale * shape.cell_weights(k[:-1], k[1:])
    if grids.Ts is None:
        return w
    reach = grids.Ts * float(w.max(initial=0.0))
    m = math.ceil(reach / (k[1] - k[0])) if reach > 0 else 0
    if m >= w.size:
        return np.full_like(w, grids.Ts * float(w.max()))
    return grids.Ts * sliding_max(w, m)


def sliding_max(w: np.ndarray, m: int) -> np.ndarray:
    """The largest of ``w[i - m : i + m + 1]`` at every ``i``, the ends extended by their edge
    values (``scipy.ndimage.maximum_filter1d(w, 2 m + 1, mode="nearest")``, without importing
    scipy.ndimage: a quarter of a second, a twentieth of a certificate)."""
    padded = np.pad(w, m, mode="edge")
    return np.lib.stride_tricks.sliding_window_view(padded, 2 * m + 1).max(axis=1)


def _at_points(per_cell: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Largest value of the cells adjacent to each re-check point ``idx``."""
    left = per_cell[np.clip(idx - 1, 0, per_cell.size - 1)]
    right = per_cell[np.clip(idx, 0, per_cell.size - 1)]
    return np.maximum(left, right)


# --- one solve and its re-check ---------------------------------------------------------------
def _assembled(prog, grids: _Grids, steps: np.ndarray) -> np.ndarray:
    """``G`` of the programme at the solve grid for per-cell rates/steps ``steps``."""
    idx, c = grids.grid_index, grids.coords
    at = _at_points(steps, idx)
    if grids.Ts is None:
        nu = at / (c.omega0 * c.k_h)
        rate = np.stack([nu, -nu], axis=1)
    else:
        k = grids.k_fine[idx]
        kq = [np.clip(k + sign * at, grids.k_fine[0], grids.k_fine[-1]) for sign in (-1.0, 1.0)]
        rate = (np.stack(kq, axis=1) - c.k_c) / c.k_h
    return assemble(prog, grids.A_fine[idx], rate)


def _poly(Pj: list[np.ndarray], xi: np.ndarray, derivative: int = 0) -> np.ndarray:
    """``sum_j xi^j P_j`` or its xi-derivative, shape (m, n, n)."""
    out = np.zeros((xi.size, *Pj[0].shape))
    for j, P in enumerate(Pj):
        if j >= derivative:
            coef = math.perm(j, derivative) * xi ** (j - derivative)
            out += coef[:, None, None] * P
    return out


def _lam_max(L: np.ndarray) -> np.ndarray:
    return np.linalg.eigvalsh(0.5 * (L + np.swapaxes(L, -1, -2)))[..., -1]


@dataclass(frozen=True)
class _Recheck:
    max_eig: float
    gap_bound: float
    P_min_bound: float
    n_fine: int

    @property
    def verified(self) -> bool:
        return bool(self.gap_bound < 0 and self.P_min_bound > 0)


@dataclass(frozen=True)
class _CellCheck:
    """The re-check of some cells of one grid: their bounds and the values at their ends."""

    cells: np.ndarray  # (c,) cell indices of the grid
    gap: np.ndarray  # (c,) upper bound of the LMIs' largest eigenvalue over each cell
    P_min: np.ndarray  # (c,) lower bound of min eig P over each cell
    lam_ends: np.ndarray  # (c,) larger LMI value at the cell's two ends
    P_norms: np.ndarray  # (c, 2) bounds of ||P|| and ||dP/dk|| over each cell
    norms: tuple[float, float]  # sup ||P||, sup ||dP/dk|| over the interval (sampled bound)

    @property
    def bad(self) -> np.ndarray:
        """Cells whose bounds do not hold."""
        return ~((self.gap < 0) & (self.P_min > 0))

    def subset(self, mask: np.ndarray) -> _CellCheck:
        """The check of the cells ``mask`` selects."""
        return _CellCheck(self.cells[mask], self.gap[mask], self.P_min[mask],
                          self.lam_ends[mask], self.P_norms[mask], self.norms)  # fmt: skip


def _point_eigs(grids: _Grids, steps: np.ndarray, Pj, P, dP, idx: np.ndarray) -> np.ndarray:
    """Largest eigenvalue over the vertex LMIs at the re-check points ``idx``, with the
    largest rate/step of the two adjacent cells: an upper bound of each cell's LMI at that end,
    since the vertex maximum is convex and even in the rate (continuous), convex in ``k'``
    (sampled, affine or ``P_2 >= 0``), so nondecreasing in the rate or step."""
    A, k, c = grids.A_fine[idx], grids.k_fine, grids.coords
    at = _at_points(steps, idx)
    if grids.Ts is None:
        H = np.swapaxes(A, 1, 2) @ P + P @ A
        nu = (at / c.omega0)[:, None, None]
        return np.maximum(_lam_max(H + nu * dP), _lam_max(H - nu * dP))
    out = np.full(idx.size, -np.inf)
    for sign in (-1.0, 1.0):
        xq = (np.clip(k[idx] + sign * at, k[0], k[-1]) - c.k_c) / c.k_h
        out = np.maximum(out, _lam_max(np.swapaxes(A, 1, 2) @ _poly(Pj, xq) @ A - P))
    return out


def _check_cells(grids: _Grids, steps: np.ndarray, Pj: list[np.ndarray],
                 cells: np.ndarray | None = None, norms: tuple[float, float] | None = None,
                 parent: _CellCheck | None = None) -> _CellCheck:  # fmt: skip
    """The LMIs at the ends of ``cells`` of the re-check grid (numpy; default every cell) and
    their bounds over each of those cells (module doc). ``norms``: bounds of ``||P||`` and
    ``||dP/dk||`` over the whole interval for the sampled Lipschitz term (``P`` is read at
    ``k'``, up to a step away); default those of the cells checked, which must then be all.
    ``parent``: the check of the coarser cells that contain these (``r`` consecutive cells
    each), whose bounds of ``||P||``, ``||dP/dk||`` and ``min eig P`` hold on them: P is not
    decomposed again (only the LMIs are)."""
    c, k = grids.coords, grids.k_fine
    cells = np.arange(k.size - 1) if cells is None else cells
    idx = np.unique(np.concatenate([cells, cells + 1]))
    lo, hi = np.searchsorted(idx, cells), np.searchsorted(idx, cells + 1)
    xi, h = (k[idx] - c.k_c) / c.k_h, k[cells + 1] - k[cells]
    P, dP = _poly(Pj, xi), _poly(Pj, xi, 1) / c.k_h
    P2n = float(np.abs(np.linalg.eigvalsh(2.0 * Pj[2])).max()) / c.k_h**2 if len(Pj) > 2 else 0.0
    if parent is not None:
        up = np.repeat(np.arange(parent.cells.size), cells.size // parent.cells.size)
        P_norms, P_min = parent.P_norms[up], parent.P_min[up]
        Pmax, P1max = P_norms[:, 0], P_norms[:, 1]
    else:
        mu = np.linalg.eigvalsh(P)
        Pn = np.abs(mu).max(axis=1)
        dPn = np.abs(np.linalg.eigvalsh(dP if len(Pj) > 2 else dP[:1])).max(axis=1)
        dPn = np.broadcast_to(dPn, idx.shape)
        P1max = np.maximum(dPn[lo], dPn[hi]) + P2n * h / 2
        Pmax = np.maximum(Pn[lo], Pn[hi]) + P1max * h / 2
        P_norms = np.stack([Pmax, P1max], axis=1)
        P_min = -cone_max(-mu[lo, 0], -mu[hi, 0], P1max, P1max, h)
    A_norm, step = grids.A_norm, steps[cells]
    lam = _point_eigs(grids, steps, Pj, P, dP, idx)
    norms = norms or (float(Pmax.max()), float(P1max.max()))
    if grids.estimate is not None:
        est = grids.estimate
        lip = est.safety * _sampled_slope(grids, Pj, cells, step)
        Amax = est.safety * np.maximum(A_norm[cells], A_norm[cells + 1])
        neg = max(0.0, -float(np.linalg.eigvalsh(Pj[2])[0])) if len(Pj) > 2 else 0.0
        defect = Amax**2 * neg * (step / c.k_h) ** 2
        gap = cone_max(lam[lo], lam[hi], lip, lip, h) + defect
        return _CellCheck(cells, gap, P_min, np.maximum(lam[lo], lam[hi]), P_norms, norms)
    D = grids.D[cells]
    Amax = np.maximum(A_norm[cells], A_norm[cells + 1]) + D * h / 2
    if grids.Ts is None:
        lip = 2 * D * Pmax + 2 * Amax * P1max + step / c.omega0 * P2n
        defect = np.zeros_like(h)
    else:
        lip = 2 * D * Amax * norms[0] + Amax**2 * norms[1] + P1max
        neg = max(0.0, -float(np.linalg.eigvalsh(Pj[2])[0])) if len(Pj) > 2 else 0.0
        defect = Amax**2 * neg * (step / c.k_h) ** 2  # P_2 >= 0 only up to solver tolerance
    gap = cone_max(lam[lo], lam[hi], lip, lip, h) + defect
    return _CellCheck(cells, gap, P_min, np.maximum(lam[lo], lam[hi]), P_norms, norms)


def _sampled_slope(grids: _Grids, Pj, cells: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Largest ``||dL/dk||`` of the sampled LMIs at the ends and midpoint of each cell, for
    its step ``h_c`` (both vertices ``k' = clip(k -+ h_c)``, with and without ``dQ``)."""
    c, k, est = grids.coords, grids.k_fine, grids.estimate
    out = np.zeros(cells.size)
    points = ((k[cells], grids.A_fine[cells], est.dA[cells]),
              (0.5 * (k[cells] + k[cells + 1]), est.A_mid[cells], est.dA_mid[cells]),
              (k[cells + 1], grids.A_fine[cells + 1], est.dA[cells + 1]))  # fmt: skip
    # k' is clipped somewhere in the cell only near the interval's ends: there the dQ term may
    # vanish (dk'/dk = 0), so both forms count; elsewhere dk'/dk = 1
    near = (k[cells] - step <= k[0]) | (k[cells + 1] + step >= k[-1])
    for kk, A, dA in points:
        At, dAt = np.swapaxes(A, 1, 2), np.swapaxes(dA, 1, 2)
        dP = _poly(Pj, (kk - c.k_c) / c.k_h, 1) / c.k_h
        for sign in (-1.0, 1.0):
            xq = (np.clip(kk + sign * step, k[0], k[-1]) - c.k_c) / c.k_h
            Q, dQ = _poly(Pj, xq), _poly(Pj, xq, 1) / c.k_h
            S = dAt @ (Q @ A)  # dA' Q A + A' Q dA = S + S' (Q symmetric)
            base = S + np.swapaxes(S, 1, 2) - dP
            out = np.maximum(out, _abs_eig_max(base + At @ dQ @ A))
            if np.any(near):
                out[near] = np.maximum(out[near], _abs_eig_max(base[near]))
    return out


def _abs_eig_max(M: np.ndarray) -> np.ndarray:
    """Upper bound of the spectral norm of each matrix of a stack: its Frobenius norm (within
    10 % of it on the paper's loops, at a fraction of an eigendecomposition's cost)."""
    return np.sqrt(np.einsum("mij,mij->m", M, M))


def _verified_recheck(grid_set, shape, scale, Pj) -> _Recheck:
    """Re-check on the base fine grid (``refine`` times the solve grid), then, while only the
    bound between points fails on some cells (the values at the points hold), those cells alone
    on the first finer grid whose spacing can close their gap (the Lipschitz term shrinks with
    the spacing); the interval's bound is the largest over the final partition of cells."""
    cc = _check_cells(grid_set[0], _steps(grid_set[0], shape, scale), Pj)
    norms = cc.norms  # valid over the whole interval: every base cell was checked
    # the estimated Lipschitz constant closes on 16 times finer cells where anything does; 64
    # times finer ones would cost a second per re-check for the last few percent of rate
    n_levels = len(grid_set) - (1 if grid_set[0].estimate is not None else 0)
    done_gap, done_P = [cc.gap[~cc.bad]], [cc.P_min[~cc.bad]]
    max_eig, level, n_fine = float(cc.lam_ends.max()), 0, grid_set[0].k_fine.size
    while np.any(cc.bad):
        bad = cc.bad
        lam_bad = float(cc.lam_ends[bad].max())
        if not lam_bad < 0:
            break  # the values at the points fail: no spacing closes that
        excess = float(np.max(cc.gap[bad] - cc.lam_ends[bad]))  # ~ Lip h / 2 at this level
        need = excess / (0.8 * -lam_bad)  # spacing factor that would close it
        ratios = [grid_set.FACTORS[j] / grid_set.FACTORS[level] for j in range(n_levels)]
        finer = [j for j in range(level + 1, n_levels) if ratios[j] >= need]
        if not finer and level + 1 < n_levels and ratios[-1] * 4 >= need:
            finer = [n_levels - 1]  # the finest grid, when it may just close the gap
        if not finer:
            break
        r = round(ratios[finer[0]])
        level = finer[0]
        cells = (cc.cells[bad][:, None] * r + np.arange(r)[None, :]).ravel()
        grids = grid_set[level]
        # P's own bounds carry over from the coarse cells when only the LMI bound failed there
        parent = cc.subset(bad) if np.all(cc.P_min[bad] > 0) else None
        cc = _check_cells(grids, _steps(grids, shape, scale), Pj, cells, norms, parent)
        max_eig, n_fine = max(max_eig, float(cc.lam_ends.max())), grids.k_fine.size
        done_gap.append(cc.gap[~cc.bad])
        done_P.append(cc.P_min[~cc.bad])
    gap = max(float(np.max(np.concatenate([*done_gap, cc.gap[cc.bad]]), initial=-np.inf)),
              max_eig)  # fmt: skip
    P_min = float(np.min(np.concatenate([*done_P, cc.P_min[cc.bad]]), initial=np.inf))
    return _Recheck(max_eig, gap, P_min, int(n_fine))


def _what(shape: RateShape, scale: float) -> str:
    """``"nu = 1e4 Nm/(rad s)"`` or ``"deflection rate = 2 rad/s"``: a rate in a reason."""
    return f"{'nu' if shape is UNIFORM else shape.kind} = {scale:.4g} {shape.unit}"


def _check(prog, grid_set, shape, scale, solvers, engine) -> dict[str, Any]:
    """Solve at one scale and re-check; the attempt record (``P`` kept under ``"_P"``)."""
    base = grid_set[0]
    G = _assembled(prog, base, _steps(base, shape, scale))
    for solver in solvers:
        status, ok, t, Pj, note = solve(prog, G, solver, engine)
        if ok:
            break
    rec = {"degree": prog.degree, "scale": float(scale), "solver": solver, "status": status,
           "margin": t, "verified": False, "reason": ""}  # fmt: skip
    what = _what(shape, scale)
    if not ok:
        rec["reason"] = f"solver status {status} at {what}" + (f" ({note})" if note else "")
    elif t <= _T_TOL:
        rec["reason"] = f"LMI infeasible at {what}"
    else:
        rc = _verified_recheck(grid_set, shape, scale, Pj)
        rec.update(verified=rc.verified, recheck=rc, _P=Pj)
        if not rc.verified:
            rec["reason"] = (
                f"LMI holds on the grid but its re-check bound between points is not negative "
                f"at {what} (bound {rc.gap_bound:.3g}, P min eig {rc.P_min_bound:.3g})"
            )
    return rec


# --- the search -------------------------------------------------------------------------------
def _predicted_limit(verified: list[tuple[float, float]]) -> float | None:
    """Scale where the LMI margin ``t`` reaches 0, extrapolated linearly from the two largest
    verified scales ``(s, t)`` (``t`` falls with the rate, about linearly on the paper's loops;
    the certified limit lies a little below, where the re-check still closes)."""
    pts = sorted((s, t) for s, t in verified if t is not None and t > 0)
    if len(pts) < 2:
        return None
    (s1, t1), (s2, t2) = pts[-2], pts[-1]
    if not (t1 > t2 and s2 > s1):
        return None
    return s2 + t2 * (s2 - s1) / (t1 - t2)


def _search(run, s_start: float, rel_tol: float, cap: float, lo: float = 0.0,
            hint: float | None = None):  # fmt: skip
    """Largest verified scale: bracket by factors of 4 from ``s_start``, then shrink the
    bracket to ``hi/lo <= 1 + rel_tol``. ``run(s)`` returns an attempt record. Returns
    ``(rate, best attempt or None, capped)``; ``lo > 0`` is a scale already verified. ``hint``:
    a scale expected to verify, solved first; if it does, the bracket grows from it (by factors
    of 2), else the search descends from below it.

    Inside the bracket the next scale is where the LMI margin is extrapolated to vanish
    (:func:`_predicted_limit`) when that lies well inside it, else the geometric midpoint:
    the bracket shrinks at every step (by ``1 + rel_tol/2`` at least), so the search ends as a
    bisection would, usually in two or three solves instead of five."""
    best, hi, factor, verified = None, math.inf, 4.0, []

    def record(s, a):
        if a["verified"]:
            verified.append((s, a.get("margin")))
        return a

    if lo <= 0 and hint is not None and hint > 0:
        a = record(hint, run(hint))
        if a["verified"]:
            lo, best, factor = hint, a, 2.0
            s_start = min(s_start, 2.0 * hint) if s_start > hint else 2.0 * hint
        else:
            hi, s_start = hint, min(s_start, hint / 4.0)
    if lo <= 0 or hint is not None:
        zero = record(0.0, run(0.0))  # reused when another certificate of the family solved it
        if lo <= 0 and not zero["verified"]:
            return 0.0, zero, False
        best = best or zero
    s = max(s_start, factor * lo)
    if lo > 0 and math.isinf(hi):
        guess = _predicted_limit(verified)
        s = guess if guess is not None and lo * (1.0 + rel_tol) < guess < s else s
    while lo <= 0 or math.isinf(hi):  # bracket
        a = record(s, run(s))
        if a["verified"]:
            lo, best = s, a
            if s >= cap:
                return lo, best, True
            if math.isinf(hi):
                s = min(factor * s, cap)
        else:
            hi = s
            if lo <= 0:
                if s < 1e-6 * s_start:
                    return 0.0, best, False
                s /= 4.0
    margin = math.sqrt(1.0 + rel_tol)
    while hi / lo > 1.0 + rel_tol:
        s = math.sqrt(lo * hi)
        guess = _predicted_limit(verified)
        if guess is not None and lo * margin < guess < hi / margin:
            s = guess
        a = record(s, run(s))
        if a["verified"]:
            lo, best = s, a
        else:
            hi = s
    return lo, best, False


_SOLVER_MODULES = {"CLARABEL": "clarabel", "SCS": "scs"}
"""The Python module of each solver in :data:`SOLVERS` (what the direct engine imports)."""


def installed_solvers(engine: str = "direct") -> tuple[str, ...]:
    """The SDP solvers of :data:`SOLVERS` that ``engine`` can call.

    The direct engine looks for the solvers' modules without importing them (or cvxpy, which
    takes a second to import and probes every solver it knows); ``"cvxpy"`` asks cvxpy.
    """
    if engine == "cvxpy":
        import cvxpy as cp

        return tuple(s for s in SOLVERS if s in cp.installed_solvers())
    return tuple(s for s in SOLVERS if importlib.util.find_spec(_SOLVER_MODULES[s]) is not None)


def _solver_problem(solvers, engine: str) -> str | None:
    try:
        installed = installed_solvers(engine)
    except ImportError:
        return f"cvxpy is not installed ({INSTALL_HINT})"
    if not [s for s in solvers if s in installed]:
        return f"no SDP solver among {', '.join(solvers)} is installed ({INSTALL_HINT})"
    return None


def _missing_solver(family, shape, target, reason: str, started: float) -> RateCertificate:
    nan = math.nan
    return RateCertificate(
        family=family.name, sampled=family.sampled, kind=shape.kind, unit=shape.unit,
        rate=0.0, rate_is_lower_bound=False, common_p=False, degree=None, target=target,
        certified=False, verdict=f"not certified: {reason}", solver="", status="solver missing",
        lmi_margin=nan, recheck_max_eig=nan, gap_bound=nan, P_min_eig_bound=nan, n_grid=0,
        n_fine=0, n_solves=0, runtime_s=time.perf_counter() - started,
    )  # fmt: skip


def _verdict(shape, rate, capped, common, degree, target, best, attempts) -> tuple[bool, str]:
    form = {0: "common P", 1: "affine P(k)", 2: "quadratic P(k)"}.get(degree, "")
    if common:
        return True, "certified for any rate of change of k (common P)"
    if rate <= 0:
        reasons = [a["reason"] for a in attempts if a["scale"] == 0.0 and a["reason"]]
        if best is not None and best["verified"]:
            reasons = [a["reason"] for a in attempts if a["reason"]][-1:]
        return False, "not certified: " + (reasons[-1] if reasons else "no verified LMI")
    floor = "at least " if capped else ""
    text = f"up to {floor}{rate:.4g} {shape.unit} of {shape.kind} ({form})"
    if target is None:
        return True, f"certified {text}"
    if rate >= target:
        return True, f"certified {text}; the actuator reaches {target:.4g}"
    return (
        False,
        f"not certified at the {target:.4g} {shape.unit} the actuator reaches: certified {text}",
    )


def rate_certificate(
    family,
    shape: RateShape = UNIFORM,
    *,
    target: float | None = None,
    degrees: tuple[int, ...] = (1, 2),
    common_p: bool = True,
    n_grid: int = 31,
    refine: int = 10,
    rel_tol: float = 0.05,
    solvers: tuple[str, ...] = SOLVERS,
    engine: str = "direct",
    hint: float | None = None,
    shared: dict | None = None,
) -> RateCertificate:
    """Largest rate of change of ``k`` under which the family is certified stable.

    Parameters
    ----------
    family : LPVFamily
        Continuous or sampled closed-loop family (module docstring for the LMIs).
    shape : RateShape
        Form of the rate bound ``|k_dot| <= s w(k)``; default :data:`UNIFORM` (``s = nu``).
    target : float, optional
        The scale the actuator reaches [shape.unit]: the search starts there, and quadratic
        P is tried when affine P does not reach it.
    hint : float, optional
        A scale expected to be certified [shape.unit] (e.g. a uniform ``nu*`` over the largest
        weight of this shape, which the same P certifies): the search of the last degree solves
        there first and, when it holds, brackets upward from it by factors of 2.
    shared : dict, optional
        Solves at rate 0 of this family, shared between its certificates (the same programme
        whatever the rate shape): pass one dict to the certificates of one family to solve
        them once. Default: none shared.
    degrees : tuple of int
        Degrees of P(k) tried in order (1 affine, 2 quadratic); the next only if the previous
        does not certify ``target`` (or any positive rate, without a target). With a target,
        a degree that is not the last is first solved at the target alone: when that fails, the
        search moves on to the next degree without bisecting this one (a higher degree contains
        the lower one on the solve grid), and comes back to bisect it only if no later degree
        certifies a positive rate.
    common_p : bool
        First test a constant P (certifies any rate).
    n_grid : int
        Solve-grid points (uniform over the interval), >= 3.
    refine : int
        Re-check grid factor (``refine (n_grid - 1) + 1`` points), >= 2.
    rel_tol : float
        Bisection stops at ``hi/lo <= 1 + rel_tol``.
    solvers : tuple of str
        Solvers tried in order for each solve (cvxpy's names: ``"CLARABEL"``, ``"SCS"``).
    engine : {"direct", "cvxpy"}
        Hand the programme to the solver's own API, or state it in cvxpy (:mod:`._lmi`).

    Returns
    -------
    RateCertificate
        Never raises for an infeasible LMI, a solver failure or a missing solver: the verdict
        says why (``"not certified: LMI infeasible at nu = ..."``, ``"solver status ..."``).

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import scheduled_controller
    >>> from nsea_control.analysis.lpv import paper_family
    >>> cfg = Config()
    >>> fam = paper_family(cfg.actuator, scheduled_controller(cfg), k_min=30.0, k_max=300.0)
    >>> cert = rate_certificate(fam)
    >>> cert.common_p, cert.verdict, cert.gap_bound < 0
    (True, 'certified for any rate of change of k (common P)', True)
    """
    started = time.perf_counter()
    if engine not in ENGINES:
        from ..exceptions import ConfigError

        raise ConfigError("engine", f"unknown engine {engine!r}", ", ".join(ENGINES), "argument")
    problem = _solver_problem(solvers, engine)
    if problem is not None:
        return _missing_solver(family, shape, target, problem, started)
    grid_set = _LazyGrids.of(family, int(n_grid), int(refine))
    grids = grid_set[0]
    n, attempts = family.n, []

    def runner(degree):
        prog = Programme(n, int(n_grid), degree, family.sampled)

        def run(scale):
            key = (id(family), int(n_grid), int(refine), degree, tuple(solvers), engine)
            if scale == 0 and shared is not None and key in shared:
                first, its_shape = shared[key]
                reason = first["reason"].replace(_what(its_shape, 0.0), _what(shape, 0.0))
                attempts.append({**first, "reason": reason, "reused": True})
                return attempts[-1]
            attempts.append(_check(prog, grid_set, shape, scale, solvers, engine))
            if scale == 0 and shared is not None:
                shared[key] = (attempts[-1], shape)
            return attempts[-1]

        return run

    if common_p and runner(0)(0.0)["verified"]:
        return _result(
            family, shape, grids, target, math.inf, False, attempts[-1], attempts, started
        )
    w_max = float(shape.cell_weights(grids.k_fine[:-1], grids.k_fine[1:]).max())
    s0 = target or grids.coords.omega0 * (family.k_max - family.k_min) / max(w_max, 1e-300)
    rate, best, capped, skipped = 0.0, None, False, []
    for j, degree in enumerate(degrees):
        run, lo = runner(degree), rate
        if target is not None and j + 1 < len(degrees):
            probe = run(s0)  # s0 is the target: is it reachable with this degree at all?
            if not probe["verified"]:
                skipped.append(degree)
                best = best or probe
                continue
            lo = s0
        last = j + 1 == len(degrees)
        r, b, c = _search(run, s0, rel_tol, 1e3 * s0, lo=lo, hint=hint if last else None)
        if b is None and lo > rate:  # nothing verified above the probe: the probe is the best
            r, b, c = lo, probe, False
        if b is not None and b["verified"] and (r > rate or best is None or not best["verified"]):
            rate, best, capped = r, b, c
        elif best is None or not best["verified"]:
            best = b if b is not None else best
        if rate > 0 and (target is None or rate >= target):
            break
    for degree in skipped if rate <= 0 else ():  # no later degree certified: bisect these
        r, b, c = _search(runner(degree), s0, rel_tol, 1e3 * s0)
        if b is not None and b["verified"] and r > rate:
            rate, best, capped = r, b, c
            break
    return _result(family, shape, grids, target, rate, capped, best, attempts, started)


def _result(family, shape, grids, target, rate, capped, best, attempts, started):
    common = math.isinf(rate)
    ok = best is not None and best["verified"]
    degree = best["degree"] if ok else None
    certified, verdict = _verdict(shape, rate, capped, common, degree, target, best, attempts)
    rc = best.get("recheck") if best is not None else None
    nan = math.nan
    return RateCertificate(
        family=family.name, sampled=family.sampled, kind=shape.kind, unit=shape.unit,
        rate=float(rate), rate_is_lower_bound=bool(capped), common_p=common, degree=degree,
        target=target, certified=certified, verdict=verdict,
        solver=best["solver"] if best else "", status=best["status"] if best else "",
        lmi_margin=float(best["margin"]) if best and best["margin"] is not None else nan,
        recheck_max_eig=rc.max_eig if rc else nan, gap_bound=rc.gap_bound if rc else nan,
        P_min_eig_bound=rc.P_min_bound if rc else nan, n_grid=grids.grid_index.size,
        n_fine=rc.n_fine if rc else grids.k_fine.size,
        n_solves=sum(not a.get("reused") for a in attempts),
        runtime_s=time.perf_counter() - started,
        attempts=tuple({k: v for k, v in a.items() if k not in ("_P", "recheck", "reused")}
                       for a in attempts),
        coefficients=tuple(best["_P"]) if ok else (), coords=grids.coords if ok else None,
    )  # fmt: skip


def certify_at(
    family,
    scale: float,
    shape: RateShape = UNIFORM,
    *,
    degree: int = 1,
    n_grid: int = 31,
    refine: int = 10,
    solvers: tuple[str, ...] = SOLVERS,
    engine: str = "direct",
) -> dict[str, Any]:
    """One solve and re-check at a given rate: is the family certified at ``scale``?

    Parameters
    ----------
    family : LPVFamily
    scale : float
        Rate scale [shape.unit], >= 0 (``nu`` for :data:`UNIFORM`).
    shape : RateShape
    degree : {0, 1, 2}
        Degree of P(k).
    n_grid, refine, solvers, engine
        As :func:`rate_certificate`.

    Returns
    -------
    dict
        ``degree``, ``scale``, ``solver``, ``status``, ``margin`` (``t``), ``verified``,
        ``reason``, and (when solved) ``recheck_max_eig``, ``gap_bound``, ``P_min_eig_bound``,
        ``n_fine``.
    """
    problem = _solver_problem(solvers, engine)
    if problem is not None:
        return {"degree": degree, "scale": float(scale), "solver": "",
                "status": "solver missing", "margin": None, "verified": False,
                "reason": problem}  # fmt: skip
    grid_set = _LazyGrids.of(family, int(n_grid), int(refine))
    prog = Programme(family.n, int(n_grid), int(degree), family.sampled)
    rec = _check(prog, grid_set, shape, float(scale), solvers, engine)
    rc = rec.pop("recheck", None)
    rec.pop("_P", None)
    if rc is not None:
        rec.update(recheck_max_eig=rc.max_eig, gap_bound=rc.gap_bound,
                   P_min_eig_bound=rc.P_min_bound, n_fine=rc.n_fine)  # fmt: skip
    return rec
