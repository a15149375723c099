"""``nsea analyze``: a measured log through the studies' protocol, and the model beside it."""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from ._common import add_out_argument, format_table, print_results_location

NAME = "analyze"
HELP = "a measured log: find its tests, compute the studies' metrics, compare with the model"
DESCRIPTION = """\
Read LOG (CSV with a header: t_s, tau_ref_Nm, tau_Nm at least; q_rad, current_A, alpha_rad
optional; SI units), put it on a uniform grid (irregular times and a few missing rows are
interpolated, and the summary says so), find what it holds and compute, under the studies'
record keys:
  steps           (tau_ref between holds) rise_time_s (10-90 %), settling_time_s (2 %, from
                  the step), overshoot_pct, steady_state_error_Nm (mean of the hold's last
                  20 %; steady_state_error_se_Nm its standard error), per step
  stepped sines   (segments of one frequency, >= 2 periods) the fundamental of tau over that
                  of tau_ref on the last third of each segment's periods; bandwidth_hz (-3 dB
                  below the lowest-frequency gain) per offset
  a chirp         (a frequency sweep) the H1 estimate P_xy/P_xx with its coherence in
                  log-spaced bands, those below --min-coherence dropped; bandwidth_hz
  imposed motion  (q_rad moving under a constant tau_ref) error_amp_Nm, the fundamental of
                  tau - tau_ref, per motion frequency (the transparency study's error)
With --config, the same tests are simulated on the config's actuator and --controller (the
log's tau_ref as the reference; imposed motion as a sinusoidal velocity of the log's frequency
and amplitude: the simulator has no table motion) and measured the same way: model vs
measurement side by side. Writes into DIR:
  manifest.json     every file of the run with its size and SHA-256
  summary.json      log, n_samples, duration_s, dt_s, resampled, resampling (what was done),
                    n_gaps, n_missing, columns, tests (kind, t_start_s, t_end_s, ...),
                    detected, step / bode / transparency: {"results": [records]} (each
                    record with source "measured" or "model"), comparison (test, key,
                    measured, model, difference), controller, notes, success and
                    message (the measured tests whose status is not "ok": a step that did
                    not settle, a response that never fell 3 dB)
  tests.csv         one row per test found: kind, window, description
  steps.csv         step records (measured, and model with --config)
  bode.csv          source,method,offset_Nm,amplitude_Nm,freq_hz,gain_db,phase_deg,coherence
  transparency.csv  source,tau_ref_Nm,freq_hz,velocity_amp_rad_s,error_amp_Nm
  comparison.csv    test,kind,key,measured,model,difference (with --config)
  log.png           the measured response, tests shaded; bode.png (with the coherence),
                    transparency.png, overlay.png (measurement and model, with --config)
A log that cannot be read (missing column, non-monotonic time, NaN, units that do not fit:
t in ms, torques in Nmm) or holds no test is refused with one line naming its line or column.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", metavar="LOG", help="the log, a CSV file")
    parser.add_argument("--config", default=None, metavar="CONFIG",
                        help="simulate the log's tests on this config (.toml or shipped name) "
                        "and compare")  # fmt: skip
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="SECTION.KEY=VALUE",
                        help="override a field of --config (repeatable)")  # fmt: skip
    parser.add_argument("--controller", default="gs", choices=("gs", "low", "high"),
                        help="the config's controller to simulate (default: gs)")  # fmt: skip
    parser.add_argument(
        "--min-coherence",
        type=float,
        default=0.8,
        metavar="C",
        help="drop a chirp's bands below this coherence (default: 0.8)",
    )
    add_out_argument(parser, "results/analyze")


def _config(args):
    from ..exceptions import ConfigError

    if args.config is None:
        if args.overrides:
            raise ConfigError(args.overrides[0], "needs --config", "--config CONFIG --set ...",
                              "--set")  # fmt: skip
        return None
    from ..config import load_config  # only then: the config modules take 0.1 s to import

    return load_config(args.config, overrides=args.overrides)


def _columns(records, keys):
    return {k: [r[k] for r in records] for k in keys}


def _write_tables(out, result, data) -> None:
    import numpy as np

    from .._io import csv_text

    t = result.log.t
    tests = result.detection.tests
    out.write_text("tests.csv", csv_text({
        "test": list(range(len(tests))),
        "kind": [x.kind for x in tests],
        "t_start_s": [float(t[x.i_start]) for x in tests],
        "t_end_s": [float(t[x.i_end - 1]) for x in tests],
        "description": [x.describe() for x in tests],
    }))  # fmt: skip
    steps = data["step"]["results"]
    if steps:
        keys = ["source", "t_step_s", "tau_from_Nm", "tau_to_Nm", "rise_time_s",
                "settling_time_s", "overshoot_pct", "steady_state_error_Nm",
                "steady_state_error_se_Nm", "noise_Nm", "status"]  # fmt: skip
        out.write_text("steps.csv", csv_text(_columns(steps, keys)))
    bode = data["bode"]["results"]
    if bode:
        cols = {k: [] for k in ("source", "method", "offset_Nm", "amplitude_Nm", "freq_hz",
                                "gain_db", "phase_deg", "coherence")}  # fmt: skip
        for r in bode:
            n = len(r["freq_hz"])
            for k in ("source", "method", "offset_Nm", "amplitude_Nm"):
                cols[k] += [r[k]] * n
            for k in ("freq_hz", "gain_db", "phase_deg"):
                cols[k] += list(r[k])
            cols["coherence"] += list(r["coherence"]) if r["coherence"] is not None else [
                float("nan")] * n  # fmt: skip
        out.write_text("bode.csv", csv_text({k: np.asarray(v) for k, v in cols.items()}))
    transparency = data["transparency"]["results"]
    if transparency:
        cols = {k: [] for k in ("source", "tau_ref_Nm", "freq_hz", "velocity_amp_rad_s",
                                "error_amp_Nm")}  # fmt: skip
        for r in transparency:
            n = len(r["freq_hz"])
            cols["source"] += [r["source"]] * n
            cols["tau_ref_Nm"] += [r["tau_ref_Nm"]] * n
            for k in ("freq_hz", "velocity_amp_rad_s", "error_amp_Nm"):
                cols[k] += list(r[k])
        out.write_text("transparency.csv", csv_text({k: np.asarray(v) for k, v in cols.items()}))
    rows = data["comparison"]
    if rows:
        keys = ["test", "kind", "key", "measured", "model", "difference"]
        out.write_text("comparison.csv", csv_text(_columns(rows, keys)))


LOG_FIGURE = ("plot_log_response", "log.png")
"""The figure of the log with its tests marked: drawn as soon as the tests are found."""


def _figure_jobs(out, result) -> list[tuple[str, Path]]:
    """The figures of the measured tests (and the model's overlay): (function of
    :mod:`nsea_control.plotting`, staged PNG path); :data:`LOG_FIGURE` is not among them."""
    names = []
    if result.measured.bode:
        names.append(("plot_log_bode", "bode.png"))
    if result.measured.transparency:
        names.append(("plot_log_transparency", "transparency.png"))
    if result.model is not None:
        names.append(("plot_log_overlay", "overlay.png"))
    return [(function, out.path_for(name)) for function, name in names]


_NO_RUNTIME = '"runtime_s": null'
"""``runtime_s`` in the summary's text until the run's time is known."""


def _summary_text(out, summary) -> str:
    """``summary.json`` of the run (as :func:`._common.write_summary` writes it) but for its
    ``runtime_s``, left as :data:`_NO_RUNTIME` to fill in once the figures are drawn: the text of
    a summary of 950 tests takes a fifth of a second to write, time the figures take anyway.
    The header's ``runtime_s`` comes before every record, so it is the first occurrence (a
    string value cannot hold it: its quotes would be escaped)."""
    from .._io import json_text

    summary["runtime_s"] = None
    summary["files"] = [*out.written, "summary.json"]
    return json_text(summary)


_MAX_ROWS = 20
"""Rows printed per table (the CSV files hold every one)."""


def _print(headers, rows, csv_name: str) -> None:
    print(format_table(headers, rows[:_MAX_ROWS]))
    if len(rows) > _MAX_ROWS:
        print(f"... {len(rows) - _MAX_ROWS} more rows in {csv_name}")


def _print_tables(result, recs) -> None:
    def ms(v):
        return 1e3 * v if math.isfinite(v) else float("nan")

    print(result.log.resampling.text)
    print(f"found {len(result.detection.tests)} tests: {', '.join(result.detection.kinds)}")
    steps = recs["step"]["results"]
    if steps:
        rows = [(r["source"], f"{r['tau_from_Nm']:g} -> {r['tau_to_Nm']:g}", r["t_step_s"],
                 ms(r["rise_time_s"]), ms(r["settling_time_s"]), r["overshoot_pct"],
                 r["steady_state_error_Nm"], r["status"]) for r in steps]  # fmt: skip
        _print(["source", "step [Nm]", "at [s]", "rise [ms]", "settle [ms]", "overshoot [%]",
                "ss error [Nm]", "status"], rows, "steps.csv")  # fmt: skip
    bode = recs["bode"]["results"]
    if bode:
        rows = [(r["source"], r["method"], r["offset_Nm"], r["amplitude_Nm"], len(r["freq_hz"]),
                 r["bandwidth_hz"], r["status"]) for r in bode]  # fmt: skip
        _print(["source", "method", "offset [Nm]", "amplitude [Nm]", "points", "BW [Hz]",
                "status"], rows, "bode.csv")  # fmt: skip
    tr = recs["transparency"]["results"]
    if tr:
        rows = [(r["source"], r["tau_ref_Nm"], len(r["freq_hz"]), r["peak_error_amp_Nm"],
                 r["freq_hz"][int(max(range(len(r["freq_hz"])),
                                      key=lambda k: r["error_amp_Nm"][k]))])
                for r in tr]  # fmt: skip
        _print(["source", "tau_ref [Nm]", "points", "peak error [Nm]", "at [Hz]"], rows,
               "transparency.csv")  # fmt: skip
    comp = recs["comparison"]
    if comp:
        rows = [(r["test"], r["key"], r["measured"], r["model"], r["difference"]) for r in comp]
        _print(["test", "figure", "measured", "model", "model - measured"], rows,
               "comparison.csv")  # fmt: skip
    for note in result.notes:
        print(f"note: {note}")


def run(args: argparse.Namespace) -> int:
    from .._io import check_output_dir
    from .._version import __version__
    from ..exceptions import ConfigError
    from ._common import output_dir, print_model_line, summary_header
    from ._figures import FigureProcess

    started = time.perf_counter()
    if not (0.0 < args.min_coherence <= 1.0):
        raise ConfigError(f"{args.min_coherence:g}", "is out of range", "0 < C <= 1",
                          "--min-coherence")  # fmt: skip
    check_output_dir(args.out, flag="--out")
    config = _config(args)
    # the figure process imports matplotlib while this one reads the log; it is stopped before
    # the staged folder is removed if the run fails
    with output_dir(args) as out, FigureProcess() as figures:
        from ..logs import analyze_log  # after the fork: the figure process does not need it

        def detected(found) -> None:
            figures.submit(found, [(LOG_FIGURE[0], out.path_for(LOG_FIGURE[1]))])

        result = analyze_log(args.log, config=config, controller=args.controller,
                             min_coherence=args.min_coherence, detected=detected)  # fmt: skip
        figures.submit(result, _figure_jobs(out, result))
        data = result.to_dict()
        _write_tables(out, result, data)
        if config is not None:
            summary = summary_header(config, NAME, started)
        else:
            summary = {"command": NAME, "config": None, "config_name": None,
                       "version": __version__, "runtime_s": None,
                       "extensions": {}}  # fmt: skip
        summary.update(data)
        text = _summary_text(out, summary)  # while the figures are drawn
        figures.wait()  # every figure written before the folder is published
        runtime = json.dumps(round(time.perf_counter() - started, 4))
        out.write_text("summary.json", text.replace(_NO_RUNTIME, f'"runtime_s": {runtime}', 1))
    _print_tables(result, data)
    if config is not None:
        print_model_line(config)
    print_results_location(out)
    return 0
