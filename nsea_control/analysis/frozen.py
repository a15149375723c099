"""Frozen-time verdict: poles of ``A(k)`` over the whole interval ``[k_min, k_max]``, not a grid.

Continuous families are judged by the spectral abscissa ``a(k) = max Re lambda(A(k))`` [1/s]
(stable: ``a < 0``), sampled ones by the spectral radius ``rho(k) = max |lambda(Ad(k))|`` [-]
(stable: ``rho < 1``). Both are checked on a grid that is refined adaptively; between checked
points a Bauer-Fike bound covers the gap:

    if ``A(k_e) = V Lambda V^-1``, every eigenvalue of ``A(k)`` lies within
    ``kappa(V) ||A(k) - A(k_e)||_2 <= kappa(V) D |k - k_e|`` of one of ``A(k_e)``,

with ``D >= sup ||dA/dk||_2`` over the cell (:meth:`LPVFamily.dA_bound`, in balanced
coordinates). So ``a(k) <= a(k_e) + kappa_e D |k - k_e|`` from both ends of a cell, and the
largest value of the smaller cone (:func:`._numerics.cone_max`) bounds ``a`` over the cell. A
cell is split while that bound does not prove stability or exceeds the checked values by more
than ``slack`` times the stability margin (only while every checked value is stable), down to a
width of 1e-6 of the interval and within ``max_points``. Cells whose two ends are both unstable
are not split (they are unstable, not unproven).

Damping ratio ``zeta = -Re s/|s|`` and decay rate ``-max Re s`` [1/s] are reported at the checked
points, with ``s = ln(z)/Ts`` for a sampled family (poles at ``z = 0`` count as ``zeta = 1``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._numerics import Coordinates, cone_max, coordinates

__all__ = ["FrozenVerdict", "frozen_verdict"]


@dataclass(frozen=True)
class FrozenVerdict:
    """Frozen-time stability of a family over its stiffness interval."""

    family: str
    """Name of the family."""
    sampled: bool
    """``True``: spectral radius of the one-sample map; ``False``: spectral abscissa."""
    Ts: float | None
    """Sampling period [s] (sampled families)."""
    k_min: float
    """Lower end of the interval [Nm/rad]."""
    k_max: float
    """Upper end of the interval [Nm/rad]."""
    k: np.ndarray = field(repr=False)
    """Checked stiffnesses [Nm/rad], shape (m,), increasing."""
    value: np.ndarray = field(repr=False)
    """Spectral abscissa [1/s] or spectral radius [-] at ``k``, shape (m,)."""
    bound: float
    """Upper bound of the abscissa [1/s] / radius [-] over the whole interval (Bauer-Fike)."""
    k_bound: float
    """Stiffness of the cell where ``bound`` is attained [Nm/rad]."""
    stable: bool
    """``bound < 0`` (continuous) or ``bound < 1`` (sampled): stable at every frozen k."""
    worst: float
    """Largest checked abscissa [1/s] / radius [-]."""
    k_worst: float
    """Where ``worst`` occurs [Nm/rad]."""
    worst_damping: float
    """Smallest damping ratio over the checked points [-]."""
    k_worst_damping: float
    """Where it occurs [Nm/rad]."""
    worst_decay_rate: float
    """Smallest decay rate ``-max Re s`` over the checked points [1/s]."""
    k_worst_decay: float
    """Where it occurs [Nm/rad]."""
    decay_rate_bound: float
    """Decay rate guaranteed over the interval: ``-bound`` or ``-ln(bound)/Ts`` [1/s]."""
    unproven: tuple[tuple[float, float], ...]
    """Stiffness intervals [Nm/rad] where stability is not proven (unstable or unresolved)."""
    n_rounds: int
    """Refinement rounds used."""
    message: str
    """One-line verdict."""

    @property
    def n_points(self) -> int:
        """Number of checked stiffnesses."""
        return int(self.k.size)

    def to_dict(self) -> dict[str, Any]:
        """Scalars of the verdict (arrays left out; ``n_points`` in)."""
        keys = (
            "family", "sampled", "Ts", "k_min", "k_max", "bound", "k_bound", "stable", "worst",
            "k_worst", "worst_damping", "k_worst_damping", "worst_decay_rate", "k_worst_decay",
            "decay_rate_bound", "n_rounds", "message",
        )  # fmt: skip
        out = {key: getattr(self, key) for key in keys}
        out["unproven"] = [list(iv) for iv in self.unproven]
        out["n_points"] = self.n_points
        return out

    def plot(self, ax=None):
        """Spectral abscissa / radius over k (:func:`nsea_control.plotting.plot_frozen`)."""
        from ..plotting import plot_frozen

        return plot_frozen([self], ax=ax)


def _point_data(family, coords: Coordinates, k: np.ndarray) -> dict[str, np.ndarray]:
    """Abscissa/radius, eigenvector condition number, damping, decay rate at ``k``."""
    A = coords.matrices(family.A(k)) * coords.omega0  # balanced, physical time
    lam, V = np.linalg.eig(A)
    kappa = np.linalg.cond(V)
    kappa = np.where(np.isfinite(kappa), kappa, np.inf)
    if family.sampled:
        value = np.abs(lam).max(axis=1)
        z = lam.astype(complex)  # eig returns real eigenvalues as reals: log(-0.5) is complex
        with np.errstate(divide="ignore"):
            s = np.where(z != 0, np.log(np.where(z != 0, z, 1.0)) / family.Ts, -np.inf)
    else:
        value, s = lam.real.max(axis=1), lam
    mag = np.abs(s)
    finite = np.isfinite(mag) & (mag > 0)
    zeta = np.where(finite, -s.real / np.where(finite, mag, 1.0), 1.0)
    zeta = np.where(mag == 0, 0.0, zeta)
    return {"value": value, "kappa": kappa, "zeta": zeta.min(axis=1), "decay": -s.real.max(axis=1)}


def _cell_slopes(family, coords: Coordinates, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``D`` per cell: bound of ``||dA/dk||_2`` in balanced coordinates, physical time."""
    return coords.bound_norm(family.dA_bound(lo, hi)) * coords.omega0


