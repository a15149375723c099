"""``nsea gains``: gain-scheduled LQR design and gain-table export."""

from __future__ import annotations

import argparse
import time

import numpy as np

from .._io import csv_text, json_text, mat_bytes
from ..design.options import ENGINES, FORMS, GAIN_FORMS
from ..exceptions import ConfigError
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

With --discrete, the sampled-data design instead: eq 8 held by a zero-order hold at
[controller] rate_hz, discrete LQR per grid point by [controller] design ('lqrd': the
continuous cost over each sample, as MATLAB's lqrd; 'dlqr': Q, R per sample; 'lqrd' when the
design is 'continuous'), with one sample of computation delay if --delay or [controller]
delay_samples = 1. Every gain N1d(k), N2d(k) (and N_ud(k) with delay) gets the [schedule] fit
law (not 'exact': the discrete gains have no closed form) with its worst error checked densely;
N_FFd = N1d + (1 + N_ud)/(g_m n) (eq 9) is formed from them. Written into DIR (default
results/gains_discrete):
  discrete_gains.csv     k_Nm_per_rad, N1d, N2d, [N_ud,] N_FFd, then each *_fit
  discrete_schedule.h    C99 header: nsea_N1d(k), nsea_N2d(k), [nsea_N_ud(k),] nsea_N_FFd(k),
                         each with a *_lut table form; NSEA_D_RATE_HZ, NSEA_D_TS,
                         NSEA_D_METHOD, NSEA_D_DELAY_SAMPLES (names apart from schedule.h's)
  discrete_schedule.json the same schedule for scripts
  discrete_gains.mat     the table's columns, lut_k, lut_<gain>, rate_hz, Ts, method
  discrete_gains.png     the gains over k, their laws dashed, the continuous design dotted
  summary.json           design, rate_hz, Ts_s, method, delay, delay_samples, gains, fit
                         {gain: {form, params, max_rel_error, k_worst}}, fit_errors, ranges,
                         max_pole_radius, profile_coverage
A rate the design refuses (at or below the first pathological rate of the stiffest grid point,
or gains that change sign over the grid) is one error line naming controller.rate_hz.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out=None)
    parser.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="output folder, replaced as a whole by the run's files (default: results/gains, "
        "with --discrete results/gains_discrete); must be new, empty or written by nsea",
    )
    parser.add_argument(
        "--discrete",
        action="store_true",
        help="export the sampled-data design at [controller] rate_hz instead (method: "
        "[controller] design, 'lqrd' when 'continuous'): N1d(k), N2d(k), N_FFd(k)",
    )
    parser.add_argument(
        "--delay",
        action="store_true",
        help="with --discrete: design for one sample of computation delay (adds N_ud(k)); "
        "default [controller] delay_samples",
    )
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
    if args.delay and not args.discrete:
        raise ConfigError("--delay", "needs --discrete (the continuous design has no delay)",
                          "--discrete --delay")  # fmt: skip
    if args.out is None:
        args.out = "results/gains_discrete" if args.discrete else "results/gains"
    if args.discrete:
        return _run_discrete(args)
    from ..build import schedule_design
    from ..design.export import gains_table, gains_variables, schedule_header, schedule_json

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


def _run_discrete(args: argparse.Namespace) -> int:
    from ..build import discrete_method, discrete_schedule_design
    from ..design.export import (
        discrete_gains_table,
        discrete_gains_variables,
        discrete_schedule_header,
        discrete_schedule_json,
    )
    from ..design.lqr import lqr_sweep

    started = time.perf_counter()
    config = config_from_args(args)
    if args.fit is not None and args.fit not in GAIN_FORMS:
        raise ConfigError(repr(args.fit), "is the continuous N2 law only; the discrete gains "
                          "have no closed form", ", ".join(GAIN_FORMS) + " with --discrete",
                          "--fit")  # fmt: skip
    design = discrete_schedule_design(
        config, method=discrete_method(config), delay=True if args.delay else None, form=args.fit
    )
    sweep, unit, coverage = design.sweep, design.input_unit, design.coverage
    continuous = lqr_sweep(config, engine=args.engine)

    with output_dir(args) as out:
        out.write_text("discrete_gains.csv", csv_text(discrete_gains_table(design)))
        out.write_text(
            "discrete_schedule.h",
            discrete_schedule_header(design, config_name=config.name, input_unit=unit),
        )
        out.write_text(
            "discrete_schedule.json",
            json_text(discrete_schedule_json(design, config_name=config.name, input_unit=unit)),
        )
        out.write_bytes("discrete_gains.mat", mat_bytes(discrete_gains_variables(design)))
        save_figure(out, "discrete_gains.png", design.plot(continuous=continuous))
        summary = summary_header(config, NAME, started)
        summary.update(design.to_dict())
        summary["continuous"] = {"N1": float(continuous.N1[0]), "N_FF": continuous.N_FF,
                                 "N2_range": [float(continuous.N2.min()),
                                              float(continuous.N2.max())]}  # fmt: skip
        write_summary(out, summary)

    show = np.unique(np.linspace(0, sweep.k.size - 1, min(sweep.k.size, 5)).round().astype(int))
    units = {"N1d": f"{unit}/Nm", "N2d": f"{unit}s/Nm", "N_ud": "-"}
    headers = ["k [Nm/rad]"] + [f"{g} [{units[g]}]" for g in design.gains]
    headers += [f"N_FFd [{unit}/Nm]"] + [f"{g}_fit" for g in design.gains]
    rows = [
        (float(sweep.k[j]), *(float(getattr(sweep, g)[j]) for g in design.gains),
         float(sweep.N_FFd[j]), *(float(f(sweep.k[j])) for f in design.fits.values()))
        for j in show
    ]  # fmt: skip
    print(format_table(headers, rows))
    delay = ", 1 sample of delay" if sweep.delay else ""
    print(f"discrete design '{sweep.method}' at {sweep.rate_hz:g} Hz (Ts = {sweep.Ts:g} s{delay}); "
          f"largest closed-loop pole radius {float(np.abs(sweep.poles).max()):.4g}")  # fmt: skip
    for g, fit in design.fits.items():
        print(f"{g}: {fit.form} law worst relative error {100 * fit.max_rel_error:.3g} % at "
              f"k = {fit.k_worst:.4g} Nm/rad; laws: "
              + ", ".join(f"{f} {100 * e.max_rel_error:.2g} %"
                          for f, e in design.laws[g].items()))  # fmt: skip
    print(f"N_FFd = N1d + {'(1 + N_ud) ' if sweep.delay else ''}{design.N_FF_offset:.6g} {unit}/Nm "
          f"(eq 9); continuous N1 = {float(continuous.N1[0]):.6g} {unit}/Nm")  # fmt: skip
    reach = coverage["tau_at_k_max_Nm"]
    print(
        f"profile {coverage['profile']['kind']}: k_max = {sweep.k[-1]:.4g} Nm/rad "
        + (f"is reached at |tau| = {reach:.4g} Nm" if reach is not None else "is never reached")
    )
    print_results_location(out)
    return 0
