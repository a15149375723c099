"""``nsea element``: torque, stiffness and figures of merit of a magnet element (slice or 3-D)."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from .._io import csv_text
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

NAME = "element"
HELP = "magnet element: torque and stiffness curves, figures of merit, optional 3-D check"
DESCRIPTION = """\
Build the magnet element of the config's [element] section (geometry eqs 1-3, pair force from
physics or a vendor table, optionally scaled to quoted_max_force_N), evaluate the slice model
(eqs 4-6) and write into DIR:
  manifest.json  every file of the run with its size and SHA-256 (the folder is
                 replaced as a whole: it holds one complete run)
  summary.json   peak_torque_Nm, k0_Nm_per_rad, k_max_Nm_per_rad (at alpha_max - 0.5 deg: k is
                 unbounded at contact), stiffness_ratio (k_max/k0), alpha_max_deg, n_magnets,
                 magnet_volume_mm3 (one magnet), magnet_mass_kg (all), element_volume_mm3
                 (pi R2^2 h), torque_density_Nm_per_mm3, stiffness_density_Nm_per_rad_mm3
                 (per element volume), geometry, force;
                 with --method 3d also peak_torque_3d_Nm, k0_3d_Nm_per_rad,
                 slice_vs_3d_max_rel_diff (largest |tau_3d - tau_slice| over
                 |alpha| <= alpha_max - 0.5 deg relative to the slice peak) and
                 slice_vs_3d_alpha_worst_deg
  profile.csv    alpha_rad,tau_Nm,k_Nm_per_rad (401 deflections)
  element.png    torque and stiffness over deflection
  slice_vs_3d.csv, slice_vs_3d.png   (--method 3d) both torques and their difference
  measured_fit.png, measured_fit.csv (--measured CSV) odd monotonic polynomial fitted to the
                 measured (alpha_deg|alpha_rad, tau_Nm) points against the model; summary keys
                 measured_fit_coeffs, measured_fit_residual_rms_Nm, measured_fit_residual_max_Nm
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out="results/element")
    for action in parser._actions:
        if action.dest == "config":
            action.default = "prototype_box"
            action.help = action.help.replace("default: paper_sim", "default: prototype_box")
    parser.add_argument(
        "--method",
        choices=("slice", "3d"),
        default="slice",
        help="slice model only, or also the full 3-D magpylib check (default: slice)",
    )
    parser.add_argument(
        "--n-alpha",
        type=int,
        default=41,
        metavar="N",
        help="deflections of the 3-D check over [-alpha_max, alpha_max] (default: 41)",
    )
    parser.add_argument(
        "--measured",
        type=Path,
        default=None,
        metavar="CSV",
        help="static characterisation to fit and compare (header alpha_deg|alpha_rad,tau_Nm)",
    )
    parser.add_argument(
        "--degree",
        type=int,
        default=7,
        help="highest odd power of the measured-data fit (default: 7)",
    )
    parser.add_argument(
        "--no-cache", action="store_true", help="do not read or write the force-curve disk cache"
    )


