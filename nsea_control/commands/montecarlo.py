"""``nsea montecarlo``: the step and bode studies over the plant's parameter spread, on any
scheduler."""

from __future__ import annotations

import argparse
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

NAME = "montecarlo"
HELP = "Monte Carlo of the step and bode studies over the plant's parameter spread ([uncertainty])"
DESCRIPTION = """\
Draws --samples sets of factors on the plant's I_m, R_m, g_m, spring torque, friction and
magnet remanence, and values of the reading delay, the torque and deflection sensor offsets and
the magnets' gap offset, from the config's [uncertainty] section (uniform 1 +- rel or +- value,
or normal with sd rel or value truncated at 3 sd; `nsea config --fields` lists them), keeps the
controllers at their nominal design (what is flashed), and runs every [experiments.step] level
under every compared controller for every sample: samples x levels x controllers scenarios of
the compiled simulator, cut into chunks of [uncertainty] chunk_samples samples. --studies
step,bode adds the bode study: every controller tracks offset + amplitude sin(2 pi f t) at
every [experiments.tracking] offset and frequency (output fixed, as in `nsea bode`), giving per
sample the -3 dB bandwidth and the resonance peak per controller and offset; it costs 5-26
times the step study per sample (paper_sim: 30 frequencies x 2 offsets per controller, 6
periods each; BENCHMARKS.md), so it is off by default. Execution (--scheduler): local (this
process, every core; default), local:N (a Dask LocalCluster of N worker processes),
tcp://HOST:PORT (an existing Dask cluster). The same --seed gives the same numbers, bit for
bit, on any scheduler. Finished chunks are kept beside DIR while the run lasts; --resume
continues an interrupted run without redoing them.
Writes into DIR:
  samples.csv        one row per sample: its factors and, per controller and step, rise time
                     [s], settling time [s], overshoot [%], steady-state error [Nm], ok (1: the
                     step settled inside the run, 0: not settled, left the range or diverged);
                     with bode, per controller and offset: bandwidth [Hz] (NaN: above the
                     grid, or diverged), resonance peak [dB], ok (1: stable and in range)
  distributions.csv  per controller and step: mean, sd, 5/50/95 % quantiles, yield [%]
  bode_distributions.csv  (bode) the same per controller and offset for the bandwidth and peak
  summary.json       yield against the [uncertainty] limits, distributions, the sensitivity
                     ranking (Spearman rank correlation of each parameter with each metric)
  montecarlo.png     CDF of every metric per controller and step, with the yield limits
  montecarlo_bode.png  (bode) CDF of the bandwidth and the peak per controller and offset
  sensitivity.png    which parameter moves which metric most
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out="results/montecarlo")
    parser.add_argument("--samples", type=int, required=True, metavar="N",
                        help="parameter samples (each runs every step and controller)")  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="seed of the draw (default 0)")  # fmt: skip
    parser.add_argument("--scheduler", default="local", metavar="WHERE",
                        help="local (default), local:N (Dask LocalCluster of N workers) or "
                        "tcp://HOST:PORT (an existing Dask cluster)")  # fmt: skip
    parser.add_argument("--studies", default="step", metavar="LIST",
                        help="step (default), bode or step,bode: the studies run on every "
                        "sample (bode: 5-26x the step study's cost per sample)")  # fmt: skip
    parser.add_argument("--resume", action="store_true",
                        help="keep the finished chunks of an interrupted run of the same config, "
                        "samples and seed")  # fmt: skip
    parser.add_argument("--no-progress", dest="progress", action="store_false",
                        help="no progress bar")  # fmt: skip


def _store(out: str) -> Path:
    path = Path(out)
    return path.parent / f".{path.name}.montecarlo-chunks"


def _table(rows: list[dict]) -> dict[str, list]:
    return {k: [d[k] for d in rows] for k in rows[0]}


def _write(args: argparse.Namespace, config, study, started: float):
    """Every file of the run, staged and published together."""
    from ..plotting import plot_montecarlo, plot_montecarlo_bode, plot_sensitivity

    head, body = study.sample_rows()
    with output_dir(args) as out:
        out.write_text("samples.csv", csv_text({h: body[:, k] for k, h in enumerate(head)}))
        if study.labels:
            out.write_text("distributions.csv", csv_text(_table(study.distributions())))
            save_figure(out, "montecarlo.png", plot_montecarlo(study))
        if study.bode_labels:
            out.write_text("bode_distributions.csv", csv_text(_table(study.bode_distributions())))
            save_figure(out, "montecarlo_bode.png", plot_montecarlo_bode(study))
        save_figure(out, "sensitivity.png", plot_sensitivity(study))
        summary = summary_header(config, NAME, started)
        summary.update(study.summary())
        summary["headline"] = study.headline()
        write_summary(out, summary)
    return out


def _print_tables(study) -> None:
    if study.labels:
        rows = [(d["controller"], f"{d['tau_from_Nm']:g} -> {d['tau_to_Nm']:g}",
                 f"{1e3 * d['settling_time_s_p50']:.1f}", f"{1e3 * d['settling_time_s_p95']:.1f}",
                 f"{d['overshoot_pct_p95']:.2f}", f"{d['settled_pct']:.1f}",
                 f"{d['yield_pct']:.1f}") for d in study.distributions()]  # fmt: skip
        print(format_table(["controller", "step [Nm]", "t_s p50 [ms]", "t_s p95 [ms]",
                            "overshoot p95 [%]", "settled [%]", "yield [%]"], rows))  # fmt: skip
    if study.bode_labels:
        rows = [(d["controller"], f"{d['offset_Nm']:g}", f"{d['bandwidth_hz_p5']:.2f}",
                 f"{d['bandwidth_hz_p50']:.2f}", f"{d['bandwidth_hz_p95']:.2f}",
                 f"{d['peak_gain_db_p95']:.2f}", f"{d['stable_pct']:.1f}",
                 f"{d['yield_pct']:.1f}") for d in study.bode_distributions()]  # fmt: skip
        print(format_table(["controller", "offset [Nm]", "bw p5 [Hz]", "bw p50 [Hz]",
                            "bw p95 [Hz]", "peak p95 [dB]", "stable [%]", "yield [%]"],
                           rows))  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from ..studies.executor import parse_scheduler
    from ..studies.montecarlo import montecarlo_study, parse_studies

    started = time.perf_counter()
    config = config_from_args(args)
    if args.samples < 1:
        raise ConfigError("--samples", f"{args.samples} is not positive", "integer >= 1")
    if args.seed < 0:
        raise ConfigError("--seed", f"{args.seed} is negative", "integer >= 0")
    scheduler = parse_scheduler(args.scheduler)
    studies = parse_studies(args.studies)
    bar = tqdm(total=-(-args.samples // config.uncertainty.chunk_samples), unit="chunk",
               desc="montecarlo", leave=False, disable=None if args.progress else True)  # fmt: skip

    def progress(done: int, total: int) -> None:
        bar.n = done
        bar.refresh()

    try:
        study = montecarlo_study(config, args.samples, seed=args.seed, scheduler=scheduler,
                                 store=_store(args.out), resume=args.resume,
                                 progress=progress, studies=studies)  # fmt: skip
    finally:
        bar.close()
    out = _write(args, config, study, started)
    _print_tables(study)
    print(study.headline())
    print(f"{study.n_scenarios} scenarios in {study.runtime_s:.1f} s on "
          f"{study.scheduler}; {study.chunks} chunks ({study.chunks_resumed} resumed)")  # fmt: skip
    print_results_location(out)
    return 0
