"""LQR sweep: closed form vs python-control ``lqr``, per grid point, in the same run.

Targets (issue 2): the closed form is >= 10,000x faster per grid point than a python-control
``lqr`` loop, and a 1,000,000-point sweep finishes well under a second (we require < 0.5 s).
"""

from __future__ import annotations

import sys
from pathlib import Path

import control as ct
import numpy as np

from nsea_control import Config, lqr_sweep
from nsea_control.plant import linear_plant

sys.path.insert(0, str(Path(__file__).parent))
from _timing import interleaved_medians


def main() -> int:
    cfg = Config()
    Q, R = cfg.lqr.Q_matrix, cfg.lqr.R
    k_small = np.linspace(30.0, 300.0, 200)
    k_big = np.linspace(30.0, 300.0, 1_000_000)
    plants = [linear_plant(cfg.actuator, float(k)) for k in k_small]

    t_engine, t_lqr_only, t_closed = interleaved_medians(
        [
            lambda: lqr_sweep(cfg, k=k_small, engine="python-control"),
            lambda: [ct.lqr(p, Q, R) for p in plants],
            lambda: lqr_sweep(cfg, k=k_big, engine="closed-form"),
        ],
        repeats=7,
    )

    per_engine = t_engine / k_small.size
    per_lqr = t_lqr_only / k_small.size
    per_closed = t_closed / k_big.size
    ratio = per_lqr / per_closed
    print("| sweep | grid points | median total [s] | per point [us] | closed form faster by |")
    print("|---|---:|---:|---:|---:|")
    print(
        f"| python-control engine (`lqr_sweep(..., engine='python-control')`) | {k_small.size} | "
        f"{t_engine:.3f} | {1e6 * per_engine:.1f} | {per_engine / per_closed:,.0f}x |"
    )
    print(
        f"| bare `control.lqr` loop on prebuilt plants (baseline) | {k_small.size} | "
        f"{t_lqr_only:.3f} | {1e6 * per_lqr:.1f} | {ratio:,.0f}x |"
    )
    print(
        f"| closed form (`lqr_sweep(..., engine='closed-form')`) | {k_big.size:,} | "
        f"{t_closed:.3f} | {1e6 * per_closed:.4f} | 1x |"
    )
    ok = ratio >= 10_000 and t_closed < 0.5
    print(
        f"\ntargets: >= 10,000x per point vs bare lqr: {ratio:,.0f}x; 1e6-point sweep < 0.5 s: "
        f"{t_closed:.3f} s -> {'met' if ok else 'NOT MET'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
