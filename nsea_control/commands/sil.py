"""``nsea sil``: the default studies with the generated C controller in the loop."""

from __future__ import annotations

import argparse
import time

from ._common import add_config_arguments

NAME = "sil"
HELP = "software in the loop: the studies with the generated C controller against Python"
DESCRIPTION = """\
Generate the C controller of every controller of the default studies (as nsea codegen does),
build each with the system compiler, and run the step, Bode and transparency studies twice on
the non-linear actuator: with the C code called by the simulator at every sample, and with the
Python controller it was generated from (both at [controller] rate_hz). Writes into DIR:
  summary.json   passed, worst_Nm (largest torque difference C vs Python over every study:
                 trajectories for the steps, fundamentals for the sines) with worst_study,
                 worst_name, worst_where, tolerance_Nm (1e-9 Nm in double; 1e-3 of the
                 smallest step in float), table_error_Nm (the controllers' spring table
                 against the profile), python_s / c_s per study, time_ratio, controllers
                 (what was generated) and results (one record per study and controller/plant)
  sil.csv        the records as a table
  sil.png        step responses with both controllers and |tau_C - tau_Python| over time
A scenario that fails (diverges, leaves the spring's range) in both runs is not compared; a
status that differs between them fails the comparison. Without a C compiler the command says
so and exits 0 having written nothing (skipped). Exit status: 0 passed, 1 the C controller
differs from Python beyond the tolerance, 2 user error.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..codegen.names import REALS

    add_config_arguments(parser, default_out="results/sil")
    parser.add_argument(
        "--real",
        choices=REALS,
        default="double",
        help="floating-point type of the generated code (default: double)",
    )
    parser.add_argument(
        "--only",
        default="step,bode,transparency",
        metavar="STUDY,...",
        help="studies to compare (default: step,bode,transparency)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def run(args: argparse.Namespace) -> int:
    import sys

    from .._io import csv_text
    from ..codegen import CompilerMissing
    from ..codegen.compiler import compiler_path
    from ..studies.sil import sil_study
    from ._common import (
        config_from_args,
        format_table,
        output_dir,
        print_results_location,
        save_figure,
        summary_header,
        write_summary,
    )

    started = time.perf_counter()
    config = config_from_args(args)
    try:
        compiler_path()
    except CompilerMissing as exc:
        print(f"nsea sil: skipped: {exc}", file=sys.stderr)
        return 0
    studies = [s.strip() for s in args.only.split(",") if s.strip()]
    study = sil_study(config, real=args.real, studies=studies, progress=not args.no_progress)
    data = study.to_dict()
    recs = data["results"]
    with output_dir(args) as out:
        out.write_text("sil.csv", csv_text({k: [r[k] for r in recs] for k in recs[0]}))
        save_figure(out, "sil.png", study.plot())
        summary = summary_header(config, NAME, started)
        summary.update(data)
        write_summary(out, summary)
    rows = [(r["study"], r["name"], r["worst_Nm"], r["tolerance_Nm"], r["where"],
             "ok" if r["passed"] else "FAILED") for r in recs]  # fmt: skip
    print(format_table(["study", "controller/plant", "worst [Nm]", "tolerance [Nm]", "where",
                        "verdict"], rows))  # fmt: skip
    w = study.worst
    print(
        f"C ({args.real}) vs Python: {'passed' if study.passed else 'FAILED'}; worst "
        f"{w.worst_Nm:.3g} Nm ({w.study}, {w.name}, {w.where}); spring table error "
        f"{study.table_error_Nm:.3g} Nm; time C/Python {data['time_ratio']:.2f}x"
    )
    print_results_location(out)
    return 0 if study.passed else 1
