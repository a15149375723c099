"""The whole study of one config in one go: run every study that applies, render one HTML page.

:func:`build_report` runs, for a config, every study that applies to it:

==================  ==================================================  =====================
key                 study                                               applies when
==================  ==================================================  =====================
``element``         magnet element torque and stiffness curves          ``[element]`` given
``gains``           LQR sweep and N2(k) schedule fit (``nsea gains``)   always
``step``            step responses per torque level and controller      always
``bode``            torque-tracking frequency response, bandwidth       always
``transparency``    torque error under imposed output motion            always
``certify``         stability certificate, frozen and time-varying k    always
==================  ==================================================  =====================

A study that cannot run on this config (no ``[element]`` section, a step level beyond the
profile's torque range, ...) is *skipped* with the reason; a study that crashes is *failed*
(with the exception) and the others still run. Nothing is ever faked: a study that did not run
has no tables, figures or summary.

:class:`Report` holds the outcomes; :func:`report_html` renders the self-contained page (figures
as base64 PNG, no network) and :func:`write_report` writes ``report.html``, ``summary.json``, one
CSV per table and one PNG per figure through :class:`~nsea_control.export.OutputDir`.
Computation (:func:`build_report`) never draws; figures are made by the studies' ``plot()``
methods when the page is rendered.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import json
import math
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._version import __version__
from .config import dump_config
from .exceptions import ConfigError, NseaError
from .params import Config


def _failures(summary: Mapping[str, Any], records: Sequence[Mapping[str, Any]]) -> str:
    """What did not succeed: the study's message, else its records that are not "ok"."""
    if summary.get("message"):
        return str(summary["message"])
    bad = []
    for r in records:
        if r.get("status", "ok") != "ok":
            who = r.get("plant", r.get("controller", "?"))
            level = r.get("offset_Nm", r.get("tau_ref_Nm"))
            at = f" at {level:g} Nm" if isinstance(level, int | float) else ""
            bad.append(f"{who}{at}: {r['status']}")
    return "; ".join(bad) or "see the table"


def _extensions(config: Config) -> dict:
    from .build import extensions

    return extensions(config)


def _extensions_text(config: Config) -> str:
    from .build import extensions_text

    return extensions_text(config)


__all__ = [
    "STUDIES",
    "Report",
    "ReportTable",
    "StudyOutcome",
    "build_report",
    "report_html",
    "write_report",
]

STUDIES: tuple[str, ...] = ("element", "gains", "step", "bode", "transparency", "certify")
"""Keys of the studies, in the order they run and appear in the page and ``summary.json``."""

TITLES: dict[str, str] = {
    "element": "Magnet element: torque and stiffness",
    "gains": "Gain-scheduled LQR",
    "step": "Step responses",
    "bode": "Torque tracking (Bode, bandwidth)",
    "transparency": "Transparency",
    "certify": "Stability certificate: frozen and time-varying stiffness",
}
"""Section titles of the page, per study key."""

STATUSES: tuple[str, ...] = ("ran", "skipped", "failed")
"""Outcome of a study: ran; skipped (does not apply to this config, reason given); failed
(crashed: an internal error, reason given)."""


# --------------------------------------------------------------------------------------------
# result objects
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ReportTable:
    """One table of a study: a title, column headers and rows of plain values."""

    name: str
    """File-name stem of the table's CSV (``step``, ``gains_fit_errors``)."""
    title: str
    """Caption shown above the table."""
    headers: tuple[str, ...]
    """Column headers, units in brackets."""
    rows: tuple[tuple[Any, ...], ...]
    """Rows, each one value per header (float, int, str, bool or None)."""

    def columns(self) -> dict[str, list[Any]]:
        """``{header: column values}``, for CSV export."""
        return {h: [r[j] for r in self.rows] for j, h in enumerate(self.headers)}


@dataclass(frozen=True)
class StudyOutcome:
    """What happened to one study of a report."""

    name: str
    """Study key, one of :data:`STUDIES`."""
    status: str
    """One of :data:`STATUSES`."""
    reason: str = ""
    """Why the study did not run (empty when it ran)."""
    runtime_s: float = 0.0
    """Wall time of the study [s]."""
    headline: str = ""
    """The study's key result in one line (empty unless it ran)."""
    summary: dict[str, Any] | None = None
    """The study's summary (what its own command writes to ``summary.json``), None unless ran."""
    tables: tuple[ReportTable, ...] = ()
    """Tables of the study."""
    result: Any = field(default=None, repr=False, compare=False)
    """The study's result object (with ``plot()``), None unless ran."""
    plot: Callable[[], Sequence[Any]] | None = field(default=None, repr=False, compare=False)
    """Makes the study's matplotlib figures (called when the page is rendered)."""

    @property
    def ran(self) -> bool:
        """Whether the study ran."""
        return self.status == "ran"

    def figures(self) -> list[Any]:
        """The study's matplotlib figures (none unless it ran)."""
        if not self.ran or self.plot is None:
            return []
        return list(self.plot())


