"""Requirement-driven design search over a magnet catalogue (``nsea design``).

The design space: every catalogue size (either pole-face side radial, the other axial; the
thickness along the magnetisation is the box thickness ``a``) in every grade it is offered in,
every ``N`` and ``alpha_max`` of ``[search]`` (eq 1 gives ``beta = pi/N - alpha_max``), and
``R2_steps`` outer radii on a grid of ``R2_step_mm`` from the smallest at which the two boxes of
a segment fit (eq 3: ``R2 >= b + a / tan(beta/2)``, ``R1 = R2 - b``).

Stages, cheapest first:

1. element: the slice model (eqs 4-6) of every candidate, vectorised
   (:class:`~.evaluate.BoxBatch`): peak torque, ``k0``, ``k_max``, magnet volume; the geometric
   and static requirements (torque range, base stiffness, deflection, ``R2``, ``h``, volume)
   prune;
2. loop, for the survivors: the stiffness at each preload (Newton on the slice model), the LQR
   gains there (:func:`~nsea_control.design.lqr.lqr_sweep`, closed form) and the linearised
   loop: small-signal bandwidth at the preloads and transparency error (closed form for the
   paper's plant, checked against :mod:`nsea_control.analysis.loop`; python-control on a
   stiffness grid when the config turns extensions on);
3. ranking of the designs that meet every requirement (magnet volume against the smallest
   relative margin, ``[requirements] volume_weight``), the Pareto front (least magnet volume,
   widest bandwidth, least transparency error), and for the ``top`` few their config, checked
   with the config's own element model and the non-linear studies (step responses, stepped-sine
   bandwidth at the preloads, transparency).

When no candidate meets every requirement, the closest ones (least summed relative shortfall)
are reported with the requirement each misses and by how much: a result, not an error.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..._version import __version__
from ...config import dump_config
from ...element.force import box_pair_force
from ...element.geometry import GRADES, NDFEB_DENSITY
from ...exceptions import ConfigError
from ...params import (
    Config,
    ElementParams,
    RequirementsParams,
    SearchParams,
)
from .catalog import MagnetCatalog, read_catalog
from .evaluate import BoxBatch, loop_metrics, loop_metrics_general

__all__ = [
    "MARGIN_CAP",
    "REQUIREMENTS",
    "DesignRecord",
    "DesignSearch",
    "Requirement",
    "bandwidth_objective",
    "candidate_space",
    "design_config",
    "design_search",
    "pareto_front",
]


@dataclass(frozen=True)
class Requirement:
    """How one ``[requirements]`` key is judged."""

    key: str
    """The ``[requirements]`` key."""
    metric: str
    """Column of the candidate table it is judged on."""
    sense: str
    """``"min"`` (metric >= value), ``"max"`` (metric <= value) or ``"eq"`` (within ``tol``)."""
    unit: str
    """Unit of the value."""
    label: str
    """What the metric is, for the messages."""
    stage: str
    """``"element"`` (cheap, prunes) or ``"loop"`` (the closed loop)."""
    tol: float = 0.0
    """Tolerance of an ``"eq"`` requirement [unit]."""


REQUIREMENTS: dict[str, Requirement] = {
    r.key: r
    for r in (
        Requirement("torque_range_Nm", "peak_torque_Nm", "min", "Nm", "peak torque", "element"),
        Requirement(
            "min_base_stiffness_Nm_per_rad",
            "k0_Nm_per_rad",
            "min",
            "Nm/rad",
            "base stiffness k0",
            "element",
        ),
        Requirement(
            "min_deflection_deg", "alpha_max_deg", "min", "deg", "deflection range", "element"
        ),
        Requirement("max_R2_mm", "R2_mm", "max", "mm", "outer radius R2", "element"),
        Requirement("h_mm", "h_mm", "eq", "mm", "axial magnet height", "element", tol=0.01),
        Requirement("max_h_mm", "h_mm", "max", "mm", "axial magnet height", "element"),
        Requirement(
            "max_magnet_volume_mm3",
            "magnet_volume_total_mm3",
            "max",
            "mm^3",
            "magnet volume (all magnets)",
            "element",
        ),
        Requirement(
            "min_bandwidth_hz",
            "bandwidth_min_hz",
            "min",
            "Hz",
            "small-signal bandwidth (lowest over the preloads)",
            "loop",
        ),
        Requirement(
            "max_transparency_error_Nm",
            "transparency_error_Nm",
            "max",
            "Nm",
            "transparency error",
            "loop",
        ),
    )
}
"""Every requirement key, with the metric it is judged on (SPEC section 2 and 8)."""


MARGIN_CAP = 0.25
"""Relative margins count in the ranking up to this (a design 25 % beyond every requirement is
as good as one 100 % beyond: oversizing is paid in magnet volume, not rewarded)."""


def _preload_tag(p: float) -> str:
    return f"{p:g}".replace("-", "m").replace(".", "p")


# --- the design space -------------------------------------------------------------------------
def candidate_space(catalog: MagnetCatalog, search: SearchParams) -> dict[str, np.ndarray]:
    """Every candidate design of the catalogue and ``[search]``, as columns.

    Returns
    -------
    dict of str to ndarray
        Columns of shape (n,): ``size`` (catalogue row), ``grade`` (str), ``J_T``, ``a_mm``,
        ``b_mm``, ``h_mm``, ``N``, ``alpha_max_deg``, ``beta_deg``, ``R1_mm``, ``R2_mm``,
        ``R2_fit_mm`` (eq 3) and ``geometry`` (index of the ``J``-free geometry, shared by
        the grades of a size).

    Raises
    ------
    ConfigError
        ``search.grades`` leaves no catalogue size.
    """
    allowed = set(search.grades) if search.grades is not None else set(GRADES)
    rows: list[tuple] = []
    geoms: dict[tuple, int] = {}
    step = search.R2_step_mm
    for i in range(len(catalog)):
        grades = [g for g in catalog.grades[i] if g in allowed]
        if not grades:
            continue
        L, W, T = catalog.length_mm[i], catalog.width_mm[i], catalog.thickness_mm[i]
        for b, h in ((L, W), (W, L)) if L != W else ((L, W),):
            for N in search.N:
                for am in sorted(set(search.alpha_max_deg_values)):
                    beta = 180.0 / N - am
                    if beta <= 1e-6:
                        continue  # no room for magnets (eq 1)
                    fit = b + T / math.tan(math.radians(beta) / 2)
                    first = math.ceil(fit / step - 1e-9)
                    for j in range(search.R2_steps):
                        R2 = step * (first + j)
                        key = (i, b, h, N, am, R2)
                        gi = geoms.setdefault(key, len(geoms))
                        for g in grades:
                            rows.append((i, g, GRADES[g], T, b, h, N, am, beta, R2 - b, R2, fit,
                                         gi))  # fmt: skip
    if not rows:
        raise ConfigError("search.grades", f"{list(search.grades or ())} leave no size of the "
                          f"catalogue {catalog.source}",
                          "grades the catalogue lists: " + ", ".join(GRADES))  # fmt: skip
    names = ("size", "grade", "J_T", "a_mm", "b_mm", "h_mm", "N", "alpha_max_deg", "beta_deg",
             "R1_mm", "R2_mm", "R2_fit_mm", "geometry")  # fmt: skip
    cols = {n: np.array([r[j] for r in rows]) for j, n in enumerate(names)}
    for n in ("size", "N", "geometry"):
        cols[n] = cols[n].astype(int)
    return cols


# --- requirement checks -----------------------------------------------------------------------
def _margin(req: Requirement, value: np.ndarray, target: float) -> np.ndarray:
    """Relative margin: >= 0 meets (``eq``: 0 within tolerance), NaN value: -1 (a miss)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        if req.sense == "min":
            m = (value - target) / target
        elif req.sense == "max":
            m = (target - value) / target
        else:
            off = np.abs(value - target)
            m = np.where(off <= req.tol, 0.0, -off / target)
    return np.where(np.isfinite(m), m, -1.0)


