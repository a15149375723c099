"""The actuator datasheet: the registered studies of :mod:`nsea_control.studies.registry`, one
page per topic, as a self-contained HTML page (jinja2 template) and a printable PDF
(matplotlib's PDF backend).

Every number is computed from the config's model by its study; each table states the
conditions it holds for (preload, amplitude, rate, limits on); what a config lacks the data for
(motor electrics, thermal data) is listed as left out, with the reason.
"""

from __future__ import annotations

import base64
import datetime as _dt
import io
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from ._version import __version__
from .params import Config
from .report import _CHECK_JS, _cell, _table_context
from .studies.registry import StudyResult, Table, registry

__all__ = ["Datasheet", "DatasheetPage", "build_datasheet", "datasheet_html", "datasheet_pdf",
           "write_datasheet"]  # fmt: skip


@dataclass(frozen=True)
class DatasheetPage:
    """One topic: a registered study's result."""

    name: str
    title: str
    description: str
    result: StudyResult = field(repr=False)
    runtime_s: float


@dataclass(frozen=True)
class Datasheet:
    """The pages of one config's datasheet."""

    config: Config
    pages: tuple[DatasheetPage, ...]
    runtime_s: float
    created_utc: str
    version: str = __version__

    def left_out(self) -> dict[str, dict[str, str]]:
        """``{topic: {entry: reason}}`` of what the config lacks the data for."""
        return {p.title: p.result.left_out() for p in self.pages if p.result.left_out()}

    def to_dict(self) -> dict[str, Any]:
        """``summary.json``: provenance, ``headlines`` per topic, ``left_out`` and one key per
        topic with that study's summary."""
        from .build import extensions

        out: dict[str, Any] = {
            "command": "datasheet", "config": self.config.source, "config_name": self.config.name,
            "extensions": extensions(self.config), "version": self.version,
            "created_utc": self.created_utc, "runtime_s": round(self.runtime_s, 3),
            "headlines": {p.name: p.result.headline() for p in self.pages},
            "runtimes_s": {p.name: round(p.runtime_s, 3) for p in self.pages},
            "left_out": self.left_out(),
        }  # fmt: skip
        for p in self.pages:
            out[p.name] = p.result.summary()
        return out


def build_datasheet(
    config: Config,
    *,
    only: Iterable[str] | None = None,
    progress: bool = True,
    on_page: Callable[[DatasheetPage], None] | None = None,
) -> Datasheet:
    """Run the registered studies (all, or ``only`` those) on ``config``; ``on_page`` is called
    with each page as soon as its study finished (e.g. to draw its figures meanwhile:
    :class:`~nsea_control.background.BackgroundJobs`).

    Raises
    ------
    ConfigError
        An unknown study name in ``only`` (the registered ones listed).
    """
    from .exceptions import ConfigError

    studies = registry("datasheet")
    names = list(studies) if only is None else list(only)
    bad = [n for n in names if n not in studies]
    if bad or not names:
        raise ConfigError("--only", f"{', '.join(bad) or 'nothing'} is not a datasheet topic",
                          ", ".join(studies), "argument")  # fmt: skip
    started = time.perf_counter()
    pages = []
    for name in names:
        s = studies[name]
        t = time.perf_counter()
        result = s.run(config, progress=progress)
        pages.append(DatasheetPage(name, s.title, s.description, result, time.perf_counter() - t))
        if on_page is not None:
            on_page(pages[-1])
    created = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    return Datasheet(config, tuple(pages), time.perf_counter() - started, created)


PNG_DPI = 130
"""Resolution of the figures, in the page and in the PDF (drawn once, embedded in both)."""


def _image_page(pdf, png: bytes) -> None:
    """A PDF page holding a figure already drawn (no second drawing of the figure)."""
    from matplotlib.figure import Figure
    from matplotlib.image import imread

    img = imread(io.BytesIO(png), format="png")
    h, w = img.shape[:2]
    fig = Figure(figsize=(w / PNG_DPI, h / PNG_DPI), dpi=PNG_DPI)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(img, interpolation="none")
    ax.set_axis_off()
    pdf.savefig(fig)


