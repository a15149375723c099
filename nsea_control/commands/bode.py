"""``nsea bode``: torque-tracking frequency response and -3 dB bandwidth."""

from __future__ import annotations

import argparse
import time

import numpy as np

from .._io import csv_text
from ._common import (
    add_compare_discrete_argument,
    add_config_arguments,
    compare_discrete_summary,
    compile_simulator_ahead,
    config_from_args,
    format_table,
    output_dir,
    print_model_line,
    print_results_location,
    save_figure,
    summary_header,
    write_summary,
)

NAME = "bode"
HELP = "stepped-sine torque tracking: Bode plot and -3 dB bandwidth of the three plants"
DESCRIPTION = """\
Simulate the stepped-sine torque reference of [experiments.tracking] (default offsets 0 and 9 Nm,
1 Nm amplitude, 30 log-spaced frequencies over 0.5-60 Hz) on the non-linear actuator with the
gain-scheduled controller and on linear SEAs with k = k_low and k = k_high (own LQR each), read
the fundamental of the steady-state torque, and write into DIR:
  manifest.json  every file of the run with its size and SHA-256 (the folder is
                 replaced as a whole: it holds one complete run)
  summary.json   results: one record per (plant, offset) with plant (nonlinear|linear_k30|
                 linear_k300), offset_Nm, bandwidth_hz (-3 dB below the lowest-frequency gain,
                 refined between grid points), linearised_bandwidth_hz (python-control
                 bandwidth of the closed loop linearised at the offset), stable (no
                 frequency diverged; else bandwidth_hz is null), hit_range_limit, nonfinite
  bode.csv       plant,offset_Nm,freq_hz,gain_db,phase_deg,linearised_gain_db,linearised_phase_deg
  bode.png       Bode magnitude and phase
--compare-discrete runs the non-linear plant with two controllers instead, both at
[controller] rate_hz (plants nonlinear_gs and nonlinear_gs_d, no linear SEAs): gs, the
continuous LQR schedule sampled with zero-order hold, and gs_d, the sampled-data LQR schedule
designed at that rate ([controller] design; lqrd when it is "continuous"). The linearised
columns are then those of each controller's continuous law (the sampling is not in them);
summary.json has compare_discrete (rate_hz, schedule, what each controller is).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out="results/bode")
    add_compare_discrete_argument(parser)


def run(args: argparse.Namespace) -> int:
    from ..experiments import discrete_comparison, tracking_study

    started = time.perf_counter()
    config = config_from_args(args)
    compile_simulator_ahead(config)
    compared = discrete_comparison(config) if args.compare_discrete else None
    study = tracking_study(config, controllers=compared)
    data = study.to_dict()
    n_p, n_o, n_f = study.response.shape
    lin = study.linearised_response
    lin_phase = np.degrees(np.unwrap(np.angle(lin), axis=-1))
    columns = {
        "plant": np.repeat(np.array(study.plants), n_o * n_f),
        "offset_Nm": np.tile(np.repeat(study.offsets, n_f), n_p),
        "freq_hz": np.tile(study.freqs_hz, n_p * n_o),
        "gain_db": 20 * np.log10(study.gain).ravel(),
        "phase_deg": study.phase_deg.ravel(),
        "linearised_gain_db": 20 * np.log10(np.abs(lin)).ravel(),
        "linearised_phase_deg": lin_phase.ravel(),
    }
    with output_dir(args) as out:
        out.write_text("bode.csv", csv_text(columns))
        save_figure(out, "bode.png", study.plot())
        summary = summary_header(config, NAME, started)
        summary.update({k: v for k, v in data.items() if k not in ("config", "gain", "phase_deg")})
        if compared is not None:
            summary["compare_discrete"] = compare_discrete_summary(config)
        write_summary(out, summary)
    rows = [
        (
            r["plant"],
            r["offset_Nm"],
            r["bandwidth_hz"],
            r["linearised_bandwidth_hz"],
            r["status"],
        )
        for r in data["results"]
    ]
    print(format_table(["plant", "offset [Nm]", "BW [Hz]", "linearised BW [Hz]", "status"], rows))
    print_model_line(config)
    print_results_location(out)
    return 0