def _measured_fit(path: Path, degree: int):
    """The measured-data fit of ``--measured``; errors name the file (or ``--degree``)."""
    import numpy as np

    from ..csvdata import read_numeric_csv
    from ..profile import fit_measured_profile

    data, names = read_numeric_csv(path, [("alpha_deg", "alpha_rad"), ("tau_Nm",)])
    alpha = data[names[0]]
    if names[0] == "alpha_deg":
        alpha = np.radians(alpha)
    try:
        return fit_measured_profile(alpha, data["tau_Nm"], degree=degree)
    except ConfigError as exc:
        if exc.key == "degree":
            raise ConfigError(str(degree), exc.problem, exc.allowed, "--degree") from None
        key = {"alpha": names[0], "tau": "tau_Nm"}.get(exc.key, exc.key)
        problem = exc.problem
        if exc.key == "alpha":  # the message counts rows of the file, which is what it says
            problem = problem.replace(" points;", " rows;")
        raise ConfigError(key, problem, exc.allowed, str(path)) from None


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    config = config_from_args(args)
    if args.n_alpha < 3:
        raise ConfigError(str(args.n_alpha), "is too few deflections", ">= 3", "--n-alpha")
    if args.degree < 1 or args.degree % 2 == 0:
        raise ConfigError(
            str(args.degree), "is not a positive odd number", "1, 3, 5, ...", "--degree"
        )
    from ..build import element_profile_from_config
    from ..plotting import plot_element

    profile = element_profile_from_config(config, use_cache=not args.no_cache)
    metrics = profile.metrics()
    fit = None
    if args.measured is not None:
        fit = _measured_fit(args.measured, args.degree)
    comparison = None
    if args.method == "3d":
        from ..element.field3d import slice_vs_3d

        comparison = slice_vs_3d(profile, n_alpha=args.n_alpha, progress=True)

    with output_dir(args) as out:
        out.write_text(
            "profile.csv",
            csv_text(
                {"alpha_rad": metrics.alpha, "tau_Nm": metrics.tau, "k_Nm_per_rad": metrics.k}
            ),
        )
        save_figure(out, "element.png", plot_element(metrics))
        summary = summary_header(config, NAME, started)
        summary["method"] = args.method
        summary.update(metrics.summary())
        if comparison is not None:
            c = comparison.to_dict()
            for key in (
                "peak_torque_3d_Nm",
                "k0_3d_Nm_per_rad",
                "slice_vs_3d_max_rel_diff",
                "slice_vs_3d_alpha_worst_deg",
            ):
                summary[key] = c[key]
            summary["engine_3d"] = comparison.engine
            out.write_text(
                "slice_vs_3d.csv",
                csv_text(
                    {
                        "alpha_rad": comparison.alpha,
                        "tau_slice_Nm": comparison.tau_slice,
                        "tau_3d_Nm": comparison.tau_3d,
                    }
                ),
            )
            save_figure(out, "slice_vs_3d.png", comparison.plot())
        if fit is not None:
            summary["measured_fit_coeffs"] = list(fit.coeffs)
            summary["measured_fit_residual_rms_Nm"] = fit.residual_rms
            summary["measured_fit_residual_max_Nm"] = fit.residual_max
            summary["measured_fit_constrained"] = fit.constrained
            out.write_text(
                "measured_fit.csv",
                csv_text(
                    {
                        "alpha_rad": fit.alpha,
                        "tau_measured_Nm": fit.tau,
                        "tau_fit_Nm": fit.profile.tau(fit.alpha),
                        "tau_model_Nm": profile.tau(fit.alpha, extrapolate=True),
                    }
                ),
            )
            save_figure(out, "measured_fit.png", fit.plot(model=profile))
        summary["geometry"] = metrics.geometry
        summary["force"] = {**metrics.force, **profile.force.inputs}
        summary["runtime_s"] = round(time.perf_counter() - started, 4)
        write_summary(out, summary)

    g = profile.geometry
    rows = [
        ("peak torque", metrics.peak_torque, "Nm"),
        ("k0", metrics.k0, "Nm/rad"),
        ("k_max (alpha_max - 0.5 deg)", metrics.k_max, "Nm/rad"),
        ("stiffness ratio", metrics.stiffness_ratio, "-"),
        ("alpha_max", metrics.alpha_max_deg, "deg"),
        ("magnets", metrics.n_magnets, "-"),
        ("magnet volume (one)", metrics.magnet_volume * 1e9, "mm^3"),
        ("torque density", metrics.torque_density * 1e-9, "Nm/mm^3"),
        ("stiffness density", metrics.stiffness_density * 1e-9, "Nm/(rad mm^3)"),
    ]
    if comparison is not None:
        rows += [
            ("peak torque (3-D)", comparison.peak_torque_3d, "Nm"),
            ("k0 (3-D)", comparison.k0_3d, "Nm/rad"),
            ("slice vs 3-D max diff", 100 * comparison.max_rel_diff, "% of peak"),
        ]
    if fit is not None:
        rows.append(("measured fit rms residual", fit.residual_rms, "Nm"))
    print(format_table(["quantity", "value", "unit"], rows))
    print(
        f"{g.shape} element, N = {g.N}, R1..R2 = {g.R1 * 1e3:.4g}..{g.R2 * 1e3:.4g} mm, "
        f"force {profile.force.source} (scale {profile.force.scale:.4g})"
        + (
            f"; 3-D worst at {math.degrees(comparison.alpha_worst):.3g} deg"
            if comparison is not None
            else ""
        )
    )
    print_results_location(out)
    return 0
