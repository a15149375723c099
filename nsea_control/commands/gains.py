"""``nsea gains``: gain-scheduled LQR design and gain-table export."""

from __future__ import annotations

import argparse
import time

import numpy as np

from .._io import csv_text, json_text, mat_bytes
from ..build import schedule_design
from ..design.export import gains_table, gains_variables, schedule_header, schedule_json
from ..design.lqr import ENGINES
from ..design.schedule import FORMS
from ._common import (
    add_config_arguments,
    config_from_args,
    format_table,
    output_dir,
    print_results_location,
    save_figure,
    summary_header,
    write_summary,
)

NAME = "gains"
HELP = "design the gain-scheduled LQR and export its schedule (CSV, JSON, C header, figure)"
DESCRIPTION = """\
Sweep the LQR of the linear model (eq 8) over the config's stiffness grid, fit the N2(k) law
([schedule] fit), and write into DIR:
  gains.csv      k_Nm_per_rad,N1,N2,N2_fit per grid point
  manifest.json  every file of the run with its size and SHA-256 (the folder is
                 replaced as a whole: it holds one complete run)
  summary.json   N1, N_FF, k_min, k_max, n_points, engine, fit{form,params,max_rel_error},
                 profile_coverage (torque range where the profile reaches the grid),
                 fit_errors (worst relative error of every law)
  schedule.h     C99 header: NSEA_N1, NSEA_N_FF, nsea_N2(k) (the fit), nsea_N2_lut(k) (table)
  schedule.json  the same schedule for scripts
  gains.mat      k, N1, N2, N2_fit, N_FF, lut_k, lut_N2 for MATLAB (load('gains.mat'))
  gains.png      N1 and N2 over k, the fit dashed
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out="results/gains")
    parser.add_argument(
        "--engine",
        choices=ENGINES,
        default=None,
        help="Riccati solver (default: [lqr] engine of the config)",
    )
    parser.add_argument(
        "--fit",
        choices=FORMS,
        default=None,
        help="N2(k) law to export (default: [schedule] fit of the config)",
    )


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    config = config_from_args(args)
    design = schedule_design(config, engine=args.engine, form=args.fit)
    sweep, fit, coverage, unit = design.sweep, design.fit, design.coverage, design.input_unit

    with output_dir(args) as out:
        out.write_text("gains.csv", csv_text(gains_table(sweep, fit)))
        out.write_text("schedule.h", schedule_header(fit, config_name=config.name, input_unit=unit))
        out.write_text(
            "schedule.json", json_text(schedule_json(fit, config_name=config.name, input_unit=unit))
        )
        out.write_bytes("gains.mat", mat_bytes(gains_variables(sweep, fit)))
        save_figure(out, "gains.png", design.plot())
        summary = summary_header(config, NAME, started)
        summary.update(design.to_dict())
        write_summary(out, summary)

    show = np.unique(np.linspace(0, sweep.k.size - 1, min(sweep.k.size, 5)).round().astype(int))
    rows = [
        (float(sweep.k[j]), float(sweep.N1[j]), float(sweep.N2[j]), float(fit(sweep.k[j])))
        for j in show
    ]
    print(format_table(["k [Nm/rad]", f"N1 [{unit}/Nm]", f"N2 [{unit}s/Nm]", "N2_fit"], rows))
    print(
        f"N_FF = {sweep.N_FF:.6g} {unit}/Nm; {fit.form} fit worst relative error "
        f"{100 * fit.max_rel_error:.3g} % at k = {fit.k_worst:.4g} Nm/rad ({sweep.engine} engine)"
    )
    reach = coverage["tau_at_k_max_Nm"]
    print(
        f"profile {coverage['profile']['kind']}: stiffness {coverage['profile_k_min']:.4g} to "
        f"{coverage['profile_k_max']:.4g} Nm/rad over {coverage['tau_range_Nm'][0]:.4g} to "
        f"{coverage['tau_range_Nm'][1]:.4g} Nm; k_max = {sweep.k[-1]:.4g} Nm/rad "
        + (f"is reached at |tau| = {reach:.4g} Nm" if reach is not None else "is never reached")
    )
    print(
        "laws: " + ", ".join(f"{f} {100 * g.max_rel_error:.2g} %" for f, g in design.fits.items())
    )
    print_results_location(out)
    return 0