def _judge(cols: dict, reqs: RequirementsParams, keys, rows=None) -> None:
    """Fill ``margin_<key>`` and ``pass_<key>`` (1, 0; -1 = not evaluated) for ``keys``."""
    n = cols["N"].size
    rows = np.arange(n) if rows is None else rows
    for key in keys:
        req = REQUIREMENTS[key]
        if f"margin_{key}" not in cols:
            cols[f"margin_{key}"] = np.full(n, np.nan)
            cols[f"pass_{key}"] = np.full(n, -1)
        m = _margin(req, cols[req.metric][rows], float(getattr(reqs, key)))
        cols[f"margin_{key}"][rows] = m
        cols[f"pass_{key}"][rows] = (m >= 0).astype(int)


def misses(cols: dict, reqs: RequirementsParams, i: int) -> list[dict[str, Any]]:
    """The requirements candidate ``i`` misses, each with its value and by how much."""
    out = []
    for key in reqs.stated:
        req = REQUIREMENTS[key]
        if cols[f"pass_{key}"][i] == 1:
            continue
        target = float(getattr(reqs, key))
        value = float(cols[req.metric][i])
        evaluated = cols[f"pass_{key}"][i] == 0
        if not evaluated:
            shortfall = math.nan
            text = f"{key}: not evaluated (pruned by the element stage)"
        elif not math.isfinite(value):
            shortfall = math.nan
            why = ("a preload is beyond its peak torque "
                   f"{float(cols['peak_torque_Nm'][i]):.4g} Nm")  # fmt: skip
            text = f"{key}: {req.label} not defined ({why})"
        else:
            shortfall = abs(value - target) if req.sense == "eq" else abs(target - value)
            op = {"min": "<", "max": ">", "eq": "!="}[req.sense]
            text = (
                f"{key}: {req.label} {value:.4g} {req.unit} {op} {target:.4g} {req.unit}, "
                f"misses by {shortfall:.3g} {req.unit} ({100 * shortfall / target:.3g} %)"
            )
        out.append({
            "requirement": key, "metric": req.metric, "value": value, "required": target,
            "unit": req.unit, "shortfall": shortfall,
            "shortfall_pct": 100 * shortfall / target if math.isfinite(shortfall) else None,
            "text": text,
        })  # fmt: skip
    return out


