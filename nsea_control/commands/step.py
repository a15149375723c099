"""``nsea step``: step responses of the compared controllers at several torque levels."""

from __future__ import annotations

import argparse
import time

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

NAME = "step"
HELP = "step responses of the GS, low and high controllers on the non-linear actuator"
DESCRIPTION = """\
Simulate the torque steps of [experiments.step] (default 0->1, 4->5, 9->10 Nm at t = 0.05 s,
0.6 s long, from equilibrium) for each controller on the non-linear actuator (eq 7) and write
into DIR:
  manifest.json  every file of the run with its size and SHA-256 (the folder is
                 replaced as a whole: it holds one complete run)
  summary.json   results: one record per (controller, level) with controller (gs|low|high),
                 tau_from_Nm, tau_to_Nm, rise_time_s (10-90 %), settling_time_s (2 % band, from
                 the step), overshoot_pct, steady_state_error_Nm, hit_range_limit, stable,
                 nonfinite; plus t_step_s, dt_s, success, message
  step.csv       t_s and the torque of every scenario (tau_<controller>_<from>_<to>_Nm)
  step.png       step responses per torque region
A failed scenario is reported in its row, not as an error: status "range limit" (magnets
touched), "diverged" (NaN/inf), "current limit" (saturated, not settled), "not settled", or
"unstable" (the loop linearised at the level is unstable).
--compare-discrete runs two controllers instead, both at [controller] rate_hz: gs, the
continuous LQR schedule sampled with zero-order hold, and gs_d, the sampled-data LQR schedule
designed at that rate ([controller] design; lqrd when it is "continuous"); summary.json then
has compare_discrete (rate_hz, schedule, what each controller is).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out="results/step")
    add_compare_discrete_argument(parser)


def run(args: argparse.Namespace) -> int:
    from ..experiments import discrete_comparison, step_study

    started = time.perf_counter()
    config = config_from_args(args)
    compile_simulator_ahead(config)
    compared = discrete_comparison(config) if args.compare_discrete else None
    study = step_study(config, controllers=compared)
    data = study.to_dict()
    sim = study.simulation
    columns = {"t_s": sim.t[0]}
    for j, name in enumerate(study.controller):
        key = f"tau_{name}_{study.tau_from[j]:g}_{study.tau_to[j]:g}_Nm"
        columns[key] = sim.tau[j]
        if "tau_sensed" in sim.records:  # the sensors are on: what the controller read
            columns[key.replace("tau_", "tau_sensed_", 1)] = sim.records["tau_sensed"][j]
    with output_dir(args) as out:
        out.write_text("step.csv", csv_text(columns))
        save_figure(out, "step.png", study.plot())
        summary = summary_header(config, NAME, started)
        summary.update({k: v for k, v in data.items() if k != "config"})
        if compared is not None:
            summary["compare_discrete"] = compare_discrete_summary(config)
        write_summary(out, summary)
    rows = [
        (
            r["controller"],
            f"{r['tau_from_Nm']:g} -> {r['tau_to_Nm']:g}",
            1e3 * r["rise_time_s"],
            1e3 * r["settling_time_s"],
            r["overshoot_pct"],
            r["steady_state_error_Nm"],
            r["status"],
        )
        for r in data["results"]
    ]
    headers = ["controller", "step [Nm]", "rise [ms]", "settle [ms]", "overshoot [%]",
               "ss error [Nm]", "status"]  # fmt: skip
    print(format_table(headers, rows))
    print_model_line(config)
    print_results_location(out)
    return 0
