"""Design-space studies of the magnet element (SPEC section 2, the paper's Figs. of Sec. II).

- :func:`beta_max_study`: magnet angle ``beta_max`` against ``alpha_max`` for several ``N`` (eq 1);
- :func:`n_study`: torque and stiffness over deflection for ``N`` in {3, 5, 8, 10, 15} with a
  30 x 2.6 x 12 mm box (b = 30 radial, a = 2.6, h = 12), ``beta_max = 10 deg``, ``R2 = 60 mm``;
- :func:`r2_study`: ``R2`` in 50..250 mm, ``beta = 10 deg``, ``N = 10``, ``h = 12 mm``, box
  (``b = R2/2``, largest ``a``) and arc (``R1 = 24 mm``): magnet volume, peak torque, k0, torque
  and stiffness densities.

All use the physics pair force, unscaled, with the disk cache.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._version import __version__
from .force import physics_force_curve
from .geometry import GRADES, ElementGeometry, beta_max, box_max_thickness
from .slice_model import ElementMetrics, ElementProfile, element_metrics

__all__ = [
    "BetaMaxStudy",
    "NStudy",
    "R2Study",
    "beta_max_study",
    "n_study",
    "r2_study",
]

R2_TABLE_COLUMNS = (
    "R2_mm",
    "magnet_volume_mm3",
    "tau_max_Nm",
    "k0_Nm_per_rad",
    "tau_density_Nm_per_mm3",
    "k_density_Nm_per_rad_mm3",
)
"""Columns of the R2 study tables (``table_box.csv``, ``table_arc.csv``)."""


@dataclass(frozen=True)
class BetaMaxStudy:
    """``beta_max(alpha_max)`` for several ``N`` (eq 1)."""

    N: tuple
    """Segment counts [-]."""
    alpha_max: np.ndarray = field(repr=False)
    """Deflection ranges [rad], shape (n,)."""
    beta_max: np.ndarray = field(repr=False)
    """Magnet angle [rad], shape (len(N), n); NaN where no magnet fits (``beta_max <= 0``)."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "N": list(self.N),
            "alpha_max_deg": np.degrees(self.alpha_max).tolist(),
            "beta_max_deg": np.degrees(self.beta_max).tolist(),
        }

    def plot(self, ax=None):
        from ..plotting import plot_beta_max

        return plot_beta_max(self, ax=ax)


def _values(name: str, values, kind: type) -> tuple:
    """``values`` as a tuple of ``kind``: one number is one item, a string is refused (a string
    would otherwise be iterated letter by letter: ``"35"`` is not ``(3, 5)``)."""
    from ..exceptions import ConfigError

    if isinstance(values, str | bytes):
        raise ConfigError(
            name, f"expected numbers, got the string {values!r}", "a list of numbers", "argument"
        )
    items = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    if items.size == 0 or not np.all(np.isfinite(items)) or np.any(items <= 0):
        raise ConfigError(name, f"needs positive numbers, got {values!r}", "values > 0", "argument")
    if kind is int and not np.all(items == np.round(items)):
        raise ConfigError(name, f"needs integers, got {values!r}", "whole numbers", "argument")
    return tuple(kind(v) for v in items)


def beta_max_study(
    N_values: Sequence[int] = (2, 3, 5, 8, 10, 15), *, alpha_max_deg_max: float = 30.0, n=301
) -> BetaMaxStudy:
    """Eq 1 over a grid of ``alpha_max`` in [0, ``alpha_max_deg_max``] deg.

    Examples
    --------
    >>> s = beta_max_study((3,), n=3, alpha_max_deg_max=20)
    >>> np.degrees(s.beta_max[0]).round(6).tolist()
    [60.0, 50.0, 40.0]
    """
    N_values = _values("N_values", N_values, int)
    a = np.radians(np.linspace(0.0, alpha_max_deg_max, n))
    b = beta_max(np.asarray(N_values)[:, None], a[None, :])
    return BetaMaxStudy(tuple(int(x) for x in N_values), a, np.where(b > 0, b, np.nan))