def pareto_front(objectives: np.ndarray) -> np.ndarray:
    """Which rows are not dominated (every objective minimised).

    Parameters
    ----------
    objectives : ndarray, shape (n, m)
        Finite objective values, all to be minimised.

    Returns
    -------
    ndarray of bool, shape (n,)

    Examples
    --------
    >>> pareto_front(np.array([[1.0, 3.0], [2.0, 2.0], [2.0, 3.0], [3.0, 1.0]])).tolist()
    [True, True, False, True]
    """
    X = np.asarray(objectives, dtype=float)
    n = X.shape[0]
    keep = np.ones(n, dtype=bool)
    for start in range(0, n, 512):
        block = X[start : start + 512]
        le = np.all(X[None, :, :] <= block[:, None, :], axis=-1)
        lt = np.any(X[None, :, :] < block[:, None, :], axis=-1)
        keep[start : start + 512] = ~np.any(le & lt, axis=1)
    return keep


# --- the design as a config ---------------------------------------------------------------------
def _round_sig(x: float, up: bool, digits: int = 3) -> float:
    if not (math.isfinite(x) and x > 0):
        return x
    e = math.floor(math.log10(x)) - digits + 1
    q = x / 10.0**e
    return (math.ceil(q - 1e-9) if up else math.floor(q + 1e-9)) * 10.0**e


def design_config(base: Config, row: dict[str, Any], *, force_scale: float = 1.0,
                  name: str = "design", note: str = "") -> Config:  # fmt: skip
    """The config of one candidate: ``base`` (actuator, LQR, extensions ...) with its element.

    ``[profile] kind = "element"``, ``[element]`` the candidate's box geometry and grade (physics
    force, ``quoted_max_force_N`` when ``force_scale != 1``), the schedule grid and the fixed-gain
    comparisons ``k_low``/``k_high`` over the element's stiffness range (``k0`` to
    ``k(alpha_max - 0.5 deg)``), step levels ``(0, T/10), (0.4 T, T/2), (0.9 T, T)`` and tracking
    and transparency levels ``0`` and ``T - amplitude``, with ``T`` the required torque range
    (at most 0.95 of the peak torque); ``[requirements]`` and ``[search]`` are left out.

    Parameters
    ----------
    base : Config
    row : dict
        One candidate (the columns of :func:`candidate_space` and the element metrics).
    force_scale : float
        ``[search] force_scale``.
    name, note : str
        Config name, and the provenance line its source names.

    Returns
    -------
    Config
    """
    a, b, h, J = (float(row[k]) for k in ("a_mm", "b_mm", "h_mm", "J_T"))
    quoted = None
    if force_scale != 1.0:
        quoted = force_scale * float(box_pair_force(0.0, a * 1e-3, b * 1e-3, h * 1e-3, J))
    density = base.element.density_kg_m3 if base.element is not None else NDFEB_DENSITY
    element = ElementParams(shape="box", N=int(row["N"]), alpha_max_deg=float(row["alpha_max_deg"]),
                            R2_mm=float(row["R2_mm"]), b_mm=b, a_mm=a, h_mm=h,
                            grade=str(row["grade"]), force_source="physics",
                            quoted_max_force_N=quoted, density_kg_m3=density)  # fmt: skip
    k_lo = _round_sig(float(row["k0_Nm_per_rad"]), up=False)
    k_hi = max(_round_sig(float(row["k_max_Nm_per_rad"]), up=False), _round_sig(2 * k_lo, True))
    schedule = dataclasses.replace(base.schedule, k_min=k_lo, k_max=k_hi, k_values=None)
    # whole numbers: the studies name their linear SEAs "linear_k<k>", and python-control
    # refuses a system name with a '.'
    controller = dataclasses.replace(
        base.controller,
        k_low=float(max(1, math.floor(k_lo))),
        k_high=float(max(2, math.floor(k_hi))),
    )
    peak = float(row["peak_torque_Nm"])
    T = min(float(row.get("torque_target_Nm", peak)), _round_sig(0.95 * peak, up=False))
    step = dataclasses.replace(base.step, levels_Nm=((0.0, 0.1 * T), (0.4 * T, 0.5 * T),
                                                     (0.9 * T, T)))  # fmt: skip
    amp = min(base.tracking.amplitude_Nm, 0.5 * T)
    tracking = dataclasses.replace(base.tracking, amplitude_Nm=amp, offsets_Nm=(0.0, T - amp))
    transparency = dataclasses.replace(base.transparency, tau_refs_Nm=(0.0, T - amp))
    profile = dataclasses.replace(base.profile, kind="element")
    return dataclasses.replace(base, element=element, profile=profile, schedule=schedule,
        controller=controller, step=step, tracking=tracking, transparency=transparency,
        requirements=None, search=None,
        name=name, source=note or name, file="", overrides=())  # fmt: skip


