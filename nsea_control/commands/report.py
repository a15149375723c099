"""``nsea report``: every study that applies to a config, in one self-contained HTML page."""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial

from ..background import BackgroundJobs
from ..exceptions import ConfigError, OutputError
from ..report import STUDIES, StudyOutcome, build_report, write_report
from ._common import add_config_arguments, compile_simulator_ahead, config_from_args

NAME = "report"
HELP = "run every study that applies to a config and write one self-contained HTML report"
DESCRIPTION = """\
Run, for CONFIG, every study that applies: element (magnet element curves, when the config has
an [element] section), gains (LQR schedule), step, bode (torque tracking), transparency and
certify (stability certificate, as `nsea certify` with its defaults; gs_d is left out, with the
reason, where its sampled-data design refuses the config); a study that cannot run on this
config is skipped with the reason (page, summary and stdout).
Write into DIR:
  report.html    one self-contained page: tables and figures of every study (figures embedded
                 as PNG, no network needed), the config, the toolbox version and the run time
  manifest.json  every file of the run with its size and SHA-256 (the folder is
                 replaced as a whole: it holds one complete run)
  summary.json   config, version, created_utc, runtime_s, success, studies{study: {status,
                 reason, runtime_s}}, skipped{study: reason}, and the studies' summaries under
                 element, gains, step, bode, transparency, certify (null when not run)
  <table>.csv    the data of every table;  <study>_<i>.png  every figure
Exit status: 0 when every study ran or was skipped for a reason, 1 when a study failed
(an internal error; the page is still written), 2 for a user error (nothing written).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out="results/report")
    parser.add_argument(
        "--only",
        default=None,
        metavar="STUDY[,STUDY...]",
        help="run only these studies (of " + ", ".join(STUDIES) + ")",
    )
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress bar (one line per study remains)"
    )


def _line(outcome: StudyOutcome) -> None:
    from tqdm import tqdm

    note = f"  {outcome.reason or outcome.headline}"
    tqdm.write(
        f"  {outcome.name:<13s}{outcome.status:<12s}{outcome.runtime_s:6.2f} s{note}",
        file=sys.stdout,
    )


def _only(text: str) -> list[str]:
    """The studies of ``--only a,b``; an unknown or missing name is a one-line error."""
    names = [s.strip() for s in text.split(",") if s.strip()]
    allowed = "a comma-separated subset of " + ", ".join(STUDIES)
    if not names:
        raise ConfigError(repr(text), "names no study", allowed, "--only")
    for name in names:
        if name not in STUDIES:
            raise ConfigError(name, "unknown study", allowed, "--only")
    return names


def _by_study(pngs: dict[str, bytes]) -> dict[str, list[bytes]]:
    """``{study: [PNG, ...]}`` from the jobs' ``{"study/i": PNG}`` (in submission order)."""
    out: dict[str, list[bytes]] = {}
    for key, png in pngs.items():
        out.setdefault(key.rsplit("/", 1)[0], []).append(png)
    return out


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    config = config_from_args(args)
    studies = None if args.only is None else _only(args.only)
    print(f"nsea report {config.name}:", flush=True)
    jobs = BackgroundJobs()

    def finished(outcome: StudyOutcome) -> None:
        _line(outcome)
        if outcome.ran:
            from ..plotting.base import png_bytes  # imported once, here: the children share it

            # made here, drawn each in a child: the last study's figures draw side by side
            for i, fig in enumerate(outcome.figures()):
                jobs.submit(f"{outcome.name}/{i}", partial(png_bytes, fig))

    report = build_report(config, studies=studies, progress=not args.no_progress,
                          on_study=finished, background=("certify",),
                          prepare=partial(compile_simulator_ahead, config))  # fmt: skip
    try:
        page = write_report(report, args.out, figures=_by_study(jobs.results()))
    except OutputError as exc:
        raise exc.with_source("--out") from None
    skipped = [o for o in report.outcomes if not o.ran]
    if skipped:
        print("not run: " + "; ".join(f"{o.name} ({o.status})" for o in skipped))
    total = time.perf_counter() - started
    print(f"report: {page.resolve()}  ({total:.1f} s; summary.json, CSV and PNG in {args.out}/)")
    if not report.success:
        print("error: a study failed: " + report.message, file=sys.stderr)
        return 1
    return 0
