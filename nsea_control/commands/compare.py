"""``nsea compare``: several designs side by side on the datasheet's metrics and curves."""

from __future__ import annotations

import argparse
import time

NAME = "compare"
HELP = "designs side by side: datasheet metrics and curves of several configs on shared axes"
DESCRIPTION = """\
Run the datasheet studies (nsea datasheet) of every CONFIG (two or more: .toml paths or
shipped names) and write into DIR:
  compare.csv      one row per metric (torque range, stiffness at zero torque and peak,
                   small-signal and non-linear bandwidth, feasible amplitude at 1 and 10 Hz,
                   lowest non-passive frequency of the sampled loop, rated and peak torque,
                   spring energy), one column per design (empty: not available for it)
  summary.json     the same as metrics, units, every design's headlines and left_out
  compare_1.png    bandwidth vs preload (non-linear at the smallest amplitude; small-signal
                   dashed), compare_2.png feasible amplitude vs frequency, compare_3.png
                   stiffness vs torque, every design on shared axes
E.g. nsea compare paper_sim linear_k30.toml linear_k300.toml (a linear SEA: [profile]
kind = "polynomial", coeffs = [30.0]).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ._common import add_out_argument

    parser.add_argument("configs", nargs="+", metavar="CONFIG",
                        help="two or more configs (.toml paths or shipped names)")  # fmt: skip
    add_out_argument(parser, "results/compare")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def run(args: argparse.Namespace) -> int:
    from .._io import csv_text
    from ..config import load_config
    from ..studies.compare import compare_designs
    from ._common import (
        format_table,
        output_dir,
        print_results_location,
        save_figure,
        summary_header,
        write_summary,
    )

    started = time.perf_counter()
    configs = [load_config(c) for c in args.configs]
    cmp = compare_designs(configs, progress=not args.no_progress)
    table = cmp.table()
    with output_dir(args) as out:
        out.write_text("compare.csv", csv_text(table.columns()))
        for i, fig in enumerate(cmp.figures(), start=1):
            save_figure(out, f"compare_{i}.png", fig)
        summary = summary_header(configs[0], NAME, started)
        for key in ("config", "config_name", "extensions"):  # one per design, in the summary
            summary.pop(key)
        summary.update(cmp.summary())
        write_summary(out, summary)
    print(format_table(table.headers, [tuple("-" if v is None else v for v in r)
                                       for r in table.rows]))  # fmt: skip
    print_results_location(out)
    return 0