@dataclass(frozen=True)
class NStudy:
    """Torque and stiffness curves for several ``N`` at fixed magnet size and ``beta``."""

    N: tuple
    """Segment counts [-]."""
    metrics: tuple
    """:class:`ElementMetrics` per ``N``."""
    description: str
    """What is fixed."""
    version: str = __version__
    """Toolbox version."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "N": list(self.N),
            "description": self.description,
            "elements": [m.summary() for m in self.metrics],
        }

    def plot(self, ax=None):
        from ..plotting import plot_n_study

        return plot_n_study(self, ax=ax)


def _metrics(g: ElementGeometry, use_cache: bool, cache_dir) -> ElementMetrics:
    return element_metrics(
        ElementProfile(g, physics_force_curve(g, use_cache=use_cache, directory=cache_dir))
    )


def n_study(
    N_values: Sequence[int] = (3, 5, 8, 10, 15),
    *,
    a_mm: float = 2.6,
    b_mm: float = 30.0,
    h_mm: float = 12.0,
    beta_deg: float = 10.0,
    R2_mm: float = 60.0,
    grade: str = "N52",
    use_cache: bool = True,
    cache_dir=None,
) -> NStudy:
    """Element curves for each ``N`` with ``alpha_max = 180/N - beta`` (eq 1).

    Returns
    -------
    NStudy
    """
    N_values = _values("N_values", N_values, int)
    out = []
    for N in N_values:
        g = ElementGeometry(
            shape="box",
            N=int(N),
            alpha_max=math.radians(180.0 / N - beta_deg),
            R1=(R2_mm - b_mm) * 1e-3,
            R2=R2_mm * 1e-3,
            h=h_mm * 1e-3,
            J=GRADES[grade],
            a=a_mm * 1e-3,
            grade=grade,
        )
        out.append(_metrics(g, use_cache, cache_dir))
    desc = (
        f"box {b_mm:g} x {a_mm:g} x {h_mm:g} mm (b x a x h), beta = {beta_deg:g} deg, "
        f"R2 = {R2_mm:g} mm, {grade}"
    )
    return NStudy(tuple(int(n) for n in N_values), tuple(out), desc)


@dataclass(frozen=True)
class R2Study:
    """Figures of merit over the outer radius for box and arc magnets."""

    R2: np.ndarray = field(repr=False)
    """Outer radii [m], shape (n,)."""
    box: dict = field(repr=False)
    """Column name -> values, shape (n,), in the units of :data:`R2_TABLE_COLUMNS`."""
    arc: dict = field(repr=False)
    """As ``box``, for arc magnets."""
    description: str
    """What is fixed."""
    version: str = __version__
    """Toolbox version."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "description": self.description,
            "box": {k: np.asarray(v).tolist() for k, v in self.box.items()},
            "arc": {k: np.asarray(v).tolist() for k, v in self.arc.items()},
        }

    def plot(self, shape: str = "box", ax=None):
        from ..plotting import plot_r2_study

        return plot_r2_study(self, shape=shape, ax=ax)


def _row(R2: float, m: ElementMetrics) -> list[float]:
    return [
        R2 * 1e3,
        m.magnet_volume * 1e9,
        m.peak_torque,
        m.k0,
        m.torque_density * 1e-9,
        m.stiffness_density * 1e-9,
    ]


def r2_study(
    R2_mm: Sequence[float] = tuple(range(50, 251, 25)),
    *,
    N: int = 10,
    beta_deg: float = 10.0,
    h_mm: float = 12.0,
    R1_arc_mm: float = 24.0,
    grade: str = "N52",
    use_cache: bool = True,
    cache_dir=None,
) -> R2Study:
    """Box (``b = R2/2``, largest ``a``) and arc (``R1 = R1_arc_mm``) elements over ``R2``.

    Returns
    -------
    R2Study
    """
    R2_mm = _values("R2_mm", R2_mm, float)
    alpha_max = math.radians(180.0 / N - beta_deg)
    beta = math.radians(beta_deg)
    rows_box, rows_arc = [], []
    J = GRADES[grade]
    for R2m in R2_mm:
        R2 = R2m * 1e-3
        b = R2 / 2
        a = float(box_max_thickness(R2, b, beta))
        common = {"N": N, "alpha_max": alpha_max, "R2": R2, "h": h_mm * 1e-3, "J": J}
        gb = ElementGeometry(shape="box", R1=R2 - b, a=a, grade=grade, **common)
        ga = ElementGeometry(shape="arc", R1=R1_arc_mm * 1e-3, grade=grade, **common)
        rows_box.append(_row(R2, _metrics(gb, use_cache, cache_dir)))
        rows_arc.append(_row(R2, _metrics(ga, use_cache, cache_dir)))
    tb, ta = np.array(rows_box), np.array(rows_arc)
    desc = (
        f"N = {N}, beta = {beta_deg:g} deg (alpha_max = {math.degrees(alpha_max):g} deg), "
        f"h = {h_mm:g} mm, {grade}; box b = R2/2 with the largest a (eq 3); arc R1 = "
        f"{R1_arc_mm:g} mm"
    )
    return R2Study(
        np.asarray(R2_mm, dtype=float) * 1e-3,
        {c: tb[:, j] for j, c in enumerate(R2_TABLE_COLUMNS)},
        {c: ta[:, j] for j, c in enumerate(R2_TABLE_COLUMNS)},
        desc,
    )
