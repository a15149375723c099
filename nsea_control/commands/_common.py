"""Pieces shared by the CLI subcommands: config arguments, output folder, tables, summaries."""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from .._io import OutputDir, check_output_dir, json_text
from .._version import __version__

if TYPE_CHECKING:
    from ..params import Config

__all__ = [
    "add_config_arguments",
    "add_out_argument",
    "config_from_args",
    "format_table",
    "output_dir",
    "save_figure",
    "summary_header",
]


def add_config_arguments(parser: argparse.ArgumentParser, *, default_out: str | None) -> None:
    """Add ``CONFIG``, ``--set`` and (when ``default_out`` is given) ``--out``."""
    from ..config import shipped_configs  # here: a command without a config (analyze) skips it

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
        add_out_argument(parser, default_out)


def add_out_argument(parser: argparse.ArgumentParser, default_out: str) -> None:
    """Add ``--out DIR`` (kept as typed, so that errors name it as the user wrote it)."""
    parser.add_argument(
        "--out",
        default=default_out,
        metavar="DIR",
        help=f"output folder, replaced as a whole by the run's files (default: {default_out}); "
        "must be new, empty or written by nsea",
    )


COMPARE_DISCRETE_HELP = (
    "compare, at [controller] rate_hz, the continuous design run sampled (gs) against the "
    "sampled-data design (gs_d, [controller] design; lqrd when 'continuous'), instead of the "
    "default comparison"
)


def add_compare_discrete_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--compare-discrete`` (``nsea step`` and ``nsea bode``)."""
    parser.add_argument("--compare-discrete", action="store_true", help=COMPARE_DISCRETE_HELP)


def compare_discrete_summary(config: Config) -> dict[str, Any]:
    """What ``summary.json`` records of a ``--compare-discrete`` run."""
    c = config.controller
    return {
        "rate_hz": c.rate_hz,
        "schedule": c.schedule,
        "gs": "continuous LQR schedule, sampled with zero-order hold",
        "gs_d": f"sampled-data LQR schedule ({'lqrd' if c.design == 'continuous' else c.design})",
    }


def compile_simulator_ahead(config: Config) -> None:
    """On a first run, compile the integrator kernel of ``config``'s model under its first
    controller in a forked child while the command goes on (:func:`nsea_control.sim.ahead.
    compile_ahead`); nothing is built when the kernels are cached."""
    from ..sim.ahead import compile_ahead

    def scenario():
        from ..build import actuator_model, controllers_from_config

        controller = next(iter(controllers_from_config(config).values()))
        return actuator_model(config), controller, config.simulation.dt_s

    compile_ahead(scenario)


def config_from_args(args: argparse.Namespace) -> Config:
    """Load the config named on the command line with its ``--set`` overrides.

    Also checks ``--out`` (when the command has one) before any work is done, so that a bad
    output folder is reported at once, not after the simulation.
    """
    from ..config import load_config

    config = load_config(args.config, overrides=args.overrides)
    if getattr(args, "out", None) is not None:
        check_output_dir(args.out, flag="--out")
    return config


def output_dir(args: argparse.Namespace) -> OutputDir:
    """The run's :class:`~nsea_control._io.OutputDir` for ``--out`` (errors name ``--out``)."""
    return OutputDir(args.out, flag="--out")


def summary_header(config: Config, command: str, started: float) -> dict[str, Any]:
    """Provenance keys every ``summary.json`` starts with (``extensions``: the components
    beyond the paper's plant that the config turns on, :func:`nsea_control.build.extensions`)."""
    from ..build import extensions

    return {
        "command": command,
        "config": config.source,
        "config_name": config.name,
        "version": __version__,
        "runtime_s": round(time.perf_counter() - started, 4),
        "extensions": extensions(config),
    }


def print_model_line(config: Config) -> None:
    """Say which model ran: the paper's plant, or the extensions the config turns on."""
    from ..build import extensions_text

    print(extensions_text(config))


def write_summary(out: OutputDir, summary: dict[str, Any]) -> None:
    """Stage ``summary.json`` listing the files of the run."""
    summary["files"] = [*out.written, "summary.json"]
    out.write_text("summary.json", json_text(summary))


def print_results_location(out: OutputDir) -> None:
    """Tell the user where the run's files are (after the output folder was published)."""
    print(f"results in {out.directory}/ (" + ", ".join([*out.written, "manifest.json"]) + ")")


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
