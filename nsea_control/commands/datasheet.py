"""``nsea datasheet``: the actuator's datasheet, one page per topic (HTML and PDF)."""

from __future__ import annotations

import argparse
import time

from ._common import add_config_arguments

NAME = "datasheet"
HELP = "actuator datasheet: torque-bandwidth map, feasible amplitude, impedance, limits"
DESCRIPTION = """\
Run the datasheet studies on CONFIG and write into DIR:
  datasheet.html   self-contained page, one section per topic, headline figures first
  datasheet.pdf    the same, printable (a cover with the headlines, then per topic a page of
                   tables and its figures)
  summary.json     headlines, left_out (entries the config lacks the data for, with the reason)
                   and per topic its summary
  <table>.csv, <topic>_<i>.png
Topics:
  torque_bandwidth  -3 dB bandwidth over preload x amplitude (10 x 6 by default, the
                    frequencies of [experiments.tracking] from 1 Hz), non-linear loop with every
                    limit of the config on, output fixed; the small-signal value beside it;
                    cells the spring cannot carry are marked, not filled
  feasible          feasible torque amplitude vs frequency per preload: current-limit,
                    voltage/back-EMF and spring-range bounds, on both sides of the
                    locked-output resonance (with the CJT-style line for comparison)
  impedance         output impedance Z = -tau/q' at constant tau_ref per preload and the band
                    where Re Z < 0 (not passive), continuous and sampled
  limits            rated and peak output torque (thermal model), torque-speed envelope at
                    V_bus, spring energy and stiffness vs torque
A config without [motor] / [thermal] sections runs what it can and lists what it left out.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out="results/datasheet")
    parser.add_argument("--only", default=None, metavar="TOPIC,...",
                        help="topics to run (default: all): torque_bandwidth, feasible, "
                        "impedance, limits")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def run(args: argparse.Namespace) -> int:
    from functools import partial

    from ..background import BackgroundJobs
    from ..datasheet import PNG_DPI, build_datasheet, write_datasheet
    from ..plotting.base import render_pngs
    from ._common import (
        config_from_args,
        output_dir,
        print_model_line,
        print_results_location,
        summary_header,
        write_summary,
    )

    started = time.perf_counter()
    config = config_from_args(args)
    only = None if args.only is None else [s.strip() for s in args.only.split(",") if s.strip()]
    jobs = BackgroundJobs()

    def draw(page) -> None:
        jobs.submit(page.name, partial(render_pngs, page.result.figures, PNG_DPI))

    ds = build_datasheet(config, only=only, progress=not args.no_progress, on_page=draw)
    with output_dir(args) as out:
        write_datasheet(ds, out, jobs.results())
        summary = summary_header(config, NAME, started)
        summary.update({k: v for k, v in ds.to_dict().items() if k not in summary})
        write_summary(out, summary)
    width = max(len(p.title) for p in ds.pages)
    for p in ds.pages:
        print(f"{p.title:<{width}}  {p.result.headline()}")
    for topic, items in ds.left_out().items():
        for what, why in items.items():
            print(f"left out: {topic}: {what}: {why}")
    print_model_line(config)
    print_results_location(out)
    return 0