def _cell_bounds(k, pts, D):
    h = np.diff(k)
    sa, sb = pts["kappa"][:-1] * D, pts["kappa"][1:] * D
    with np.errstate(invalid="ignore"):
        return cone_max(pts["value"][:-1], pts["value"][1:], sa, sb, h)


def _to_refine(k, pts, bounds, threshold, slack, budget):
    """Cells to split: those that leave stability unproven (unless both ends are unstable), and
    those whose bound exceeds the worst checked value by more than ``slack`` times its margin
    (they set a loose overall bound), down to a width of 1e-6 of the interval."""
    lo_val, hi_val = pts["value"][:-1], pts["value"][1:]
    both_unstable = (lo_val >= threshold) & (hi_val >= threshold)
    worst = float(pts["value"].max())
    unproven = ~(bounds < threshold) & ~both_unstable
    loose = (bounds > worst + slack * abs(threshold - worst)) & (worst < threshold)
    wide = np.diff(k) > 1e-6 * (k[-1] - k[0])
    cells = np.flatnonzero((unproven | loose) & wide)
    if cells.size > budget:  # spend the budget where the bound is worst
        cells = np.sort(cells[np.argsort(-(bounds[cells] - threshold))[: max(budget, 0)]])
    return cells


def _refine(family, coords, k, pts, D, cells):
    mids = 0.5 * (k[cells] + k[cells + 1])
    new = _point_data(family, coords, mids)
    D_left = _cell_slopes(family, coords, k[cells], mids)
    D_right = _cell_slopes(family, coords, mids, k[cells + 1])
    k = np.insert(k, cells + 1, mids)
    pts = {key: np.insert(pts[key], cells + 1, new[key]) for key in pts}
    D = np.insert(D, cells + 1, D_right)
    D[cells + np.arange(cells.size)] = D_left
    return k, pts, D


