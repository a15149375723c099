"""``nsea transparency``: torque error under imposed output motion."""

from __future__ import annotations

import argparse
import time

import numpy as np

from .._io import csv_text
from ._common import (
    add_config_arguments,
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

NAME = "transparency"
HELP = "transparency: torque error amplitude vs frequency of an imposed output velocity"
DESCRIPTION = """\
Hold the constant torque references of [experiments.transparency] (default 0 and 9 Nm) while the
output is moved with a sinusoidal velocity (default 0.5 rad/s, 25 log-spaced frequencies over
0.5-30 Hz), for the non-linear actuator with the gain-scheduled controller and linear SEAs with
k = k_low and k = k_high, and write into DIR:
  manifest.json      every file of the run with its size and SHA-256 (the folder is
                     replaced as a whole: it holds one complete run)
  summary.json       results: one record per (plant, tau_ref) with plant, tau_ref_Nm, freq_hz
                     (list), error_amp_Nm (list: fundamental amplitude of tau - tau_ref),
                     linearised_error_amp_Nm (list), stable, hit_range_limit, nonfinite
  transparency.csv   plant,tau_ref_Nm,freq_hz,error_amp_Nm,linearised_error_amp_Nm
  transparency.png   torque error amplitude over frequency
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out="results/transparency")


def run(args: argparse.Namespace) -> int:
    from ..experiments import transparency_study

    started = time.perf_counter()
    config = config_from_args(args)
    compile_simulator_ahead(config)
    study = transparency_study(config)
    data = study.to_dict()
    n_p, n_r, n_f = study.error.shape
    columns = {
        "plant": np.repeat(np.array(study.plants), n_r * n_f),
        "tau_ref_Nm": np.tile(np.repeat(study.tau_refs, n_f), n_p),
        "freq_hz": np.tile(study.freqs_hz, n_p * n_r),
        "error_amp_Nm": study.error_amp.ravel(),
        "linearised_error_amp_Nm": np.abs(study.linearised_error).ravel(),
    }
    with output_dir(args) as out:
        out.write_text("transparency.csv", csv_text(columns))
        save_figure(out, "transparency.png", study.plot())
        summary = summary_header(config, NAME, started)
        summary.update({k: v for k, v in data.items() if k != "config"})
        write_summary(out, summary)
    rows = []
    for r in data["results"]:
        amp = np.asarray(r["error_amp_Nm"])
        k = int(np.argmax(amp))
        rows.append(
            (
                r["plant"],
                r["tau_ref_Nm"],
                float(amp[0]),
                float(amp[k]),
                float(r["freq_hz"][k]),
                r["status"],
            )
        )
    headers = ["plant", "tau_ref [Nm]", "error at f_min [Nm]", "peak error [Nm]",
               "at [Hz]", "status"]  # fmt: skip
    print(format_table(headers, rows))
    print_model_line(config)
    print_results_location(out)
    return 0