@dataclass(frozen=True)
class Report:
    """The outcomes of every study of one config, with provenance."""

    config: Config
    """The config that produced the report."""
    outcomes: tuple[StudyOutcome, ...]
    """One outcome per requested study, in :data:`STUDIES` order."""
    runtime_s: float
    """Wall time of all studies [s]."""
    created_utc: str
    """When the report was made (ISO 8601, UTC)."""
    version: str = __version__
    """nsea-control version that produced the report."""

    def __getitem__(self, name: str) -> StudyOutcome:
        for o in self.outcomes:
            if o.name == name:
                return o
        raise KeyError(name)

    @property
    def success(self) -> bool:
        """True unless a study failed (crashed); skipped ones are no failure."""
        return all(o.status != "failed" for o in self.outcomes)

    @property
    def message(self) -> str:
        """One line: which studies ran and which did not, and why."""
        ran = [o.name for o in self.outcomes if o.ran]
        parts = [f"ran: {', '.join(ran) if ran else 'none'}"]
        for o in self.outcomes:
            if not o.ran:
                parts.append(f"{o.name} {o.status}: {o.reason}")
        return "; ".join(parts)

    @property
    def not_run(self) -> dict[str, str]:
        """``{study: "status: reason"}`` of every study that did not run."""
        return {o.name: f"{o.status}: {o.reason}" for o in self.outcomes if not o.ran}

    def to_dict(self) -> dict[str, Any]:
        """The report's ``summary.json`` content.

        Keys: ``command`` (``"report"``), ``config``, ``config_name``, ``extensions`` (the
        components beyond the paper's plant that were on), ``version``,
        ``created_utc``, ``runtime_s`` [s], ``success``; ``studies`` = ``{study: {"status",
        "reason", "headline", "runtime_s"}}``; ``skipped`` = ``{study: "status: reason"}`` for
        every study that did not run; and one key per study (``element``, ``gains``, ``step``,
        ``bode``, ``transparency``, ``certify``) holding that study's summary, or ``None`` when it
        did not run.
        """
        out: dict[str, Any] = {
            "command": "report",
            "config": self.config.source,
            "config_name": self.config.name,
            "extensions": _extensions(self.config),
            "version": self.version,
            "created_utc": self.created_utc,
            "runtime_s": round(self.runtime_s, 4),
            "success": self.success,
            "studies": {
                o.name: {
                    "status": o.status,
                    "reason": o.reason,
                    "headline": o.headline,
                    "runtime_s": round(o.runtime_s, 4),
                }
                for o in self.outcomes
            },
            "skipped": self.not_run,
        }
        for name in STUDIES:
            try:
                out[name] = self[name].summary
            except KeyError:
                out[name] = None
        return out

    def to_html(self) -> str:
        """The self-contained HTML page (see :func:`report_html`); draws every figure."""
        return report_html(self, render_figures(self))


# --------------------------------------------------------------------------------------------
# studies
# --------------------------------------------------------------------------------------------
class _NotApplicable(Exception):
    """The study does not apply to this config (the message says why)."""


def _num(v: Any) -> Any:
    """A table cell: numpy scalars to Python, other values unchanged."""
    if isinstance(v, np.generic):
        return v.item()
    return v


def _records_tables(name: str, title: str, records: Sequence[Mapping[str, Any]]) -> list:
    """Tables of a list of flat records: the scalar fields one row per record, and the list
    fields (same length, e.g. per frequency) pivoted into one row per list index."""
    records = [dict(r) for r in records]
    if not records:
        return []
    keys: list[str] = []
    for r in records:
        keys += [k for k in r if k not in keys]
    list_keys = [k for k in keys if any(isinstance(r.get(k), list | tuple) for r in records)]
    scalar_keys = [k for k in keys if k not in list_keys]
    tables = [
        ReportTable(
            name,
            title,
            tuple(scalar_keys),
            tuple(tuple(_num(r.get(k)) for k in scalar_keys) for r in records),
        )
    ]
    if list_keys:
        axis = next((k for k in list_keys if k.startswith(("freq", "f_", "omega"))), list_keys[0])
        values = [k for k in list_keys if k != axis]
        axes = [tuple(r.get(axis) or ()) for r in records]
        if values and axes and all(np.allclose(a, axes[0]) for a in axes if len(a) == len(axes[0])):
            labels = [_record_label(r, scalar_keys) or str(i) for i, r in enumerate(records)]
            headers = [axis]
            cols = []
            for label, r in zip(labels, records, strict=True):
                for v in values:
                    seq = r.get(v)
                    if isinstance(seq, list | tuple) and len(seq) == len(axes[0]):
                        headers.append(f"{label}: {v}")
                        cols.append(seq)
            rows = tuple(
                (_num(axes[0][i]), *(_num(c[i]) for c in cols)) for i in range(len(axes[0]))
            )
            if cols:
                tables.append(
                    ReportTable(
                        f"{name}_{values[0]}", f"{title}: {', '.join(values)}", tuple(headers), rows
                    )
                )
    return tables


