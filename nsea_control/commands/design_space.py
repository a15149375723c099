"""``nsea design-space``: the design-space study of the magnet element (SPEC section 2)."""

from __future__ import annotations

import argparse
import time

import numpy as np

from .._io import check_output_dir, csv_text
from .._version import __version__
from ._common import (
    add_out_argument,
    format_table,
    output_dir,
    print_results_location,
    save_figure,
    write_summary,
)

NAME = "design-space"
HELP = "magnet element design space: beta_max(alpha_max, N), curves over N, R2 study"
DESCRIPTION = """\
Reproduce the design-space study of SPEC section 2 (physics pair force, unscaled) into DIR:
  beta_max.csv, beta_max.png   magnet angle vs alpha_max for N in {2,3,5,8,10,15} (eq 1)
  n_study.csv, n_study.png     torque and stiffness vs deflection for N in {3,5,8,10,15},
                               30x2.6x12 mm box, beta_max = 10 deg, R2 = 60 mm
                               (columns N,alpha_rad,tau_Nm,k_Nm_per_rad)
  table_box.csv, table_box.png R2 in 50..250 mm, beta = 10 deg, N = 10, h = 12 mm, b = R2/2
  table_arc.csv, table_arc.png the same with arc magnets, R1 = 24 mm
                               (columns R2_mm,magnet_volume_mm3,tau_max_Nm,k0_Nm_per_rad,
                               tau_density_Nm_per_mm3,k_density_Nm_per_rad_mm3)
  manifest.json                every file of the run with its size and SHA-256 (the folder is
                               replaced as a whole: it holds one complete run)
  summary.json                 per-N peak torque, k0, k_max, alpha_max; R2 tables
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_out_argument(parser, "results/design_space")
    parser.add_argument(
        "--no-cache", action="store_true", help="do not read or write the force-curve disk cache"
    )


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    check_output_dir(args.out, flag="--out")
    from tqdm import tqdm

    from ..element.design_space import R2_TABLE_COLUMNS, beta_max_study, n_study, r2_study

    cache = not args.no_cache
    with tqdm(total=3, desc="design space", unit="study", disable=None) as bar:
        beta = beta_max_study()
        bar.update()
        ns = n_study(use_cache=cache)
        bar.update()
        r2 = r2_study(use_cache=cache)
        bar.update()

    with output_dir(args) as out:
        cols = {"alpha_max_deg": np.degrees(beta.alpha_max)}
        for N, b in zip(beta.N, beta.beta_max, strict=True):
            cols[f"beta_max_deg_N{N}"] = np.degrees(b)
        out.write_text("beta_max.csv", csv_text(cols))
        save_figure(out, "beta_max.png", beta.plot())
        out.write_text(
            "n_study.csv",
            csv_text(
                {
                    "N": np.concatenate(
                        [np.full(m.alpha.size, N) for N, m in zip(ns.N, ns.metrics, strict=True)]
                    ),
                    "alpha_rad": np.concatenate([m.alpha for m in ns.metrics]),
                    "tau_Nm": np.concatenate([m.tau for m in ns.metrics]),
                    "k_Nm_per_rad": np.concatenate([m.k for m in ns.metrics]),
                }
            ),
        )
        save_figure(out, "n_study.png", ns.plot())
        for shape, table in (("box", r2.box), ("arc", r2.arc)):
            out.write_text(f"table_{shape}.csv", csv_text({c: table[c] for c in R2_TABLE_COLUMNS}))
            save_figure(out, f"table_{shape}.png", r2.plot(shape))
        summary = {
            "command": NAME,
            "version": __version__,
            "n_study": {
                "description": ns.description,
                "N": list(ns.N),
                "peak_torque_Nm": [m.peak_torque for m in ns.metrics],
                "k0_Nm_per_rad": [m.k0 for m in ns.metrics],
                "k_max_Nm_per_rad": [m.k_max for m in ns.metrics],
                "alpha_max_deg": [m.alpha_max_deg for m in ns.metrics],
            },
            "r2_study": r2.to_dict(),
            "guidelines": _guidelines(ns, r2),
            "runtime_s": round(time.perf_counter() - started, 4),
        }
        write_summary(out, summary)

    rows = [
        (N, m.alpha_max_deg, m.peak_torque, m.k0, m.k_max)
        for N, m in zip(ns.N, ns.metrics, strict=True)
    ]
    print(format_table(["N", "alpha_max [deg]", "peak [Nm]", "k0 [Nm/rad]", "k_max"], rows))
    rows = [
        (
            float(r),
            float(r2.box["tau_max_Nm"][j]),
            float(r2.arc["tau_max_Nm"][j]),
            float(r2.box["k0_Nm_per_rad"][j]),
            float(r2.arc["k0_Nm_per_rad"][j]),
        )
        for j, r in enumerate(r2.box["R2_mm"])
    ]
    print(format_table(["R2 [mm]", "box peak [Nm]", "arc peak", "box k0", "arc k0"], rows))
    for line in _guidelines(ns, r2):
        print(line)
    print_results_location(out)
    return 0


def _guidelines(ns, r2) -> list[str]:
    """The design guidelines of SPEC section 2, with this run's figures."""
    first, last = ns.metrics[0], ns.metrics[-1]
    box, arc = r2.box, r2.arc
    return [
        f"more segments: N {ns.N[0]} -> {ns.N[-1]} raises peak torque "
        f"{last.peak_torque / first.peak_torque:.3g}x, k0 {last.k0 / first.k0:.3g}x, k_max "
        f"{last.k_max / first.k_max:.3g}x, but alpha_max falls {first.alpha_max_deg:g} -> "
        f"{last.alpha_max_deg:g} deg; small N gives the most magnet area per volume "
        "(N in {1, 2} loads the bearings)",
        f"radius: R2 {box['R2_mm'][0]:g} -> {box['R2_mm'][-1]:g} mm raises peak torque "
        f"{box['tau_max_Nm'][-1] / box['tau_max_Nm'][0]:.3g}x (box), "
        f"{arc['tau_max_Nm'][-1] / arc['tau_max_Nm'][0]:.3g}x (arc); arc / box peak torque "
        f"{arc['tau_max_Nm'][0] / box['tau_max_Nm'][0]:.3g}x at R2 = {box['R2_mm'][0]:g} mm",
        "height: torque grows linearly with h (affine for tall magnets, tests/test_element_slice)",
    ]
