"""``nsea design``: search a magnet catalogue for the designs that meet a set of requirements."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .._io import check_output_dir
from ..exceptions import ConfigError
from ._common import (
    add_out_argument,
    format_table,
    output_dir,
    print_results_location,
    save_figure,
    summary_header,
    write_summary,
)

NAME = "design"
HELP = "design search: the catalogue magnets, N, R1/R2 and alpha_max that meet [requirements]"
DESCRIPTION = """\
Search a catalogue of off-the-shelf block magnets (default: the shipped
configs/magnet_catalog.csv, typical stock sizes, dimensions only) for the magnet springs that
meet the [requirements] of REQUIREMENTS: a config (every section as for the other commands:
actuator, LQR, extensions) plus [requirements] and optionally [search] (`nsea config --fields`
lists both). Every key of [requirements] is optional, but one must be stated:
  torque_range_Nm, min_base_stiffness_Nm_per_rad, min_deflection_deg, max_R2_mm, h_mm,
  max_h_mm, max_magnet_volume_mm3, min_bandwidth_hz (at bandwidth_preloads_Nm),
  max_transparency_error_Nm (at transparency_preload_Nm, _frequency_hz, _velocity_rad_s);
  volume_weight ranks magnet volume against the requirement margins.
The design space ([search]): each catalogue size with either face side radial (b) and the other
axial (h), the thickness along the magnetisation as a, in each grade offered; N_values;
alpha_max_deg_values; R2 on a grid of R2_step_mm from the smallest radius where the magnets
fit (eq 3), R2_steps radii; force_scale on the physics pair force.
Stages: the slice model of every candidate (eqs 4-6, vectorised) prunes by the static
requirements; the survivors get the LQR gains at the stiffness of each preload (closed form)
and the linearised loop (bandwidth, transparency; closed form of eq 8 for the paper's plant,
python-control otherwise); the feasible ones are ranked and their Pareto front (least magnet
volume, widest bandwidth at the highest preload, least transparency error) computed; the --top
designs are written as configs that every other command accepts, and checked with their own
element model and the non-linear studies (step responses, stepped-sine bandwidth at the
preloads, transparency).
Requirements that no design meets are a result, not an input error: the run writes the closest
designs (least summed relative shortfall) with the requirement each misses and by how much,
prints "no design meets the requirements ..." and exits 0. Exit 2 only for input errors (a typo
in a key, a value out of range, a bad catalogue row: one line naming the field and the range).
Writes into DIR:
  manifest.json   every file of the run with its size and SHA-256
  summary.json    success, message, catalog, catalog_sizes, n_candidates, n_geometries,
                  n_element_pass (static requirements met), n_loop_evaluated, n_feasible,
                  n_pareto, n_pass_<requirement>, requirements, bandwidth_preloads_Nm,
                  loop_engine, force_scale, time_element_s, time_loop_s, time_check_s,
                  time_total_s; best_<key> of the first design; designs (feasible) or closest
                  (none feasible): rank, id (row of designs.csv), size, grade, a_mm, b_mm, h_mm,
                  N, alpha_max_deg, beta_deg, R1_mm, R2_mm, peak_torque_Nm, k0_Nm_per_rad,
                  k_max_Nm_per_rad, magnet_volume_total_mm3, magnet_mass_kg,
                  bandwidth_min_hz, transparency_error_Nm, min_margin, mean_margin, score,
                  misses (requirement, value, required, unit, shortfall, shortfall_pct, text),
                  config (file), and the checks config_peak_torque_Nm, config_k0_Nm_per_rad,
                  config_k_max_Nm_per_rad, model_rel_diff, step (gs records),
                  bandwidth_nonlinear_hz (per preload), transparency_error_nonlinear_Nm,
                  check_meets_bandwidth, check_meets_transparency, check_error (a study
                  that refused the design)
  designs.csv     every candidate: geometry, grade, element metrics (peak_torque_Nm,
                  k0_Nm_per_rad, k_max_Nm_per_rad, magnet volume and mass), stiffness and
                  small-signal bandwidth at each preload, transparency_error_Nm, margin_<req>
                  (relative) and pass_<req> (1 pass, 0 fail, -1 not evaluated: pruned),
                  feasible, rank (0: not ranked), pareto, score, shortfall
  pareto.csv      the Pareto front of the feasible designs, least magnet volume first
  pareto.png      magnet volume vs bandwidth (colour: transparency error) and k0 vs peak torque
  design_<r>.toml the --top ranked designs (closest_<r>.toml when none is feasible)
