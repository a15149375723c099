"""Sampled-data LQR sweep: the vectorised engine vs a python-control ``dlqr`` loop, per grid point.

Target (issue 9, item 2): the engine (ZOH, exact discrete cost, Riccati, feed-forward and
stability check: the whole design) is >= 1,000x faster per grid point than a bare loop of
``control.dlqr(Ad, Bd, Qd, Rd, Nd)`` on prebuilt matrices (which does the Riccati step only),
at 200 Hz, without and with one sample of delay. Contenders are timed interleaved in one run.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import control as ct
import numpy as np

from nsea_control import load_config
from nsea_control.design import discrete_lqr_sweep

sys.path.insert(0, str(Path(__file__).parent))
from _timing import interleaved_medians


def _dlqr_loop(sweep) -> None:
    """``control.dlqr`` on every grid point of a sweep's (design-model) matrices."""
    A, B, W = sweep.A_z, sweep.B_z, sweep.sample_weight
    if sweep.delay:  # lqrd with delay: no weight on the new command (the natural formulation)
        R = np.zeros((1, 1))
        for j in range(sweep.k.size):
            ct.dlqr(A[j], B[j], W[j], R)
    else:
        for j in range(sweep.k.size):
            ct.dlqr(A[j], B[j], W[j], sweep.Rd[j], sweep.Nd[j])


def main() -> int:
    cfg = load_config("paper_sim")
    act, weights = cfg.actuator, cfg.lqr
    Ts = 1.0 / 200.0
    k_small = np.linspace(30.0, 300.0, 50)
    k_paper = cfg.schedule.grid()
    k_big = np.linspace(30.0, 300.0, 200_000)
    rows, ok = [], True
    k_sda = np.linspace(30.0, 300.0, 50_000)
    (t_sda,) = interleaved_medians(
        [lambda: discrete_lqr_sweep(act, weights, k_sda, Ts=Ts, engine="sda")], repeats=3
    )
    for delay in (False, True):
        ref = discrete_lqr_sweep(act, weights, k_small, Ts=Ts, delay=delay)
        t_loop, t_paper, t_big = interleaved_medians(
            [
                lambda ref=ref: _dlqr_loop(ref),
                lambda d=delay: discrete_lqr_sweep(act, weights, k_paper, Ts=Ts, delay=d),
                lambda d=delay: discrete_lqr_sweep(act, weights, k_big, Ts=Ts, delay=d),
            ],
            repeats=5,
        )
        per_loop, per_paper, per_big = (
            t_loop / k_small.size,
            t_paper / k_paper.size,
            t_big / k_big.size,
        )
        ratio = per_loop / per_big
        ok &= ratio >= 1000
        label = "with delay" if delay else "no delay"
        rows += [
            f"| `control.dlqr` loop, prebuilt matrices ({label}) | {k_small.size} | "
            f"{t_loop:.3f} | {1e6 * per_loop:,.1f} | {per_loop / per_big:,.0f}x |",
            f"| engine, paper grid ({label}) | {k_paper.size} | {t_paper:.4f} | "
            f"{1e6 * per_paper:,.1f} | {per_paper / per_big:,.1f}x |",
            f"| engine, `engine='closed-form'` ({label}) | {k_big.size:,} | {t_big:.3f} | "
            f"{1e6 * per_big:.2f} | 1x |",
        ]
    rows.append(
        f"| engine with the doubling algorithm (`engine='sda'`, no delay) | {k_sda.size:,} | "
        f"{t_sda:.3f} | {1e6 * t_sda / k_sda.size:.2f} | (not a target) |"
    )
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    print(
        "lqrd at 200 Hz, paper actuator and weights, k in [30, 300] Nm/rad; "
        f"OPENBLAS_NUM_THREADS={threads} (python-control's dlqr runs on LAPACK)\n"
    )
    print("| sweep | grid points | median total [s] | per point [us] | slower than engine by |")
    print("|---|---:|---:|---:|---:|")
    print("\n".join(rows))
    verdict = "met" if ok else "NOT MET"
    print(f"\ntarget: engine >= 1,000x faster per point than the dlqr loop -> {verdict}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