_NOT_ID = frozenset({"status", "message", "reason"})
"""Text fields of a record that describe its outcome, not which scenario it is."""


def _record_label(record: Mapping[str, Any], keys: Sequence[str]) -> str:
    """``"nonlinear 9 Nm"``: the text fields and torque levels that identify a record."""
    words = [str(record[k]) for k in keys if isinstance(record.get(k), str) and k not in _NOT_ID]
    words += [
        f"{record[k]:g} Nm"
        for k in keys
        if k.endswith("_Nm")
        and isinstance(record.get(k), int | float)
        and not isinstance(record.get(k), bool)
    ]
    return " ".join(words)


def _grouped(records: Sequence[Mapping[str, Any]], group: str, value: Callable, unit: str) -> str:
    """``"a 1/2 unit, b 3/4 unit"``: ``value(record)`` per record, grouped by ``record[group]``."""
    groups: dict[str, list[str]] = {}
    for r in records:
        v = value(r)
        text = "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.3g}"
        groups.setdefault(str(r.get(group)), []).append(text)
    return ", ".join(f"{g} {'/'.join(v)} {unit}" for g, v in groups.items())


def _value(key: str, scale: float = 1.0) -> Callable[[Mapping[str, Any]], float | None]:
    """``record -> scale * record[key]``, None where missing or not a number; for lists the
    largest finite entry."""

    def get(record: Mapping[str, Any]) -> float | None:
        v = record.get(key)
        if isinstance(v, list | tuple):
            finite = [x for x in v if isinstance(x, int | float) and math.isfinite(x)]
            v = max(finite) if finite else None
        if isinstance(v, bool) or not isinstance(v, int | float):
            return None
        return scale * float(v)

    return get


def _sim_headline(name: str, records: Sequence[Mapping[str, Any]]) -> str:
    """One line of key numbers of a simulation study's records."""
    if not records:
        return ""
    statuses = [r["status"] for r in records if isinstance(r.get("status"), str)]
    flags = sum(bool(r.get("hit_range_limit")) for r in records)
    bad = sum(bool(r.get("nonfinite")) or r.get("stable") is False for r in records)
    if statuses:  # the study names each scenario's outcome itself
        flags = bad = 0
        counts = {st: statuses.count(st) for st in dict.fromkeys(statuses) if st != "ok"}
    try:
        if name == "step":
            levels = "/".join(
                dict.fromkeys(f"{r['tau_from_Nm']:g}->{r['tau_to_Nm']:g}" for r in records)
            )
            text = f"rise time (10-90 %) at {levels} Nm: " + _grouped(
                records, "controller", _value("rise_time_s", 1e3), "ms"
            )
            text += "; overshoot " + _grouped(records, "controller", _value("overshoot_pct"), "%")
        elif name == "bode":
            offsets = "/".join(dict.fromkeys(f"{r['offset_Nm']:g}" for r in records))
            text = f"-3 dB bandwidth at offsets {offsets} Nm: " + _grouped(
                records, "plant", _value("bandwidth_hz"), "Hz"
            )
        else:
            refs = "/".join(dict.fromkeys(f"{r['tau_ref_Nm']:g}" for r in records))
            text = f"peak torque error at tau_ref {refs} Nm: " + _grouped(
                records, "plant", _value("error_amp_Nm"), "Nm"
            )
    except (KeyError, TypeError, ValueError):
        text = f"{len(records)} scenarios"
    if statuses and counts:
        text += "; not ok: " + ", ".join(f"{n} {st}" for st, n in counts.items())
    if flags:
        text += f"; {flags} scenario(s) reached the end of the spring's range"
    if bad:
        text += f"; {bad} scenario(s) unstable or non-finite"
    return text


def _bode_table(result: Any, records: Sequence[Mapping[str, Any]]) -> ReportTable | None:
    """Gain [dB] and phase [deg] per frequency of every plant and offset, when available."""
    try:
        f = np.asarray(result.freqs_hz, dtype=float)
        gain = np.asarray(result.gain, dtype=float).reshape(len(records), f.size)
        phase = np.asarray(result.phase_deg, dtype=float).reshape(len(records), f.size)
    except (AttributeError, TypeError, ValueError):
        return None
    keys = list(records[0])
    labels = [_record_label(r, keys) for r in records]
    headers = ["freq [Hz]"]
    headers += [f"{lab}: gain [dB]" for lab in labels]
    headers += [f"{lab}: phase [deg]" for lab in labels]
    with np.errstate(divide="ignore"):
        db = 20 * np.log10(gain)
    rows = tuple(
        (float(f[i]), *(float(v) for v in db[:, i]), *(float(v) for v in phase[:, i]))
        for i in range(f.size)
    )
    return ReportTable(
        "bode_response", "Closed-loop torque tracking response (fundamental)", tuple(headers), rows
    )