# --- results -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DesignRecord:
    """One reported design: a ranked one that meets every requirement, or a closest miss."""

    rank: int
    """1-based rank among the reported designs."""
    index: int
    """Row of the candidate table (``id`` in ``designs.csv``)."""
    feasible: bool
    """Meets every stated requirement (small-signal)."""
    row: dict
    """Its columns of the candidate table."""
    misses: tuple
    """Requirements it misses: dicts with ``requirement``, ``value``, ``required``, ``unit``,
    ``shortfall`` and ``shortfall_pct`` (empty when feasible)."""
    config: Config = field(repr=False)
    """Its ready config."""
    toml: str = field(repr=False)
    """The config as TOML (what ``design_<rank>.toml`` holds)."""
    check: dict = field(default_factory=dict)
    """The config's own element model and the non-linear studies: ``peak_torque_Nm``,
    ``k0_Nm_per_rad``, ``k_max_Nm_per_rad``, ``model_rel_diff`` (largest relative difference to
    the search's numbers), ``step`` (records of the gs controller), ``bandwidth_nonlinear_hz``
    (per preload), ``transparency_error_nonlinear_Nm``; empty when not run."""

    def summary(self) -> dict[str, Any]:
        """Flat dict for ``summary.json``."""
        keys = ("size", "grade", "a_mm", "b_mm", "h_mm", "N", "alpha_max_deg", "beta_deg",
                "R1_mm", "R2_mm", "peak_torque_Nm", "k0_Nm_per_rad", "k_max_Nm_per_rad",
                "magnet_volume_total_mm3", "magnet_mass_kg", "bandwidth_min_hz",
                "transparency_error_Nm", "min_margin", "mean_margin", "score")  # fmt: skip
        out: dict[str, Any] = {"rank": self.rank, "id": self.index, "feasible": self.feasible}
        out.update({k: self.row[k] for k in keys if k in self.row})
        out["misses"] = list(self.misses)
        out.update(self.check)
        return out


@dataclass(frozen=True)
class DesignSearch:
    """The result of :func:`design_search`."""

    columns: dict = field(repr=False)
    """Candidate table: column name -> array, shape (n_candidates,) (``designs.csv``)."""
    requirements: RequirementsParams
    """The requirements searched for."""
    search: SearchParams
    """The design space."""
    catalog: MagnetCatalog = field(repr=False)
    """The magnet catalogue."""
    designs: tuple
    """:class:`DesignRecord` of the ranked feasible designs (at most ``top``), or of the
    closest ones when none is feasible."""
    pareto: np.ndarray = field(repr=False)
    """Rows of the Pareto front among the feasible designs, shape (n_pareto,)."""
    loop_engine: str
    """How the linearised loops were computed."""
    timings: dict
    """Seconds per stage: ``element_s``, ``loop_s``, ``check_s``, ``total_s``."""
    config: Config = field(repr=False)
    """The requirements config."""
    version: str = __version__
    """nsea-control version."""

    @property
    def n_candidates(self) -> int:
        """Candidates evaluated [-]."""
        return int(self.columns["N"].size)

    @property
    def n_feasible(self) -> int:
        """Candidates that meet every requirement [-]."""
        return int(np.sum(self.columns["feasible"] == 1))

    @property
    def bandwidth_column(self) -> str:
        """Column of the bandwidth the Pareto front maximises (:func:`bandwidth_objective`)."""
        return bandwidth_objective(self.requirements)

    @property
    def success(self) -> bool:
        """Whether a design meets every requirement."""
        return self.n_feasible > 0

    def headline(self) -> str:
        """One line: what was found."""
        n = self.n_candidates
        if self.success:
            d = self.designs[0].row
            return (f"{self.n_feasible} of {n} candidate designs meet the requirements; best: "
                    f"{_design_text(d)}")  # fmt: skip
        d = self.designs[0] if self.designs else None
        worst = "; ".join(m["text"] for m in d.misses) if d else ""
        return (f"no design meets the requirements ({n} candidates of the catalogue); closest: "
                f"{_design_text(d.row) if d else '-'}: {worst}")  # fmt: skip

    def table_columns(self) -> dict[str, np.ndarray]:
        """Columns of ``designs.csv`` (every candidate, its metrics, pass/fail per requirement)."""
        cols = dict(self.columns)
        cols.pop("geometry", None)
        cols["size"] = np.array([self.catalog.label(int(i)) for i in self.columns["size"]])
        return {"id": np.arange(self.n_candidates), **cols}

    def pareto_columns(self) -> dict[str, np.ndarray]:
        """Columns of ``pareto.csv``: the Pareto front, least magnet volume first."""
        idx = self.pareto[np.argsort(self.columns["magnet_volume_total_mm3"][self.pareto])]
        keys = ("size", "grade", "a_mm", "b_mm", "h_mm", "N", "alpha_max_deg", "R2_mm",
                "magnet_volume_total_mm3", "bandwidth_min_hz", "transparency_error_Nm",
                "peak_torque_Nm", "k0_Nm_per_rad", "rank")  # fmt: skip
        table = self.table_columns()
        return {"id": idx, **{k: table[k][idx] for k in keys}}

    def summary(self) -> dict[str, Any]:
        """The keys of ``summary.json`` (documented in ``nsea design --help``)."""
        c = self.columns
        out: dict[str, Any] = {
            "success": self.success,
            "message": self.headline(),
            "catalog": self.catalog.source,
            "catalog_sizes": len(self.catalog),
            "n_candidates": self.n_candidates,
            "n_geometries": int(np.unique(c["geometry"]).size),
            "n_element_pass": int(np.sum(c["stage_element_pass"] == 1)),
            "n_loop_evaluated": int(np.sum(c["loop_evaluated"] == 1)),
            "n_feasible": self.n_feasible,
            "n_pareto": int(self.pareto.size),
            "requirements": {k: getattr(self.requirements, k) for k in self.requirements.stated},
            "bandwidth_preloads_Nm": list(self.requirements.preloads),
            "loop_engine": self.loop_engine,
            "force_scale": self.search.force_scale,
            **{f"time_{k}": round(v, 3) for k, v in self.timings.items()},
        }
        for key in self.requirements.stated:
            out[f"n_pass_{key}"] = int(np.sum(c[f"pass_{key}"] == 1))
        if self.designs:
            best = self.designs[0].summary()
            for k, v in best.items():
                if not isinstance(v, list | dict):
                    out[f"best_{k}"] = v
        out["designs" if self.success else "closest"] = [d.summary() for d in self.designs]
        return out

    def plot(self, ax=None):
        """Pareto front (magnet volume vs bandwidth, colour transparency) and the static
        trade-off of every candidate (base stiffness vs peak torque); returns the figure."""
        from ...plotting.design import plot_design_search

        return plot_design_search(self, ax=ax)