def _intervals(k, bad_cells) -> tuple[tuple[float, float], ...]:
    out: list[list[float]] = []
    for c in bad_cells:
        if out and out[-1][1] >= k[c]:
            out[-1][1] = float(k[c + 1])
        else:
            out.append([float(k[c]), float(k[c + 1])])
    return tuple((a, b) for a, b in out)


def frozen_verdict(
    family,
    *,
    n_initial: int = 257,
    max_points: int = 20_000,
    max_rounds: int = 20,
    slack: float = 0.1,
) -> FrozenVerdict:
    """Frozen-time stability of ``A(k)`` over ``[k_min, k_max]``, with a bound between points.

    Parameters
    ----------
    family : LPVFamily
    n_initial : int
        Uniform starting grid, >= 2.
    max_points : int
        Budget of checked stiffnesses.
    max_rounds : int
        Refinement rounds at most.
    slack : float
        A cell is split while its bound exceeds its checked values by more than ``slack``
        times their distance to the stability boundary [-].

    Returns
    -------
    FrozenVerdict

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import scheduled_controller
    >>> from nsea_control.analysis.lpv import paper_family
    >>> cfg = Config()
    >>> fam = paper_family(cfg.actuator, scheduled_controller(cfg), k_min=30.0, k_max=300.0)
    >>> v = frozen_verdict(fam)
    >>> v.stable, round(v.worst, 1), v.bound < 0.9 * v.worst
    (True, -31.0, True)
    """
    coords = coordinates(family)
    threshold = 1.0 if family.sampled else 0.0
    k = np.linspace(family.k_min, family.k_max, max(int(n_initial), 2))
    pts = _point_data(family, coords, k)
    D = _cell_slopes(family, coords, k[:-1], k[1:])
    rounds = 0
    for rounds in range(1, max_rounds + 1):  # noqa: B007
        bounds = _cell_bounds(k, pts, D)
        cells = _to_refine(k, pts, bounds, threshold, slack, max_points - k.size)
        if cells.size == 0:
            break
        k, pts, D = _refine(family, coords, k, pts, D, cells)
    bounds = _cell_bounds(k, pts, D)
    return _verdict(family, k, pts, bounds, threshold, rounds)


def _verdict(family, k, pts, bounds, threshold, rounds) -> FrozenVerdict:
    c = int(np.argmax(bounds))
    bound = float(max(bounds[c], pts["value"].max()))
    stable = bool(bound < threshold)
    iw, iz, idc = (int(np.argmax(pts["value"])), int(np.argmin(pts["zeta"])),
                   int(np.argmin(pts["decay"])))  # fmt: skip
    if family.sampled:
        decay_bound = -math.log(bound) / family.Ts if bound > 0 else math.inf
    else:
        decay_bound = -bound
    unproven = _intervals(k, np.flatnonzero(~(bounds < threshold)))
    what = "spectral radius" if family.sampled else "spectral abscissa"
    unit = "" if family.sampled else " 1/s"
    if stable:
        message = (
            f"stable at every frozen k in [{k[0]:g}, {k[-1]:g}] Nm/rad: {what} <= {bound:.4g}{unit}"
        )
    else:
        where = ", ".join(f"[{a:.4g}, {b:.4g}]" for a, b in unproven[:3])
        state = "unstable" if pts["value"].max() >= threshold else "not proven stable"
        message = (
            f"{state} at frozen k in {where} Nm/rad ({what} up to "
            f"{pts['value'].max():.4g}{unit} at k = {k[iw]:.4g} Nm/rad)"
        )
    return FrozenVerdict(
        family=family.name, sampled=family.sampled, Ts=family.Ts, k_min=family.k_min,
        k_max=family.k_max, k=k, value=pts["value"], bound=bound,
        k_bound=float(0.5 * (k[c] + k[c + 1])), stable=stable, worst=float(pts["value"][iw]),
        k_worst=float(k[iw]), worst_damping=float(pts["zeta"][iz]), k_worst_damping=float(k[iz]),
        worst_decay_rate=float(pts["decay"][idc]), k_worst_decay=float(k[idc]),
        decay_rate_bound=float(decay_bound), unproven=unproven, n_rounds=rounds, message=message,
    )  # fmt: skip
