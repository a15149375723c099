"""``nsea codegen``: the C99 controller a firmware runs, with its golden test vectors."""

from __future__ import annotations

import argparse
import time

NAME = "codegen"
MAX_TABLE_POINTS = 65536
"""Most nodes of a generated controller's spring table (const arrays in the target's flash)."""
HELP = "generate the C99 torque controller (nsea_controller.h/.c) with golden test vectors"
DESCRIPTION = """\
Write the controller of CONFIG as self-contained C99, sampled at [controller] rate_hz (a
continuous config's law is sampled there), into DIR:
  nsea_controller.h         state struct, inputs struct, nsea_init, nsea_step (one sample: the
                            current command [A] for tau_ref [Nm] and the sensed deflection,
                            its rate and the motor speed), nsea_torque_estimate, and
                            nsea_deflection(motor_counts, output_counts) when [sensors] gives
                            both encoders
  nsea_controller.c         the law: torque and stiffness from the deflection through the
                            spring as a cubic Hermite table, the torque-rate estimate, the
                            gain laws, PID integrator / DOB filter, the current limit; no heap,
                            no globals but const tables, no library call with the lut law
  nsea_vectors.csv, .h      inputs and expected commands of nsea_step over four sequences
                            (step, sweep, limit, noise), computed by the Python controller
  test_nsea_controller.c    replays the vectors: cc -std=c99 test_nsea_controller.c
                            nsea_controller.c -lm && ./a.out (exit 0: every command within
                            the stated tolerance)
  summary.json              what was generated (law, gain forms, table sizes, library calls,
                            the spring table's error against the profile, the compile check)
The files are compiled here with the system compiler under -std=c99 -Wall -Wextra -Werror
-pedantic (and clang when present) and the vectors are run; a compiler error is shown in full.
--no-compile skips that (no compiler needed).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..codegen.names import CODEGEN_CONTROLLERS, REALS
    from ._common import add_config_arguments

    add_config_arguments(parser, default_out="results/codegen")
    parser.add_argument("--controller", default="gs", choices=CODEGEN_CONTROLLERS,
                        help="controller to generate (default: gs; gs_d: the sampled-data design; "
                        "dob: disturbance observer around gs)")  # fmt: skip
    parser.add_argument("--law", choices=("exact", "fit", "lut"), default=None,
                        help="N2(k) law of gs / gs_d (default: [controller] schedule; lut: no "
                        "library call in nsea_step)")  # fmt: skip
    parser.add_argument("--real", choices=REALS, default="double",
                        help="floating-point type (default: double; float for an FPU without "
                        "double, e.g. a Cortex-M4F)")  # fmt: skip
    parser.add_argument(
        "--table-points",
        type=int,
        default=257,
        metavar="N",
        help=f"nodes of the spring table of a closed-form profile, 2 to {MAX_TABLE_POINTS} "
        "(default: 257)",
    )
    parser.add_argument(
        "--no-compile",
        action="store_true",
        help="write the files without compiling and running the vector check",
    )


def run(args: argparse.Namespace) -> int:
    from ..codegen import (
        c_controller,
        compilers,
        config_encoders,
        deployable_controller,
        golden_vectors,
        table_error,
        target_controller,
    )
    from ..codegen.check import check_generated
    from ..codegen.vectors import vectors_csv, vectors_header, vectors_test_program
    from ..exceptions import ConfigError
    from ._common import (
        config_from_args,
        output_dir,
        print_results_location,
        summary_header,
        write_summary,
    )

    started = time.perf_counter()
    config = config_from_args(args)
    if not 2 <= args.table_points <= MAX_TABLE_POINTS:
        raise ConfigError("--table-points", f"{args.table_points} is out of range",
                          f"integer 2 to {MAX_TABLE_POINTS}")  # fmt: skip
    c = config.controller
    ctrl = target_controller(config, args.controller, law=args.law)
    twin = deployable_controller(ctrl, rate_hz=c.rate_hz,
                                 derivative_filter_hz=c.derivative_filter_hz,
                                 table_points=args.table_points)  # fmt: skip
    generated = c_controller(twin, real=args.real, encoders=config_encoders(config),
                             origin=config.source)  # fmt: skip
    vectors = golden_vectors(twin, generated, gear_ratio=config.actuator.n)
    files = {
        "nsea_controller.h": generated.header,
        "nsea_controller.c": generated.source,
        "nsea_vectors.h": vectors_header(vectors),
        "nsea_vectors.csv": vectors_csv(vectors),
        "test_nsea_controller.c": vectors_test_program(),
    }
    checks = [] if args.no_compile else check_generated(files, libm=True)
    err = table_error(ctrl.profile, twin.profile)
    with output_dir(args) as out:
        for name, text in files.items():
            out.write_text(name, text)
        summary = summary_header(config, NAME, started)
        summary.update({
            "controller": args.controller, **generated.info,
            "spring_table_error_Nm": err.tau_Nm, "spring_table_k_rel_error": err.k_rel,
            "vectors": int(vectors.sample.size), "vector_tolerance_A": vectors.tolerance_A,
            "compile_checks": [ch.to_dict() for ch in checks],
            "compilers_found": sorted(compilers()),
        })  # fmt: skip
        write_summary(out, summary)
    rows = [(k, v) for k, v in (
        ("controller", f"{args.controller} ({generated.info['law']}, {c.rate_hz:g} Hz, "
                       f"{args.real})"),
        ("gain laws", ", ".join(f"{k}: {v}" for k, v in generated.info["gain_forms"].items())
         or "PID gains"),
        ("spring table", f"{generated.info['spring_table_nodes']} nodes, worst torque error "
                         f"{err.tau_Nm:.3g} Nm"),
        ("const tables", f"{generated.table_bytes} bytes"),
        ("library calls", ", ".join(generated.libm) or "none"),
    )]  # fmt: skip
    rows += [(f"check: {ch.compiler}", ch.text) for ch in checks]
    if not checks:
        rows.append(("check", "skipped (--no-compile)"))
    width = max(len(k) for k, _ in rows)
    print("\n".join(f"{k:>{width}}  {v}" for k, v in rows))
    print_results_location(out)
    return 0
