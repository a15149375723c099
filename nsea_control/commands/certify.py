"""``nsea certify``: stability certificate of the scheduled loop under time-varying stiffness."""

from __future__ import annotations

import argparse
import time
from functools import partial

import numpy as np

from .._io import OutputDir, csv_text
from ..analysis.lpv import CONTROLLERS
from ..analysis.options import EXAMPLE_SUPPLY_V, SOLVERS
from ..exceptions import ConfigError
from ._common import (
    add_config_arguments,
    config_from_args,
    format_table,
    print_results_location,
    summary_header,
    write_summary,
)

NAME = "certify"
HELP = "certify the scheduled loop's stability for every frozen k and under time-varying k"
DESCRIPTION = f"""\
For each controller (GS-LQR with the exact, fit and lut N2 laws; the fixed low and high LQRs;
PID+FF tuned at k_low; the DOB around the GS-LQR), continuous and sampled at [controller]
rate_hz, and the sampled-data GS design gs_d (sampled only, its N1d(k) and feed-forward
scheduled), over the stiffness interval (default: the schedule range [schedule] k_min..k_max):
  1. frozen-time verdict: spectral abscissa (continuous) / spectral radius (sampled) of the
     closed loop checked on an adaptive grid, with a Bauer-Fike bound between checked points,
     so the verdict covers the interval; worst damping ratio and decay rate, and where;
  2. rate certificate: a Lyapunov function x' P(k) x (common P, affine, quadratic in k) with
     A'P + PA +- |dk/dt| dP/dk < 0 (sampled: Ad'P(k')Ad - P(k) < 0 for |k' - k| <= Ts |dk/dt|),
     solved as an SDP (Clarabel, SCS as fallback) and re-checked in numpy on grids at least 10x
     finer, with a Lipschitz margin between re-check points. Two rate bounds: uniform
     |dk/dt| <= nu (nu* [Nm/(rad s)], SPEC section 9) and the actuator's own
     |dk/dt| <= |dk/dalpha|(k) |alpha_dot| (the certified deflection rate [rad/s]);
  3. verdict: "certified for every motion of this actuator" when the certified deflection
     rate reaches the actuator's (motor speed / n + output speed), else "certified up to X rad/s
     of deflection rate (the actuator can reach Y)", or "not certified: <reason>".
Speed bounds: the config has no supply voltage yet, so they are flags with EXAMPLE defaults:
{EXAMPLE_SUPPLY_V:g} V / g_m for the motor (the no-load speed V/k_e of an assumed 24 V supply,
457 rad/s for the paper's motor; not a datasheet value: pass your motor's no-load speed at its
supply voltage) and the config's [experiments.transparency] velocity_amplitude_rad_s for the
output (the fastest output motion the config's studies impose).
Writes into DIR:
  summary.json   physical (speed bounds, max |dk/dalpha|, nu_max), assumptions, and results:
                 one record per (controller, mode) with frozen_stable, spectral_bound,
                 worst_damping, k_worst_damping, worst_decay_rate_per_s, k_worst_decay,
                 nu_star_Nm_per_rad_s, deflection_rate_star_rad_s ("inf": any rate),
                 common_p, certified_every_motion, verdict, and the full frozen verdict and
                 certificates (solver, status, LMI margin, re-check residuals, P(k) coefficients)
  certify.csv    the flat columns of every record
  frozen.csv     controller, mode, k_Nm_per_rad, value (spectral abscissa [1/s] or radius [-])
  spectral_abscissa.png   frozen-time spectral abscissa / radius over k per controller
  certified_rate.png      certified vs physical stiffness rate over k
A solver failure, an infeasible LMI or a missing solver is a verdict, not an error.
"""

_FLAT = ("controller", "mode", "frozen_stable", "spectral_bound", "worst_damping",
         "k_worst_damping", "worst_decay_rate_per_s", "k_worst_decay", "nu_star_Nm_per_rad_s",
         "deflection_rate_star_rad_s", "common_p", "certified_every_motion", "verdict")  # fmt: skip


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out="results/certify")
    parser.add_argument(
        "--max-motor-speed-rad-s", type=float, default=None, metavar="W",
        help=f"motor speed bound [rad/s] (default: example value {EXAMPLE_SUPPLY_V:g} V / g_m)",
    )  # fmt: skip
    parser.add_argument(
        "--max-output-speed-rad-s", type=float, default=None, metavar="W",
        help="output speed bound [rad/s] (default: example value, the config's "
        "[experiments.transparency] velocity_amplitude_rad_s)",
    )  # fmt: skip
    parser.add_argument(
        "--controllers", default=",".join(CONTROLLERS), metavar="LIST",
        help=f"comma-separated subset of {', '.join(CONTROLLERS)} (default: all)",
    )  # fmt: skip
    parser.add_argument(
        "--mode", choices=("both", "continuous", "sampled"), default="both",
        help="continuous loop, sampled loop at [controller] rate_hz, or both (default)",
    )  # fmt: skip
    parser.add_argument(
        "--delay-samples", type=int, choices=(0, 1), default=0,
        help="computation delay of the sampled law [samples] (default 0)",
    )  # fmt: skip
    parser.add_argument(
        "--k-range", type=float, nargs=2, default=None, metavar=("KMIN", "KMAX"),
        help="stiffness interval to certify [Nm/rad] (default: the schedule range)",
    )  # fmt: skip
    parser.add_argument(
        "--grid", type=int, default=31, metavar="N",
        help="LMI solve-grid points over the interval (default 31; re-checked 10x finer)",
    )  # fmt: skip
    parser.add_argument(
        "--solver", choices=[s.lower() for s in SOLVERS], default="clarabel",
        help="SDP solver tried first; the other one is the fallback (default clarabel)",
    )  # fmt: skip
    parser.add_argument(
        "--engine", choices=("direct", "cvxpy"), default="direct",
        help="hand the LMIs to the solver's own API (default) or go through cvxpy",
    )  # fmt: skip