def _plain_summary(d: Mapping[str, Any]) -> dict[str, Any]:
    """A study's ``to_dict()`` without its time series: keeps records and small values."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k == "config":  # the report's own config, shown once on the page
            continue
        if isinstance(v, np.ndarray):
            v = v.tolist()
        if isinstance(v, list) and len(v) > 200 and not isinstance(v[0], dict):
            continue
        out[k] = v
    return out


def _figures(obj: Any) -> list[Any]:
    """The figure(s) a ``plot()`` returned, as a list."""
    if obj is None:
        return []
    if isinstance(obj, Mapping):
        return [f for v in obj.values() for f in _figures(v)]
    if isinstance(obj, list | tuple):
        return [f for v in obj for f in _figures(v)]
    if hasattr(obj, "savefig"):
        return [obj]
    if hasattr(obj, "figure") and hasattr(obj.figure, "savefig"):  # an Axes
        return [obj.figure]
    return []


def _study_gains(config: Config) -> dict[str, Any]:
    from .build import schedule_design

    design = schedule_design(config)
    sweep, fits, fit, coverage = design.sweep, design.fits, design.fit, design.coverage
    form, unit = fit.form, design.input_unit
    summary = design.to_dict()
    show = np.unique(np.linspace(0, sweep.k.size - 1, min(sweep.k.size, 8)).round().astype(int))
    gains = ReportTable(
        "gains",
        f"LQR gains over stiffness ({sweep.engine} engine, {sweep.k.size} grid points; "
        f"N_FF = {sweep.N_FF:.6g} {unit}/Nm)",
        ("k [Nm/rad]", f"N1 [{unit}/Nm]", f"N2 [{unit} s/Nm]", f"N2 {form} fit [{unit} s/Nm]"),
        tuple(
            (float(sweep.k[j]), float(sweep.N1[j]), float(sweep.N2[j]), float(fit(sweep.k[j])))
            for j in show
        ),
    )
    errors = ReportTable(
        "gains_laws",
        "N2(k) laws: worst relative error over the grid (the exported law is marked)",
        ("law", "max rel. error [%]", "at k [Nm/rad]", "exported"),
        tuple(
            (f, 100 * s.max_rel_error, s.k_worst, "yes" if f == form else "")
            for f, s in fits.items()
        ),
    )
    tables = [gains, errors]
    if coverage is not None:
        reach = coverage["tau_at_k_max_Nm"]
        tables.append(
            ReportTable(
                "gains_coverage",
                "Design range of the schedule on the element profile",
                ("quantity", "value"),
                (
                    ("profile", str(coverage["profile"].get("kind", ""))),
                    ("profile stiffness min [Nm/rad]", coverage["profile_k_min"]),
                    ("profile stiffness max [Nm/rad]", coverage["profile_k_max"]),
                    (
                        "profile torque range [Nm]",
                        " to ".join(f"{v:.4g}" for v in coverage["tau_range_Nm"]),
                    ),
                    ("|tau| where k reaches k_max [Nm]", "never" if reach is None else reach),
                    ("schedule covers the profile", bool(coverage["covers_profile"])),
                ),
            )
        )
    headline = (
        f"N1 = {summary['N1']:.4g} {unit}/Nm, N_FF = {sweep.N_FF:.4g} {unit}/Nm, N2 "
        f"{sweep.N2[0]:.3g} to {sweep.N2[-1]:.3g} {unit} s/Nm over k = {sweep.k[0]:g} to "
        f"{sweep.k[-1]:g} Nm/rad; {form} law within {100 * fit.max_rel_error:.2g} %"
    )
    return {
        "headline": headline,
        "result": sweep,
        "summary": summary,
        "tables": tuple(tables),
        "plot": lambda: [sweep.plot(fit=fit)],
    }


def _element_summary(result: Any, profile: Any) -> dict[str, Any]:
    for attr in ("summary", "to_dict"):
        f = getattr(result, attr, None)
        if callable(f):
            d = f()
            if isinstance(d, Mapping):
                return _plain_summary(d)
    alpha_max = float(profile.alpha_max)
    a_peak = alpha_max - K_MARGIN
    return {
        "peak_torque_Nm": float(profile.tau_max),
        "k0_Nm_per_rad": float(profile.k(0.0)),
        "k_max_Nm_per_rad": float(profile.k(a_peak)),
        "stiffness_ratio": float(profile.k(a_peak) / profile.k(0.0)),
        "alpha_max_deg": math.degrees(alpha_max),
    }


def _study_element(config: Config) -> dict[str, Any]:
    if config.element is None:
        raise _NotApplicable("the config has no [element] section (no magnet element to design)")
    from .build import element_profile_from_config

    profile = element_profile_from_config(config)
    metrics = getattr(profile, "metrics", None)
    result = metrics() if callable(metrics) else profile
    summary = _element_summary(result, profile)
    rows = tuple((k, _num(v)) for k, v in summary.items() if not isinstance(v, Mapping | list))
    tables = [
        ReportTable(
            "element", "Figures of merit of the magnet element", ("quantity", "value"), rows
        )
    ]
    geometry = getattr(result, "geometry", None)
    if isinstance(geometry, Mapping) and geometry:
        tables.append(
            ReportTable(
                "element_geometry",
                "Geometry of the magnet element (config units)",
                ("quantity", "value"),
                tuple(
                    (k, _num(v))
                    for k, v in geometry.items()
                    if isinstance(v, int | float | str | bool | np.generic)
                ),
            )
        )
    a_end = float(profile.alpha_max) - K_MARGIN
    alpha = np.linspace(0.0, a_end, 11)
    tau, k = profile.tau(alpha), profile.k(alpha)
    tables.append(
        ReportTable(
            "element_profile",
            "Torque and stiffness over deflection (net antagonistic element, odd in alpha; "
            "up to alpha_max - 0.5 deg: k is unbounded at contact)",
            ("alpha [deg]", "tau [Nm]", "k [Nm/rad]"),
            tuple(
                (math.degrees(float(a)), float(t), float(s))
                for a, t, s in zip(alpha, tau, k, strict=True)
            ),
        )
    )

    def plot() -> list[Any]:
        p = getattr(result, "plot", None)
        if callable(p):
            try:
                return _figures(p())
            except ImportError:  # the element's figure is not in this build
                pass
        from .plotting.report import plot_profile

        return [plot_profile(profile, title=f"Magnet element ({config.name})", k_margin=K_MARGIN)]

    headline = ", ".join(
        f"{label} {summary[key]:.4g} {unit}"
        for key, label, unit in (
            ("peak_torque_Nm", "peak torque", "Nm"),
            ("k0_Nm_per_rad", "k0", "Nm/rad"),
            ("k_max_Nm_per_rad", "k_max (alpha_max - 0.5 deg)", "Nm/rad"),
            ("alpha_max_deg", "range", "deg"),
        )
        if isinstance(summary.get(key), int | float)
    )
    return {
        "headline": headline,
        "result": result,
        "summary": summary,
        "tables": tuple(tables),
        "plot": plot,
    }


K_MARGIN = math.radians(0.5)
"""Stiffness is shown up to ``alpha_max - K_MARGIN`` [rad]: it is unbounded at contact (SPEC 2)."""

_SIM_APIS = {  # function of :mod:`nsea_control.experiments` (imported when a study runs), title
    "step": ("step_study", "Step metrics per torque level and controller"),
    "bode": ("tracking_study", "Torque tracking: -3 dB bandwidth per plant and offset"),
    "transparency": ("transparency_study", "Transparency: torque error amplitude"),
}


def _study_sim(name: str, config: Config, progress: bool) -> dict[str, Any]:
    from . import experiments

    func, title = _SIM_APIS[name]
    result = getattr(experiments, func)(config, progress=progress)
    d = result.to_dict()
    records = list(d.get("results", []))
    summary = _plain_summary(d)
    summary["results"] = records
    tables = _records_tables(name, title, records)
    if name == "bode" and records:
        extra = _bode_table(result, records)
        if extra is not None:
            tables.append(extra)
    success = d.get("success", True)
    headline = _sim_headline(name, records)
    if success is False:
        headline = f"not all scenarios succeeded ({_failures(d, records)}); " + headline
    return {
        "headline": headline,
        "result": result,
        "summary": summary,
        "tables": tuple(tables),
        "plot": lambda: _figures(result.plot()),
    }


def _short_verdict(record: Any) -> str:
    """A few words per (controller, mode): ``any rate``, ``to X rad/s``, ``frozen-unstable``."""
    if not record.frozen.stable:
        return "frozen-unstable"
    d = record.deflection_rate
    if d.common_p:
        return "any rate"
    if d.rate > 0:
        return f"to {d.rate:.3g} rad/s"
    return "not certified"


def _certify_headline(study: Any) -> str:
    """Per mode: how many loops are certified for every motion, the loops grouped by verdict
    (frozen-unstable ones with the stiffness where that starts)."""
    modes: dict[str, list[Any]] = {}
    for r in study.records:
        modes.setdefault(r.mode, []).append(r)
    parts = []
    for mode, records in modes.items():
        groups: dict[str, list[str]] = {}
        for r in records:
            name = r.controller
            if not r.frozen.stable and r.frozen.unproven:
                name += f" from k = {min(lo for lo, _ in r.frozen.unproven):.4g} Nm/rad"
            groups.setdefault(_short_verdict(r), []).append(name)
        words = "; ".join(f"{v}: {', '.join(names)}" for v, names in groups.items())
        ok = sum(r.every_motion for r in records)
        parts.append(f"{mode} {ok}/{len(records)} certified for every motion ({words})")
    p = study.physical
    return (
        "; ".join(parts) + f". The actuator reaches |alpha_dot| = {p.max_deflection_rate:.3g} "
        f"rad/s, |dk/dt| = {p.nu_max:.3g} Nm/(rad s) (example speed bounds)"
    )


def _rate_cell(cert: Any) -> Any:
    if cert is None:
        return None
    return "any" if math.isinf(cert.rate) else float(cert.rate)


def _study_certify(config: Config) -> dict[str, Any]:
    from ._io import json_text
    from .studies import certify_study

    study = certify_study(config)
    p = study.physical
    summary = json.loads(json_text(study.to_dict()))  # as `nsea certify` writes it: inf "inf"
    verdicts = ReportTable(
        "certify",
        f"Verdict per controller and mode over k = {p.k_min:g} to {p.k_max:g} Nm/rad "
        "(frozen-time poles over the interval; Lyapunov certificate under time-varying k, LMI "
        "grid 31 points re-checked 10x finer; rates: 'any' = a common P)",
        ("controller", "mode", "frozen stable", "worst damping [-]", "at k [Nm/rad]",
         "worst decay rate [1/s]", "nu* [Nm/(rad s)]", "alpha_dot* [rad/s]",
         "certified every motion", "verdict"),
        tuple(
            (r.controller, r.mode, r.frozen.stable, r.frozen.worst_damping,
             r.frozen.k_worst_damping, r.frozen.worst_decay_rate, _rate_cell(r.stiffness_rate),
             _rate_cell(r.deflection_rate), r.every_motion, r.verdict)
            for r in study.records
        ),
    )  # fmt: skip
    physical = ReportTable(
        "certify_physical",
        "The fastest stiffness change the actuator can make (speed bounds: example values)",
        ("quantity", "value", "source"),
        (
            ("motor speed bound [rad/s]", p.max_motor_speed_rad_s,
             p.sources.get("max_motor_speed_rad_s", "")),
            ("output speed bound [rad/s]", p.max_output_speed_rad_s,
             p.sources.get("max_output_speed_rad_s", "")),
            ("deflection rate bound [rad/s]", p.max_deflection_rate, "motor / n + output"),
            ("max |dk/dalpha| over the interval [Nm/rad^2]", p.max_dk_dalpha, "profile"),
            ("stiffness rate bound nu_max [Nm/(rad s)]", p.nu_max, "product of the two above"),
            ("|tau| where k leaves the interval [Nm]",
             "never" if p.tau_leaving_range is None else p.tau_leaving_range, "profile"),
        ),
    )  # fmt: skip
    assumptions = ReportTable(
        "certify_assumptions",
        "What the verdicts rest on",
        ("assumption",),
        tuple((a,) for a in study.assumptions),
    )
    return {
        "headline": _certify_headline(study),
        "result": study,
        "summary": summary,
        "tables": (verdicts, physical, assumptions),
        "plot": lambda: [study.plot(), study.plot_rates()],
    }


_RUNNERS: dict[str, Callable[[Config, bool], dict[str, Any]]] = {
    "element": lambda c, progress: _study_element(c),
    "gains": lambda c, progress: _study_gains(c),
    "step": lambda c, progress: _study_sim("step", c, progress),
    "bode": lambda c, progress: _study_sim("bode", c, progress),
    "transparency": lambda c, progress: _study_sim("transparency", c, progress),
    "certify": lambda c, progress: _study_certify(c),
}
"""Study key -> ``runner(config, progress)`` returning the study's result, summary, tables,
headline and figure maker; raises to mark the study skipped or failed."""


def _run_one(name: str, config: Config, progress: bool) -> StudyOutcome:
    t0 = time.perf_counter()
    try:
        out = _RUNNERS[name](config, progress)
    except (_NotApplicable, NseaError) as exc:
        return StudyOutcome(name, "skipped", str(exc), time.perf_counter() - t0)
    except Exception as exc:  # a crashing study must not hide the others
        reason = f"internal error: {type(exc).__name__}: {exc}"
        return StudyOutcome(name, "failed", reason, time.perf_counter() - t0)
    return StudyOutcome(
        name,
        "ran",
        "",
        time.perf_counter() - t0,
        headline=out.get("headline", ""),
        summary=out["summary"],
        tables=tuple(out["tables"]),
        result=out["result"],
        plot=out["plot"],
    )


def _validated_studies(studies: Iterable[str] | None) -> tuple[str, ...]:
    if studies is None:
        return STUDIES
    wanted = [s.strip() for s in ([studies] if isinstance(studies, str) else studies)]
    bad = [s for s in wanted if s not in STUDIES]
    if bad or not wanted:
        raise ConfigError(
            "studies",
            f"unknown study {bad[0]!r}" if bad else "is empty",
            "a non-empty subset of " + ", ".join(STUDIES),
            "argument",
        )
    return tuple(s for s in STUDIES if s in wanted)


def build_report(
    config: Config,
    *,
    studies: Iterable[str] | None = None,
    progress: bool = True,
    on_study: Callable[[StudyOutcome], None] | None = None,
) -> Report:
    """Run every study of ``config`` that applies and collect the outcomes.

    Parameters
    ----------
    config : Config
        The config (see :func:`nsea_control.load_config`); grids and levels come from its
        ``[experiments.*]`` sections, so a quick report is a config with fewer frequencies.
    studies : iterable of str, optional
        Subset of :data:`STUDIES` to run (default: all).
    progress : bool
        Show a progress bar over the studies (tqdm, on stderr when it is a terminal).
    on_study : callable, optional
        Called with each :class:`StudyOutcome` as soon as its study finished.

    Returns
    -------
    Report
        One outcome per study: ran, skipped (does not apply to this config, with the reason),
        or failed (an internal error, with the exception).

    Raises
    ------
    ConfigError
        For an unknown study name.

    Examples
    --------
    >>> from nsea_control import load_config
    >>> rep = build_report(load_config("paper_sim"), studies=["element", "gains"], progress=False)
    >>> rep["gains"].status, rep["element"].status
    ('ran', 'skipped')
    >>> rep["element"].reason
    'the config has no [element] section (no magnet element to design)'
    """
    from tqdm import tqdm

    names = _validated_studies(studies)
    created = _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()
    t0 = time.perf_counter()
    outcomes = []
    bar = tqdm(names, desc="report", unit="study", disable=None if progress else True, leave=False)
    for name in bar:
        bar.set_description(f"report: {name}")
        outcome = _run_one(name, config, progress)
        outcomes.append(outcome)
        if on_study is not None:
            on_study(outcome)
    bar.close()
    return Report(config, tuple(outcomes), time.perf_counter() - t0, created)


# --------------------------------------------------------------------------------------------
# rendering
# --------------------------------------------------------------------------------------------
def figure_png(fig: Any, *, dpi: int = 110) -> bytes:
    """PNG bytes of a matplotlib figure."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def render_figures(report: Report) -> dict[str, list[bytes]]:
    """``{study: [PNG bytes, ...]}`` of every study that ran (draws with matplotlib)."""
    return {o.name: [figure_png(f) for f in o.figures()] for o in report.outcomes if o.ran}