def _design_text(row: dict) -> str:
    return (f"{row['a_mm']:g} x {row['b_mm']:g} x {row['h_mm']:g} mm (a x b x h) {row['grade']}, "
            f"N = {int(row['N'])}, alpha_max = {row['alpha_max_deg']:g} deg, R2 = "
            f"{row['R2_mm']:g} mm: {row['peak_torque_Nm']:.3g} Nm, k0 = "
            f"{row['k0_Nm_per_rad']:.3g} Nm/rad")  # fmt: skip


# --- the search --------------------------------------------------------------------------------
def _bar(progress: bool, total: int, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="step", leave=False,
                disable=None if progress else True)  # fmt: skip


def _element_stage(cols: dict, search: SearchParams, reqs: RequirementsParams, *, use_cache,
                   progress, density: float = NDFEB_DENSITY) -> BoxBatch:  # fmt: skip
    _, first = np.unique(cols["geometry"], return_index=True)
    mm = 1e-3
    batch = BoxBatch(cols["a_mm"][first] * mm, cols["b_mm"][first] * mm, cols["h_mm"][first] * mm,
                     cols["N"][first], np.radians(cols["alpha_max_deg"][first]),
                     cols["R2_mm"][first] * mm, use_cache=use_cache)  # fmt: skip
    n_g = len(batch)
    nodes_a = np.empty((n_g, 33))
    nodes_t = np.empty((n_g, 33))
    nodes_k = np.empty((n_g, 33))
    kmax = np.empty(n_g)
    chunk = 256
    with _bar(progress, n_g, "element") as bar:
        for s in range(0, n_g, chunk):
            sl = np.arange(s, min(s + chunk, n_g))
            u = np.linspace(0.0, 1.0, 33)
            am = batch.alpha_max[sl]
            alpha = am[:, None] * np.sin(0.5 * np.pi * u)[None, :]
            alpha[:, -1] = am
            alpha = np.concatenate([alpha, (am - math.radians(0.5))[:, None]], axis=1)
            tau, k = batch.torque_stiffness(alpha, sl)
            nodes_a[sl], nodes_t[sl], nodes_k[sl] = alpha[:, :-1], tau[:, :-1], k[:, :-1]
            kmax[sl] = k[:, -1]
            bar.update(sl.size)
    batch.node_table = (nodes_a, nodes_t, nodes_k)
    J2 = cols["J_T"] ** 2 * search.force_scale  # the pair force scales with J^2
    g = cols["geometry"]
    cols["peak_torque_Nm"] = nodes_t[g, -1] * J2
    cols["k0_Nm_per_rad"] = nodes_k[g, 0] * J2
    cols["k_max_Nm_per_rad"] = kmax[g] * J2
    cols["stiffness_ratio"] = cols["k_max_Nm_per_rad"] / cols["k0_Nm_per_rad"]
    cols["is_spring"] = np.all(nodes_k > 0, axis=1)[g].astype(int)
    one = cols["a_mm"] * cols["b_mm"] * cols["h_mm"]
    cols["n_magnets"] = 4 * cols["N"]
    cols["magnet_volume_mm3"] = one
    cols["magnet_volume_total_mm3"] = one * 4 * cols["N"]
    cols["magnet_mass_kg"] = cols["magnet_volume_total_mm3"] * 1e-9 * density
    cols["element_volume_mm3"] = math.pi * cols["R2_mm"] ** 2 * cols["h_mm"]
    cheap = [k for k in reqs.stated if REQUIREMENTS[k].stage == "element"]
    _judge(cols, reqs, cheap)
    ok = cols["is_spring"] == 1
    for k in cheap:
        ok &= cols[f"pass_{k}"] == 1
    cols["stage_element_pass"] = ok.astype(int)
    return batch