def datasheet_html(ds: Datasheet, pngs: dict[str, list[bytes]]) -> str:
    """The self-contained HTML page (figures embedded; the page marks its images and tables
    for the browser check like the report's)."""
    import jinja2

    from .build import extensions_text

    env = jinja2.Environment(loader=jinja2.PackageLoader("nsea_control", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined)  # fmt: skip
    pages = [{"name": p.name, "title": p.title, "description": p.description,
              "headline": p.result.headline(), "runtime_s": p.runtime_s,
              "tables": [_table_context(t) for t in p.result.tables()],
              "figures": [base64.b64encode(b).decode("ascii") for b in pngs.get(p.name, ())]}
             for p in ds.pages]  # fmt: skip
    return env.get_template("datasheet.html.j2").render(
        config_name=ds.config.name, config_source=ds.config.source,
        model=extensions_text(ds.config), version=ds.version, created_utc=ds.created_utc,
        runtime_s=ds.runtime_s, pages=pages, left_out=ds.left_out(),
        check_js=jinja2.filters.Markup(_CHECK_JS),
    )  # fmt: skip


def _text_page(pdf, title: str, lines: list[str]) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.27, 11.69))  # A4 portrait
    fig.text(0.07, 0.95, title, fontsize=15, weight="bold", va="top")
    y = 0.91
    for line in lines:
        fig.text(0.07, y, line, fontsize=7.5, va="top", family="monospace")
        y -= 0.016
        if y < 0.04:
            break
    pdf.savefig(fig)


def _wrap(text: str, width: int = 105) -> list[str]:
    import textwrap

    return textwrap.wrap(text, width) or [""]


def _table_lines(t: Table) -> list[str]:
    cells = [[_cell(c)["value"] for c in row] for row in t.rows]
    widths = [max(len(h), *(len(r[j]) for r in cells)) if cells else len(h)
              for j, h in enumerate(t.headers)]  # fmt: skip
    fmt = "  ".join(f"{{:>{w}}}" for w in widths)
    return [*_wrap(t.title), fmt.format(*t.headers), *(fmt.format(*r) for r in cells), ""]


def datasheet_pdf(ds: Datasheet, pngs: dict[str, list[bytes]]) -> bytes:
    """The printable PDF: a cover page with the headlines, then per topic a page of its
    headline and tables followed by its figures (``pngs``: the drawn figures per topic)."""
    from matplotlib.backends.backend_pdf import PdfPages

    from .build import extensions_text

    buf = io.BytesIO()
    with PdfPages(buf, metadata={"Title": f"nsea-control datasheet: {ds.config.name}",
                                 "Creator": f"nsea-control {ds.version}"}) as pdf:  # fmt: skip
        model = extensions_text(ds.config)
        cover = [*_wrap(f"config: {ds.config.source}"), *_wrap(f"model: {model}"),
                 f"nsea-control {ds.version}, {ds.created_utc}", ""]  # fmt: skip
        for p in ds.pages:
            cover += [p.title.upper(), *_wrap(p.result.headline()), ""]
        for topic, items in ds.left_out().items():
            cover += [f"left out ({topic}):", *(f"  {k}: {v}" for k, v in items.items())]
        _text_page(pdf, f"Actuator datasheet: {ds.config.name}", cover)
        for p in ds.pages:
            lines = [*_wrap(p.result.headline()), "", *_wrap(p.description), ""]
            for t in p.result.tables():
                lines += _table_lines(t)
            _text_page(pdf, p.title, lines)
            for png in pngs.get(p.name, ()):
                _image_page(pdf, png)
    return buf.getvalue()


def write_datasheet(ds: Datasheet, out, pngs: dict[str, list[bytes]] | None = None) -> None:
    """Stage ``datasheet.html``, ``datasheet.pdf``, one CSV per table and one PNG per figure
    into the :class:`~nsea_control._io.OutputDir` ``out`` (``summary.json`` is the caller's);
    ``pngs``: the figures per page when already drawn (at :data:`PNG_DPI`)."""
    from ._io import csv_text

    if pngs is None:
        from .plotting.base import render_pngs

        pngs = {p.name: render_pngs(p.result.figures, PNG_DPI) for p in ds.pages}
    out.write_text("datasheet.html", datasheet_html(ds, pngs))
    out.write_bytes("datasheet.pdf", datasheet_pdf(ds, pngs))
    for p in ds.pages:
        for t in p.result.tables():
            out.write_text(f"{t.name}.csv", csv_text(t.columns()))
        for i, png in enumerate(pngs[p.name], start=1):
            out.write_bytes(f"{p.name}_{i}.png", png)
