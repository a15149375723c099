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
import math
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

from ._version import __version__
from .background import ForkedCall
from .config import dump_config
from .exceptions import ConfigError, NseaError
from .params import Config
from .studies._records import failures as _failures  # noqa: F401 - the tests' names
from .studies._records import records_tables as _records_tables  # noqa: F401
from .studies._records import sim_headline as _sim_headline  # noqa: F401
from .studies.registry import NotApplicable as _NotApplicable
from .studies.registry import Table as ReportTable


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
    "render_figures",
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


def _runner(name: str) -> Callable[[Config, bool], dict[str, Any]]:
    """``runner(config, progress)`` of a registered study
    (:func:`nsea_control.studies.registry.registry`); raises to mark the study skipped or
    failed."""
    from .studies.registry import study as registered

    study = registered(name, "report")

    def run(config: Config, progress: bool) -> dict[str, Any]:
        r = study.run(config, progress=progress)
        return {"headline": r.headline(), "result": getattr(r, "result", r),
                "summary": r.summary(), "tables": tuple(r.tables()), "plot": r.figures}  # fmt: skip

    return run


def _run_one(name: str, config: Config, progress: bool) -> StudyOutcome:
    t0 = time.perf_counter()
    try:
        out = _runner(name)(config, progress)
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
    background: Iterable[str] = (),
    prepare: Callable[[], None] | None = None,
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
    background : iterable of str
        Studies to run in a forked child beside the others, all started first
        (:class:`~nsea_control.background.ForkedCall`; in this process where a fork is not
        possible): those that use one core, such as ``certify`` (convex solves), while the
        simulations use the others. Their outcomes are the same; they come in page order.
    prepare : callable, optional
        Called once the background studies have started, before the others run (the report
        command compiles the simulator ahead there, so that the children start at once).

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
    aside = sorted(set(background) & set(names))
    # started first, once what they need is imported (the child shares it), before this process
    # imports the other studies (python-control with them)
    if aside:
        from .studies.registry import study

        for name in aside:
            study(name, "report").preload()
    forked = {name: ForkedCall(partial(_run_one, name, config, False)) for name in aside}
    if prepare is not None:
        prepare()
    outcomes = []
    bar = tqdm(names, desc="report", unit="study", disable=None if progress else True, leave=False)
    for name in bar:
        bar.set_description(f"report: {name}")
        outcome = forked[name].result() if name in forked else _run_one(name, config, progress)
        outcomes.append(outcome)
        if on_study is not None:
            on_study(outcome)
    bar.close()
    return Report(config, tuple(outcomes), time.perf_counter() - t0, created)


# --------------------------------------------------------------------------------------------
# rendering
# --------------------------------------------------------------------------------------------
def render_figures(report: Report) -> dict[str, list[bytes]]:
    """``{study: [PNG bytes, ...]}`` of every study that ran (draws with matplotlib)."""
    from .plotting.base import render_pngs

    return {o.name: render_pngs(o.figures) for o in report.outcomes if o.ran}


def _cell(v: Any) -> dict[str, Any]:
    """A table cell for the template: its text (escaped by the template) and whether it is
    text (left-aligned) or a number."""
    if v is None:
        text = "\u2013"
    elif isinstance(v, bool):
        text = "yes" if v else "no"
    elif isinstance(v, float):
        text = "NaN" if math.isnan(v) else f"{v:.4g}"
    else:
        text = str(v)
    return {"value": text, "text": not isinstance(v, int | float)}


def _table_context(t: ReportTable) -> dict[str, Any]:
    return {"name": t.name, "title": t.title, "headers": t.headers,
            "rows": [[_cell(v) for v in row] for row in t.rows]}  # fmt: skip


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
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("nsea_control", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined)  # fmt: skip
    outcomes = [
        {"name": o.name, "status": o.status, "reason": o.reason, "headline": o.headline,
         "runtime_s": o.runtime_s, "ran": o.ran, "title": TITLES[o.name],
         "tables": [_table_context(t) for t in o.tables],
         "figures": [base64.b64encode(png).decode("ascii") for png in figures.get(o.name, ())]}
        for o in report.outcomes
    ]  # fmt: skip
    page = env.get_template("report.html.j2").render(
        cfg=report.config, model=_extensions_text(report.config), version=report.version,
        created_utc=report.created_utc, runtime_s=report.runtime_s, outcomes=outcomes,
        missing=[o for o in outcomes if not o["ran"]], css=jinja2.filters.Markup(_CSS),
        config_toml=dump_config(report.config), check_js=jinja2.filters.Markup(_CHECK_JS),
    )  # fmt: skip
    return page + "\n"


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def write_report(
    report: Report, directory: str | Path, figures: Mapping[str, Sequence[bytes]] | None = None
) -> Path:
    """Write a report's files into ``directory`` (staged and published together).

    Files: ``report.html`` (the page), ``summary.json`` (:meth:`Report.to_dict` plus ``files``),
    one CSV per table (``<table name>.csv``) and one PNG per figure (``<study>_<i>.png``).

    Parameters
    ----------
    report : Report
    directory : str or Path
        Output folder; created when missing; earlier files of the same names are replaced only
        when everything was written.
    figures : mapping of str to sequence of bytes, optional
        The PNG images per study when already drawn (:class:`~nsea_control.background.
        BackgroundJobs`); default: drawn here (:func:`render_figures`).

    Returns
    -------
    Path
        Path of ``report.html``.
    """
    from ._io import OutputDir, csv_text, json_text

    figures = render_figures(report) if figures is None else figures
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
