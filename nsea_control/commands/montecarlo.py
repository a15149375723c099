"""``nsea montecarlo``: the step study over the plant's parameter spread, on any scheduler."""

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
HELP = "Monte Carlo of the step study over the plant's parameter spread ([uncertainty])"
DESCRIPTION = """\
Draws --samples sets of factors on the plant's I_m, R_m, g_m and spring torque from the
config's [uncertainty] section (uniform 1 +- rel, or normal with relative sd rel truncated at
3 sd; `nsea config --fields` lists them), keeps the controllers at their nominal design (what is
flashed), and runs every [experiments.step] level under every compared controller for every
sample: samples x levels x controllers scenarios of the compiled simulator, cut into chunks of
[uncertainty] chunk_samples samples.
Execution (--scheduler): local (this process, every core; default), local:N (a Dask
LocalCluster of N worker processes), tcp://HOST:PORT (an existing Dask cluster). The same
--seed gives the same numbers, bit for bit, on any scheduler. Finished chunks are kept beside
DIR while the run lasts; --resume continues an interrupted run without redoing them.
Writes into DIR:
  samples.csv        one row per sample: its factors and, per controller and step, rise time
                     [s], settling time [s], overshoot [%], steady-state error [Nm], ok (1: the
                     step settled inside the run, 0: not settled, left the range or diverged)
  distributions.csv  per controller and step: mean, sd, 5/50/95 % quantiles, yield [%]
  summary.json       yield against the [uncertainty] limits, distributions, the sensitivity
                     ranking (Spearman rank correlation of each parameter with each metric)
  montecarlo.png     CDF of every metric per controller and step, with the yield limits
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
    parser.add_argument("--resume", action="store_true",
                        help="keep the finished chunks of an interrupted run of the same config, "
                        "samples and seed")  # fmt: skip
    parser.add_argument("--no-progress", dest="progress", action="store_false",
                        help="no progress bar")  # fmt: skip


def _store(out: str) -> Path:
    path = Path(out)
    return path.parent / f".{path.name}.montecarlo-chunks"


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from ..studies.executor import parse_scheduler
    from ..studies.montecarlo import montecarlo_study

    started = time.perf_counter()
    config = config_from_args(args)
    if args.samples < 1:
        raise ConfigError("--samples", f"{args.samples} is not positive", "integer >= 1")
    scheduler = parse_scheduler(args.scheduler)
    bar = tqdm(total=-(-args.samples // config.uncertainty.chunk_samples), unit="chunk",
               desc="montecarlo", leave=False, disable=None if args.progress else True)  # fmt: skip

    def progress(done: int, total: int) -> None:
        bar.n = done
        bar.refresh()

    try:
        study = montecarlo_study(config, args.samples, seed=args.seed, scheduler=scheduler,
                                 store=_store(args.out), resume=args.resume,
                                 progress=progress)  # fmt: skip
    finally:
        bar.close()
    head, body = study.sample_rows()
    dists = study.distributions()
    with output_dir(args) as out:
        out.write_text("samples.csv", csv_text({h: body[:, k] for k, h in enumerate(head)}))
        out.write_text("distributions.csv", csv_text({k: [d[k] for d in dists] for k in dists[0]}))
        save_figure(out, "montecarlo.png", study.plot())
        from ..plotting import plot_sensitivity

        save_figure(out, "sensitivity.png", plot_sensitivity(study))
        summary = summary_header(config, NAME, started)
        summary.update(study.summary())
        summary["headline"] = study.headline()
        write_summary(out, summary)
    rows = [(d["controller"], f"{d['tau_from_Nm']:g} -> {d['tau_to_Nm']:g}",
             f"{1e3 * d['settling_time_s_p50']:.1f}", f"{1e3 * d['settling_time_s_p95']:.1f}",
             f"{d['overshoot_pct_p95']:.2f}", f"{d['settled_pct']:.1f}", f"{d['yield_pct']:.1f}")
            for d in dists]  # fmt: skip
    print(format_table(["controller", "step [Nm]", "t_s p50 [ms]", "t_s p95 [ms]",
                        "overshoot p95 [%]", "settled [%]", "yield [%]"], rows))  # fmt: skip
    print(study.headline())
    print(f"{study.n_samples * len(study.labels)} scenarios in {study.runtime_s:.1f} s on "
          f"{study.scheduler}; {study.chunks} chunks ({study.chunks_resumed} resumed)")  # fmt: skip
    print_results_location(out)
    return 0