"""


def _shipped_names() -> list[str]:
    """Names of the shipped requirements files (without importing the search: ``--help``)."""
    import importlib.resources

    root = importlib.resources.files("nsea_control.configs") / "requirements"
    return sorted(Path(str(p)).stem for p in root.iterdir() if str(p).endswith(".toml"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "requirements",
        nargs="?",
        default="prototype",
        metavar="REQUIREMENTS",
        help="requirements file (.toml: a config plus [requirements]) or shipped requirements: "
        + ", ".join(_shipped_names())
        + " (default: prototype, the paper's)",
    )
    parser.add_argument("--catalog", type=Path, default=None, metavar="CSV",
                        help="magnet catalogue, header length_mm,width_mm,thickness_mm,grades "
                        "(default: the shipped configs/magnet_catalog.csv)")  # fmt: skip
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a field, validated like the file (repeatable), e.g. "
        "--set requirements.max_R2_mm=50",
    )
    add_out_argument(parser, "results/design")
    parser.add_argument("--top", type=int, default=3, metavar="K",
                        help="designs written as configs and checked (default 3)")  # fmt: skip
    parser.add_argument("--no-check", dest="check", action="store_false",
                        help="skip the non-linear studies of the top designs")  # fmt: skip
    parser.add_argument("--no-cache", action="store_true",
                        help="do not read or write the force-curve disk cache")  # fmt: skip
    parser.add_argument("--no-progress", dest="progress", action="store_false",
                        help="no progress bars")  # fmt: skip


def _csv(columns) -> str:
    """``_io.csv_text``'s format (full-precision floats), written column-wise: tens of
    thousands of candidate rows in a second."""
    import csv
    import io

    import numpy as np

    names = list(columns)
    cells = []
    for name in names:
        values = np.asarray(columns[name])
        if values.dtype.kind == "f":
            cells.append(list(map(repr, values.tolist())))
        else:
            cells.append(list(map(str, values.tolist())))
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(names)
    writer.writerows(zip(*cells, strict=True))
    return buf.getvalue()


def _cell(v, scale=1.0, fmt="{:.4g}") -> str:
    try:
        x = float(v) * scale
    except (TypeError, ValueError):
        return str(v)
    return fmt.format(x) if x == x else "-"


def _check_text(check: dict, preloads) -> str:
    """One line of a design's checks: its config's element model and the non-linear studies."""
    parts = [f"its config's element within {check['model_rel_diff']:.1g} of the search"]
    if "step" in check:
        status = sorted({r["status"] for r in check["step"]})
        parts.append(f"steps {', '.join(status)}")
    bw = check.get("bandwidth_nonlinear_hz", {})
    if bw:
        parts.append("non-linear bandwidth " + ", ".join(f"{v:.3g} Hz at {p} Nm"
                                                         for p, v in bw.items()))  # fmt: skip
    if "transparency_error_nonlinear_Nm" in check:
        parts.append(
            f"non-linear transparency error {check['transparency_error_nonlinear_Nm']:.3g} Nm"
        )
    for key, what in (("check_meets_bandwidth", "bandwidth"),
                      ("check_meets_transparency", "transparency")):  # fmt: skip
        if key in check:
            parts.append(f"{what} {'met' if check[key] else 'NOT met'} non-linearly")
    if "check_error" in check:
        parts.append(f"refused: {check['check_error']}")
    return "; ".join(parts)


def run(args: argparse.Namespace) -> int:
    from ..config import load_config
    from ..studies.design_search import design_search, load_requirements, read_catalog

    started = time.perf_counter()
    if args.top < 1:
        raise ConfigError(str(args.top), "is not a positive number of designs", ">= 1", "--top")
    config = load_requirements(args.requirements, overrides=args.overrides)
    check_output_dir(args.out, flag="--out")
    catalog = read_catalog(args.catalog)
    study = design_search(config, catalog, top=args.top, check=args.check,
                          progress=args.progress, use_cache=not args.no_cache)  # fmt: skip
    prefix = "design" if study.success else "closest"
    preloads = study.requirements.preloads
    with output_dir(args) as out:
        out.write_text("designs.csv", _csv(study.table_columns()))
        out.write_text("pareto.csv", _csv(study.pareto_columns()))
        save_figure(out, "pareto.png", study.plot())
        files = []
        for d in study.designs:
            name = f"{prefix}_{d.rank}.toml"
            out.write_text(name, d.toml)
            load_config(out.path_for(name))  # every written design reads back as a config
            files.append(name)
        summary = summary_header(config, NAME, started)
        summary.update(study.summary())
        for entry, name in zip(summary.get("designs", summary.get("closest", [])), files,
                               strict=True):  # fmt: skip
            entry["config"] = name
        if files:
            summary["best_config"] = files[0]
        summary["runtime_s"] = round(time.perf_counter() - started, 4)
        write_summary(out, summary)

    headers = ["#", "magnet a x b x h [mm]", "grade", "N", "alpha_max [deg]", "R2 [mm]",
               "peak [Nm]", "k0 [Nm/rad]", *(f"bw@{p:g}Nm [Hz]" for p in preloads),
               "transp. [Nm]", "magnets [cm^3]"]  # fmt: skip
    if not study.success:
        headers.append("misses")
    rows = []
    for d in study.designs:
        r = d.row
        tags = [f"bandwidth_at_{f'{p:g}'.replace('-', 'm').replace('.', 'p')}Nm_hz"
                for p in preloads]  # fmt: skip
        row = [d.rank, f"{r['a_mm']:g} x {r['b_mm']:g} x {r['h_mm']:g}", r["grade"], r["N"],
               _cell(r["alpha_max_deg"]), _cell(r["R2_mm"]), _cell(r["peak_torque_Nm"]),
               _cell(r["k0_Nm_per_rad"]), *(_cell(r.get(t)) for t in tags),
               _cell(r["transparency_error_Nm"]),
               _cell(r["magnet_volume_total_mm3"], 1e-3)]  # fmt: skip
        if not study.success:
            row.append("; ".join(f"{m['requirement']} by {_cell(m['shortfall'])} {m['unit']}"
                                 for m in d.misses))  # fmt: skip
        rows.append(row)
    print(format_table(headers, rows))
    if study.success:
        print(study.headline())
    else:
        stated = ", ".join(study.requirements.stated)
        print(
            f"no design meets the requirements ({stated}) in the {study.n_candidates} "
            f"candidates of {catalog.source}; the closest are listed with what they miss"
        )
        for d in study.designs:
            print(f"  closest {d.rank}: " + "; ".join(m["text"] for m in d.misses))
    for d in study.designs:
        if d.check:
            print(f"  check {prefix} {d.rank}: " + _check_text(d.check, preloads))
    t = study.timings
    print(f"{study.n_candidates} candidates ({len(catalog)} catalogue sizes): "
          f"{int(study.columns['stage_element_pass'].sum())} pass the static requirements, "
          f"{study.n_feasible} meet all, {study.pareto.size} on the Pareto front; element "
          f"{t['element_s']:.1f} s, loop {t['loop_s']:.1f} s, checks {t['check_s']:.1f} s "
          f"({study.loop_engine})")  # fmt: skip
    print_results_location(out)
    return 0