def _loop_stage(cols: dict, rows: np.ndarray, batch: BoxBatch, config: Config,
                reqs: RequirementsParams, scale: float, *, general: bool,
                progress) -> None:  # fmt: skip
    """Stiffness at the preloads and the linearised loop metrics of candidates ``rows``."""
    n = cols["N"].size
    preloads = reqs.preloads
    v = reqs.transparency_velocity_rad_s or config.transparency.velocity_amplitude_rad_s
    w_t = 2 * math.pi * reqs.transparency_frequency_hz
    loads = [*preloads, reqs.transparency_preload_Nm]
    J2 = cols["J_T"][rows] ** 2 * scale
    g = cols["geometry"][rows]
    ks = []
    for p in loads:
        _, k1 = batch.alpha_at_torque(p / J2, g, nodes=batch.node_table)
        ks.append(k1 * J2)
    for p, k in zip(preloads, ks[:-1], strict=True):
        name = f"k_at_{_preload_tag(p)}Nm_Nm_per_rad"
        cols.setdefault(name, np.full(n, np.nan))[rows] = k
    bws = []
    if not general:
        for k in ks[:-1]:
            bws.append(loop_metrics(config, k, omega_t=w_t, velocity=v)["bandwidth_hz"])
        err = loop_metrics(config, ks[-1], omega_t=w_t, velocity=v)["transparency_error_Nm"]
    else:
        with _bar(progress, len(loads), "loop (python-control)") as bar:
            for p, k in zip(preloads, ks[:-1], strict=True):
                bws.append(_on_grid(config, k, p, w_t, v)["bandwidth_hz"])
                bar.update(1)
            err = _on_grid(config, ks[-1], reqs.transparency_preload_Nm, w_t, v)[
                "transparency_error_Nm"
            ]
            bar.update(1)
    for p, bw in zip(preloads, bws, strict=True):
        cols.setdefault(f"bandwidth_at_{_preload_tag(p)}Nm_hz", np.full(n, np.nan))[rows] = bw
    bw_min = np.min(np.stack(bws), axis=0)  # NaN (a preload out of reach) stays NaN
    cols.setdefault("bandwidth_min_hz", np.full(n, np.nan))[rows] = bw_min
    cols.setdefault("transparency_error_Nm", np.full(n, np.nan))[rows] = err
    cols.setdefault("loop_evaluated", np.zeros(n, dtype=int))[rows] = 1


_GRID = 49
"""Stiffnesses (log-spaced) at which the python-control loops are computed per preload."""


def _on_grid(config: Config, k: np.ndarray, p: float, w_t: float, v: float) -> dict:
    """The python-control loop metrics at stiffnesses ``k``: computed on a log grid over their
    range and interpolated (cubic in log k; exact where fewer than the grid)."""
    from scipy.interpolate import CubicSpline

    ok = np.isfinite(k) & (k > 0)
    out = {
        "bandwidth_hz": np.full(k.shape, np.nan),
        "transparency_error_Nm": np.full(k.shape, np.nan),
    }
    if not np.any(ok):
        return out
    lo, hi = float(np.min(k[ok])), float(np.max(k[ok]))
    grid = np.unique(k[ok]) if np.unique(k[ok]).size <= _GRID else np.geomspace(lo, hi, _GRID)
    m = loop_metrics_general(config, grid, np.full(grid.size, p), omega_t=w_t, velocity=v)
    for name in out:
        if grid.size == 1:
            out[name][ok] = m[name][0]
        elif np.unique(k[ok]).size <= _GRID:
            out[name][ok] = np.interp(k[ok], grid, m[name])
        else:
            out[name][ok] = CubicSpline(np.log(grid), m[name])(np.log(k[ok]))
    return out


def _row(cols: dict, i: int) -> dict[str, Any]:
    out = {}
    for k, v in cols.items():
        x = v[i]
        out[k] = x.item() if hasattr(x, "item") else x
    return out


def _check(rec_config: Config, row: dict, reqs: RequirementsParams, *, use_cache: bool) -> dict:
    """The design's own config: its element model and the non-linear studies.

    A study that refuses the design (a level beyond its torque range, a sampled controller too
    slow for its stiffest point, ...) is reported under ``check_error``, not raised: the search
    has its result either way.
    """
    from ...build import element_profile_from_config, scheduled_controller
    from ...exceptions import NseaError
    from ...experiments import step_study, tracking_study, transparency_study

    out: dict[str, Any] = {}
    profile = element_profile_from_config(rec_config, use_cache=use_cache)
    m = profile.metrics()
    out["config_peak_torque_Nm"] = m.peak_torque
    out["config_k0_Nm_per_rad"] = m.k0
    out["config_k_max_Nm_per_rad"] = m.k_max
    out["model_rel_diff"] = max(abs(m.peak_torque / row["peak_torque_Nm"] - 1),
                                abs(m.k0 / row["k0_Nm_per_rad"] - 1),
                                abs(m.k_max / row["k_max_Nm_per_rad"] - 1))  # fmt: skip
    errors = []
    try:
        steps = step_study(rec_config, controllers=["gs"], profile=profile, record=False,
                           progress=False)  # fmt: skip
        out["step"] = [{k: r[k] for k in ("tau_from_Nm", "tau_to_Nm", "rise_time_s",
                                          "settling_time_s", "overshoot_pct", "status")}
                       for r in steps.to_dict()["results"]]  # fmt: skip
    except NseaError as exc:
        errors.append(f"step: {exc}")
    amp = rec_config.tracking.amplitude_Nm
    fits = [p for p in reqs.preloads if p + amp <= profile.tau_max and p - amp >= profile.tau_min]
    out["bandwidth_nonlinear_hz"] = {}
    if fits:
        f_lin = [row.get(f"bandwidth_at_{_preload_tag(p)}Nm_hz", math.nan) for p in fits]
        f_ref = np.nanmax(f_lin) if np.any(np.isfinite(f_lin)) else 10.0
        freqs = np.geomspace(f_ref / 10.0, 3.0 * f_ref, 12)
        try:
            gs = scheduled_controller(rec_config, profile=profile)
            tr = tracking_study(rec_config, offsets=fits, freqs_hz=freqs, profile=profile,
                                controllers=[gs], progress=False)  # fmt: skip
            out["bandwidth_nonlinear_hz"] = {f"{p:g}": float(tr.bandwidth_hz[0, j])
                                             for j, p in enumerate(fits)}  # fmt: skip
        except NseaError as exc:
            errors.append(f"bandwidth: {exc}")
    if reqs.min_bandwidth_hz is not None:
        got = list(out["bandwidth_nonlinear_hz"].values())
        out["check_meets_bandwidth"] = bool(
            len(got) == len(reqs.preloads) and all(b >= reqs.min_bandwidth_hz for b in got)
        )
    tp0 = reqs.transparency_preload_Nm
    if reqs.max_transparency_error_Nm is not None and tp0 <= profile.tau_max:
        f = reqs.transparency_frequency_hz
        cfg = rec_config
        if reqs.transparency_velocity_rad_s is not None:
            cfg = dataclasses.replace(
                cfg,
                transparency=dataclasses.replace(
                    cfg.transparency, velocity_amplitude_rad_s=reqs.transparency_velocity_rad_s
                ),
            )
        try:
            tp = transparency_study(cfg, tau_refs=[tp0], freqs_hz=[f / 2, f], profile=profile,
                                    progress=False)  # fmt: skip
            err = float(tp.error_amp[0, 0, 1])
            out["transparency_error_nonlinear_Nm"] = err
            out["check_meets_transparency"] = bool(err <= reqs.max_transparency_error_Nm)
        except NseaError as exc:
            errors.append(f"transparency: {exc}")
    if errors:
        out["check_error"] = "; ".join(errors)
    return out