def _controllers(text: str) -> list[str]:
    from ..studies.certify import check_controller_names

    names = [c.strip() for c in text.split(",") if c.strip()]
    return check_controller_names(names, "--controllers", "")


def _study(args, config):
    from ..studies.certify import certify_study

    if args.grid < 3:
        raise ConfigError("--grid", f"{args.grid} is too small", "integer >= 3")
    first = args.solver.upper()
    return certify_study(
        config,
        _controllers(args.controllers),
        continuous=args.mode in ("both", "continuous"),
        sampled=args.mode in ("both", "sampled"),
        delay_samples=args.delay_samples,
        k_range=tuple(args.k_range) if args.k_range else None,
        max_motor_speed_rad_s=args.max_motor_speed_rad_s,
        max_output_speed_rad_s=args.max_output_speed_rad_s,
        n_grid=args.grid,
        solvers=(first, *[s for s in SOLVERS if s != first]),
        engine=args.engine,
        while_waiting=_import_plotting,
    )


def _frozen_columns(study) -> dict[str, list]:
    cols: dict[str, list] = {"controller": [], "mode": [], "k_Nm_per_rad": [], "value": []}
    for r in study.records:
        n = r.frozen.k.size
        cols["controller"] += [r.controller] * n
        cols["mode"] += [r.mode] * n
        cols["k_Nm_per_rad"] += r.frozen.k.tolist()
        cols["value"] += r.frozen.value.tolist()
    return cols


def _rate(x) -> str:
    if x is None:
        return "-"
    return "any" if np.isinf(x) else f"{x:.4g}"


def _print(study) -> None:
    rows = [
        (r.controller, r.mode, "stable" if r.frozen.stable else "UNSTABLE",
         f"{r.frozen.worst_damping:.3f} @ {r.frozen.k_worst_damping:.4g}",
         r.frozen.worst_decay_rate,
         _rate(None if r.stiffness_rate is None else r.stiffness_rate.rate),
         _rate(None if r.deflection_rate is None else r.deflection_rate.rate),
         "every motion" if r.every_motion else "no")
        for r in study.records
    ]  # fmt: skip
    headers = ["controller", "mode", "frozen", "worst zeta @ k", "decay [1/s]",
               "nu* [Nm/(rad s)]", "alpha_dot* [rad/s]", "certified"]  # fmt: skip
    print(format_table(headers, rows))
    p = study.physical
    print(
        f"actuator: |alpha_dot| <= {p.max_deflection_rate:.4g} rad/s, max |dk/dalpha| = "
        f"{p.max_dk_dalpha:.4g} Nm/rad^2 over k in [{p.k_min:g}, {p.k_max:g}] Nm/rad: "
        f"nu_max = {p.nu_max:.4g} Nm/(rad s) (speed bounds: see summary.json 'sources')"
    )
    for r in study.records:
        print(f"  {r.controller} ({r.mode}): {r.verdict}")


def _import_plotting() -> None:
    """Import the plotting modules (matplotlib: about half a second), while the certificate's
    children finish the longest loops."""
    from .. import plotting  # noqa: F401


def _save_figures(out: OutputDir, figures) -> None:
    """Stage each ``(name, figure)`` as PNG: all but the last drawn in forked children while
    this process draws the last (matplotlib draws on one core); one after the other here where
    a fork is not possible (:class:`~nsea_control.background.BackgroundJobs`). The paths are
    taken here, so that this process's OutputDir lists every file."""
    from ..background import BackgroundJobs
    from ..plotting import save_figure as draw

    jobs = BackgroundJobs()
    for name, fig in figures[:-1]:
        jobs.submit(name, partial(draw, fig, out.path_for(name)))
    name, fig = figures[-1]
    draw(fig, out.path_for(name))
    jobs.results()


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    config = config_from_args(args)
    study = _study(args, config)
    data = study.to_dict()
    flat = {key: [rec[key] for rec in data["results"]] for key in _FLAT}
    with OutputDir(args.out) as out:
        out.write_text("certify.csv", csv_text(flat))
        out.write_text("frozen.csv", csv_text(_frozen_columns(study)))
        _save_figures(out, (("spectral_abscissa.png", study.plot()),
                            ("certified_rate.png", study.plot_rates())))  # fmt: skip
        summary = summary_header(config, NAME, started)
        summary.update(data)
        write_summary(out, summary)
    _print(study)
    print_results_location(out)
    return 0
