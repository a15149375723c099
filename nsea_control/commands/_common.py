"""Pieces shared by the CLI subcommands: config arguments, output folder, tables, summaries."""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .._version import __version__
from ..config import load_config, shipped_configs
from ..export import OutputDir, json_text
from ..params import Config

__all__ = [
    "add_config_arguments",
    "config_from_args",
    "format_table",
    "save_figure",
    "summary_header",
]


def add_config_arguments(parser: argparse.ArgumentParser, *, default_out: str | None) -> None:
    """Add ``CONFIG``, ``--set`` and (when ``default_out`` is given) ``--out``."""
    parser.add_argument(
        "config",
        nargs="?",
        default="paper_sim",
        metavar="CONFIG",
        help="config file (.toml) or shipped config name: "
        + ", ".join(shipped_configs())
        + " (default: paper_sim)",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a config field, validated like the file (repeatable), e.g. --set lqr.R=0.1",
    )
    if default_out is not None:
        parser.add_argument(
            "--out",
            type=Path,
            default=Path(default_out),
            metavar="DIR",
            help=f"output folder (default: {default_out})",
        )


def config_from_args(args: argparse.Namespace) -> Config:
    """Load the config named on the command line with its ``--set`` overrides."""
    return load_config(args.config, overrides=args.overrides)


def summary_header(config: Config, command: str, started: float) -> dict[str, Any]:
    """Provenance keys every ``summary.json`` starts with."""
    return {
        "command": command,
        "config": config.source,
        "config_name": config.name,
        "version": __version__,
        "runtime_s": round(time.perf_counter() - started, 4),
    }


def write_summary(out: OutputDir, summary: dict[str, Any]) -> None:
    """Stage ``summary.json`` listing the files of the run."""
    summary["files"] = [*out.written, "summary.json"]
    out.write_text("summary.json", json_text(summary))


def print_results_location(out: OutputDir) -> None:
    """Tell the user where the run's files are (after the output folder was published)."""
    print(f"results in {out.directory}/ (" + ", ".join(out.written) + ")")


def save_figure(out: OutputDir, name: str, fig) -> None:
    """Stage a matplotlib figure as PNG."""
    from ..plotting import save_figure as _save

    _save(fig, out.path_for(name))


def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Plain-text table with right-aligned columns; floats in 4 significant digits."""

    def cell(v: Any) -> str:
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    cells = [[cell(v) for v in row] for row in rows]
    widths = [
        max(len(h), *(len(r[j]) for r in cells)) if cells else len(h) for j, h in enumerate(headers)
    ]
    lines = ["  ".join(h.rjust(w) for h, w in zip(headers, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in cells]
    return "\n".join(lines)