def design_search(
    config: Config,
    catalog: MagnetCatalog | None = None,
    *,
    top: int = 3,
    check: bool = True,
    progress: bool = True,
    use_cache: bool = True,
) -> DesignSearch:
    """Search the catalogue for the designs that meet ``config.requirements``.

    Parameters
    ----------
    config : Config
        A config with a ``[requirements]`` section (and optionally ``[search]``); its other
        sections (actuator, LQR, extensions, experiments) are those of every design.
    catalog : MagnetCatalog, optional
        Default the shipped catalogue (:func:`~.catalog.read_catalog`).
    top : int
        Designs to report (ranked feasible ones, or the closest when none is feasible).
    check : bool
        Run each reported design's own element model and the non-linear studies.
    progress : bool
        Progress bars on a terminal.
    use_cache : bool
        Disk cache of the physics force tables.

    Returns
    -------
    DesignSearch

    Raises
    ------
    ConfigError
        The config has no ``[requirements]``, or ``[search]`` leaves no candidate.

    Examples
    --------
    >>> from nsea_control.studies.design_search import load_requirements
    >>> cfg = load_requirements("prototype", ["search.N_values=[3]",
    ...                         "search.alpha_max_deg_values=[10]", "search.grades=['N52']"])
    >>> s = design_search(cfg, top=1, check=False, progress=False)
    >>> s.success, s.designs[0].row["N"]
    (True, 3)
    """
    started = time.perf_counter()
    if config.requirements is None:
        raise ConfigError("requirements", "the config has no [requirements] section",
                          "a config with [requirements], e.g. the shipped 'prototype' "
                          "(load_requirements)",
                          config.source)  # fmt: skip
    if not (isinstance(top, int) and top >= 1):
        raise ConfigError("top", f"{top!r} is not a positive integer", "integer >= 1", "argument")
    reqs = config.requirements
    search = config.search or SearchParams()
    catalog = catalog if catalog is not None else read_catalog()
    try:
        cols = candidate_space(catalog, search)
    except ConfigError as exc:
        raise exc.with_source(config.origin(exc.key)) from None
    if reqs.torque_range_Nm is not None:
        cols["torque_target_Nm"] = np.full(cols["N"].size, reqs.torque_range_Nm)
    density = config.element.density_kg_m3 if config.element is not None else NDFEB_DENSITY
    batch = _element_stage(cols, search, reqs, use_cache=use_cache, progress=progress,
                           density=density)  # fmt: skip
    t_element = time.perf_counter() - started

    from ...build import extensions

    general = bool({k for k in extensions(config) if k != "controller"})
    engine = ("python-control (analysis.loop) on a log grid of stiffness" if general
              else "closed form of eq 8 (equals analysis.loop on the paper's plant)")  # fmt: skip
    n = cols["N"].size
    survivors = np.flatnonzero(cols["stage_element_pass"] == 1)
    loop_keys = [k for k in reqs.stated if REQUIREMENTS[k].stage == "loop"]
    _loop_stage(
        cols, survivors, batch, config, reqs, search.force_scale, general=general, progress=progress
    )
    for name in ("bandwidth_min_hz", "transparency_error_Nm", "loop_evaluated"):
        cols.setdefault(name, np.full(n, np.nan) if name != "loop_evaluated" else np.zeros(n, int))
    _judge(cols, reqs, loop_keys, survivors)
    feasible = cols["stage_element_pass"] == 1
    for k in loop_keys:
        feasible &= cols[f"pass_{k}"] == 1
    if np.sum(feasible) < top:  # the closest misses get the loop stage too
        short = _shortfall(cols, reqs)
        others = np.flatnonzero((cols["loop_evaluated"] == 0) & (cols["is_spring"] == 1))
        extra = others[np.argsort(short[others], kind="stable")][: max(10 * top, 50)]
        if extra.size:
            _loop_stage(
                cols,
                extra,
                batch,
                config,
                reqs,
                search.force_scale,
                general=general,
                progress=progress,
            )
            _judge(cols, reqs, loop_keys, extra)
    for key in (f"margin_{k}" for k in reqs.stated):
        cols[key] = np.asarray(cols[key], dtype=float)
    cols["feasible"] = feasible.astype(int)
    t_loop = time.perf_counter() - started - t_element

    soft = [k for k in reqs.stated if REQUIREMENTS[k].sense != "eq"]
    margins = (np.stack([cols[f"margin_{k}"] for k in soft]) if soft
               else np.zeros((1, n)))  # fmt: skip
    cols["min_margin"] = np.min(margins, axis=0)
    cols["mean_margin"] = np.mean(np.clip(margins, 0.0, MARGIN_CAP), axis=0)
    cols["shortfall"] = _shortfall(cols, reqs)
    cols["score"] = np.full(n, np.nan)
    cols["rank"] = np.zeros(n, dtype=int)
    cols["pareto"] = np.zeros(n, dtype=int)
    idx = np.flatnonzero(feasible)
    pareto = np.array([], dtype=int)
    if idx.size:
        V = np.log(cols["magnet_volume_total_mm3"][idx])
        spread = V.max() - V.min()
        vol = (V - V.min()) / spread if spread > 0 else np.zeros(idx.size)
        margin = 1.0 - cols["mean_margin"][idx] / MARGIN_CAP
        w = reqs.volume_weight
        cols["score"][idx] = w * vol + (1 - w) * margin
        order = idx[np.lexsort((cols["magnet_volume_total_mm3"][idx], cols["score"][idx]))]
        cols["rank"][order] = np.arange(1, order.size + 1)
        obj = np.stack([cols["magnet_volume_total_mm3"][idx], -cols[bandwidth_objective(reqs)][idx],
                        cols["transparency_error_Nm"][idx]], axis=1)  # fmt: skip
        finite = np.all(np.isfinite(obj), axis=1)
        front = pareto_front(obj[finite])
        pareto = idx[finite][front]
        cols["pareto"][pareto] = 1
        chosen = order[:top]
    else:
        evaluated = np.flatnonzero(cols["is_spring"] == 1)
        chosen = evaluated[np.lexsort((cols["magnet_volume_total_mm3"][evaluated],
                                       cols["shortfall"][evaluated]))][:top]  # fmt: skip

    records = []
    t0 = time.perf_counter()
    with _bar(progress and check, len(chosen), "check") as bar:
        for r, i in enumerate(chosen, start=1):
            row = _row(cols, int(i))
            row["size"] = catalog.label(int(row["size"]))
            ok = bool(feasible[i])
            name = f"design_{r}"
            note = (f"nsea design, rank {r} of {int(np.sum(feasible))} designs that meet "
                    f"{config.file or config.source}" if ok else
                    f"nsea design, closest miss {r} (meets NOT every requirement of "
                    f"{config.file or config.source})")  # fmt: skip
            cfg = design_config(config, row, force_scale=search.force_scale, name=name, note=note)
            miss = misses(cols, reqs, int(i))
            head = [f"# {note}", f"# {_design_text(row)}"]
            head += [f"# misses {m['text']}" for m in miss]
            toml = "\n".join(head) + "\n" + dump_config(cfg)
            extra = _check(cfg, row, reqs, use_cache=use_cache) if check else {}
            records.append(DesignRecord(rank=r, index=int(i), feasible=ok, row=row,
                                        misses=tuple(miss), config=cfg, toml=toml,
                                        check=extra))  # fmt: skip
            bar.update(1)
    timings = {"element_s": t_element, "loop_s": t_loop, "check_s": time.perf_counter() - t0,
               "total_s": time.perf_counter() - started}  # fmt: skip
    return DesignSearch(columns=cols, requirements=reqs, search=search, catalog=catalog,
                        designs=tuple(records), pareto=pareto, loop_engine=engine,
                        timings=timings, config=config)  # fmt: skip


def bandwidth_objective(reqs: RequirementsParams) -> str:
    """Column of the bandwidth the Pareto front maximises: the lowest over the preloads when a
    bandwidth is required (what the requirement judges), else the one at the highest preload
    (where a progressive spring is stiff)."""
    if reqs.min_bandwidth_hz is not None:
        return "bandwidth_min_hz"
    return f"bandwidth_at_{_preload_tag(max(reqs.preloads))}Nm_hz"


def _shortfall(cols: dict, reqs: RequirementsParams) -> np.ndarray:
    """Summed relative shortfall over the stated requirements (a requirement not evaluated or
    undefined counts 1)."""
    n = cols["N"].size
    total = np.zeros(n)
    for key in reqs.stated:
        m = cols.get(f"margin_{key}")
        p = cols.get(f"pass_{key}")
        if m is None:
            total += 1.0
            continue
        total += np.where(p == -1, 1.0, np.clip(-np.nan_to_num(m, nan=-1.0), 0.0, None))
    return total + np.where(cols["is_spring"] == 1, 0.0, 1e3)