def _cell(v: Any) -> str:
    if v is None:
        return "&ndash;"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "NaN"
        return f"{v:.4g}"
    return html.escape(str(v))


def _table_html(t: ReportTable) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in t.headers)
    body = "\n".join(
        "<tr>"
        + "".join(
            f"<td>{_cell(v)}</td>"
            if isinstance(v, int | float)
            else f'<td class="t">{_cell(v)}</td>'
            for v in row
        )
        + "</tr>"
        for row in t.rows
    )
    return (
        f'<div class="scroll"><table data-name="{html.escape(t.name)}">'
        f"<caption>{html.escape(t.title)}</caption>\n"
        f"<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody></table></div>"
    )


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;
max-width:1100px;padding:0 1em;color:#222;line-height:1.4}
h1{margin-bottom:.2em}h2{border-bottom:2px solid #ddd;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:1em 0;font-size:.9em}caption{text-align:left;font-weight:600;
padding:.3em 0}th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#f3f3f3}td:first-child,th:first-child,td.t{text-align:left}
figure{margin:1em 0}img{max-width:100%;height:auto;border:1px solid #eee}
.status{display:inline-block;padding:.1em .6em;border-radius:.8em;font-size:.85em;color:#fff}
.ran{background:#2e7d32}.skipped{background:#ef6c00}
.failed{background:#c62828}.note{background:#fff8e1;border-left:4px solid #ef6c00;padding:.6em 1em}
.scroll{overflow-x:auto;max-width:100%}
pre{background:#f7f7f7;padding:1em;overflow:auto;font-size:.85em}.meta td{text-align:left}
"""

_CHECK_JS = """
(function () {
  function check() {
    var imgs = document.images, ok = 0;
    for (var i = 0; i < imgs.length; i++) {
      var good = imgs[i].complete && imgs[i].naturalWidth > 0;
      imgs[i].setAttribute("data-loaded", good ? "1" : "0");
      if (good) { ok++; }
    }
    var tables = document.querySelectorAll("table"), empty = 0;
    for (var j = 0; j < tables.length; j++) {
      var n = tables[j].tBodies.length ? tables[j].tBodies[0].rows.length : 0;
      tables[j].setAttribute("data-rows", String(n));
      if (n === 0) { empty++; }
    }
    var b = document.body;
    b.setAttribute("data-images-total", String(imgs.length));
    b.setAttribute("data-images-loaded", String(ok));
    b.setAttribute("data-tables-total", String(tables.length));
    b.setAttribute("data-tables-empty", String(empty));
    b.setAttribute("data-check", "done");
  }
  if (document.readyState === "complete") { check(); }
  else { window.addEventListener("load", check); }
})();
"""


def report_html(report: Report, figures: Mapping[str, Sequence[bytes]]) -> str:
    """The self-contained HTML page of a report.

    Parameters
    ----------
    report : Report
    figures : mapping of str to sequence of bytes
        PNG images per study key (see :func:`render_figures`), embedded as base64 ``data:`` URIs.

    Returns
    -------
    str
        One HTML document: an overview of the studies (status, run time, reason when not run),
        a section per study with its tables and figures, the config as TOML, the toolbox version
        and the run time. No external resources. A small script marks every image
        (``data-loaded``) and table (``data-rows``) and sets ``data-images-loaded``,
        ``data-images-total``, ``data-tables-total``, ``data-tables-empty`` and
        ``data-check="done"`` on ``<body>`` once the page has loaded (used by the browser test).
    """
    cfg = report.config
    esc = html.escape
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>nsea-control report: {esc(cfg.name)}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>nsea-control report: {esc(cfg.name)}</h1>",
        '<table class="meta"><tbody>',
        f"<tr><th>config</th><td>{esc(cfg.name)} ({esc(cfg.source)})</td></tr>",
        f"<tr><th>model</th><td>{esc(_extensions_text(cfg))}</td></tr>",
        f"<tr><th>nsea-control version</th><td>{esc(report.version)}</td></tr>",
        f"<tr><th>created (UTC)</th><td>{esc(report.created_utc)}</td></tr>",
        f"<tr><th>run time</th><td>{report.runtime_s:.2f} s (all studies)</td></tr>",
        "</tbody></table>",
        "<h2>Studies</h2>",
        '<table class="overview"><thead><tr><th>study</th><th>status</th><th>run time [s]</th>'
        "<th>note</th></tr></thead><tbody>",
    ]
    for o in report.outcomes:
        parts.append(
            f'<tr><td><a href="#{o.name}">{esc(o.name)}</a></td>'
            f'<td><span class="status {o.status}">{o.status}</span></td>'
            f'<td>{o.runtime_s:.2f}</td><td class="t">{esc(o.reason or o.headline)}</td></tr>'
        )
    parts.append("</tbody></table>")
    missing = [o for o in report.outcomes if not o.ran]
    if missing:
        parts.append('<div class="note"><strong>Not run:</strong><ul>')
        parts += [f"<li><b>{esc(o.name)}</b> ({o.status}): {esc(o.reason)}</li>" for o in missing]
        parts.append("</ul></div>")
    for o in report.outcomes:
        parts.append(f'<section id="{o.name}" data-status="{o.status}">')
        parts.append(
            f"<h2>{esc(TITLES[o.name])} <span class='status {o.status}'>{o.status}</span></h2>"
        )
        if not o.ran:
            parts.append(f'<p class="note">Not run ({o.status}): {esc(o.reason)}</p></section>')
            continue
        lead = f"{esc(o.headline)}. " if o.headline else ""
        parts.append(f"<p>{lead}Run time {o.runtime_s:.2f} s.</p>")
        parts += [_table_html(t) for t in o.tables]
        for i, png in enumerate(figures.get(o.name, ())):
            data = base64.b64encode(png).decode("ascii")
            parts.append(
                f'<figure><img alt="{esc(o.name)} figure {i + 1}" '
                f'src="data:image/png;base64,{data}"></figure>'
            )
        parts.append("</section>")
    parts += [
        '<section id="config"><h2>Config</h2>',
        f"<pre>{esc(dump_config(cfg))}</pre></section>",
        f"<footer><p>Generated by nsea-control {esc(report.version)} in "
        f"{report.runtime_s:.2f} s.</p></footer>",
        f"<script>{_CHECK_JS}</script>",
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def write_report(report: Report, directory: str | Path) -> Path:
    """Write a report's files into ``directory`` (staged and published together).

    Files: ``report.html`` (the page), ``summary.json`` (:meth:`Report.to_dict` plus ``files``),
    one CSV per table (``<table name>.csv``) and one PNG per figure (``<study>_<i>.png``).

    Parameters
    ----------
    report : Report
    directory : str or Path
        Output folder; created when missing; earlier files of the same names are replaced only
        when everything was written.

    Returns
    -------
    Path
        Path of ``report.html``.
    """
    from ._io import OutputDir, csv_text, json_text

    figures = render_figures(report)
    with OutputDir(directory) as out:
        page = out.write_text("report.html", report_html(report, figures))
        for o in report.outcomes:
            for t in o.tables:
                out.write_text(f"{_safe(t.name)}.csv", csv_text(t.columns()))
            for i, png in enumerate(figures.get(o.name, ()), start=1):
                out.write_bytes(f"{o.name}_{i}.png", png)
        summary = report.to_dict()
        summary["files"] = [*out.written, "summary.json"]
        out.write_text("summary.json", json_text(summary))
    return page
