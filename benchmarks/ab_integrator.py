"""A/B helper for the integrator's speed: the hand kernel, the integrator alone and the step
study on the same paper_sim batch, interleaved, for comparing trees (not part of `make bench`).

Run it from a checkout with that checkout's sources and its own compile cache, one tree after
the other (or in turn), e.g.::

    PYTHONPATH=/tmp/tree NUMBA_CACHE_DIR=/tmp/tree-numba .venv/bin/python \\
        /tmp/tree/benchmarks/ab_integrator.py 3000 5

prints the medians [s] of ``rounds`` interleaved rounds on ``scenarios`` scenarios (levels over
0-9 Nm x gs/low/high, 0.6 s at dt 1e-4) and the two ratios to the hand kernel. BENCHMARKS.md
("Where the integrator's 1.69x goes") was measured with it.

With ``--single`` (``ab_integrator.py 1500 7 --single``) both run on one thread (the hand
kernel's scalar layout, the integrator with ``workers=1``, no step study) and the figures are
CPU times of the process, the minimum and the median of the rounds: the least noisy A/B on a
shared machine, whose load moves the two-thread ratio by 0.2 ("Model core: the stage loop").
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import bench_simulation as bs
import hand_kernel
from _timing import interleaved


def _single(batch, cfg, batch_ctrls, levels, x0, rounds: int) -> None:
    import numba

    from nsea_control.sim.integrator import integrate
    from nsea_control.sim.simulate import _outputs

    numba.set_num_threads(1)

    def integ():
        out = _outputs(batch.dt.size, bs.N_STEPS, (), 1, None, None, batch.dt)
        integrate(batch, out, bs.N_STEPS, 4, workers=1)

    contenders = {
        "hand": lambda: bs._hand(cfg, batch_ctrls, levels, x0, hand_kernel.step_batch_scalar),
        "integrator": integ,
    }
    cpu: dict[str, list[float]] = {name: [] for name in contenders}
    for fn in contenders.values():
        fn()
    for _ in range(rounds):
        for name, fn in contenders.items():
            t = time.process_time()
            fn()
            cpu[name].append(time.process_time() - t)
    lo = {name: min(v) for name, v in cpu.items()}
    mid = {name: statistics.median(v) for name, v in cpu.items()}
    print({name: round(t, 3) for name, t in lo.items()},
          f"integrator/hand min {lo['integrator'] / lo['hand']:.3f}",
          f"median {mid['integrator'] / mid['hand']:.3f}")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    from nsea_control import load_config, step_study
    from nsea_control.build import controllers_from_config

    args = sys.argv[1:] if argv is None else argv
    single = "--single" in args
    args = [a for a in args if a != "--single"]
    n = int(args[0]) if args else 3000
    rounds = int(args[1]) if len(args) > 1 else 5
    cfg = load_config("paper_sim")
    ctrls = controllers_from_config(cfg)
    lv = bs._levels(n // 3)
    batch_ctrls = [ctrls[k] for k in ctrls for _ in range(lv.shape[0])]
    levels = np.tile(lv, (3, 1))
    batch, x0 = bs._pack_steps(cfg, batch_ctrls, levels)
    if single:
        _single(batch, cfg, batch_ctrls, levels, x0, rounds)
        return 0
    contenders = {
        "hand": lambda: bs._hand(cfg, batch_ctrls, levels, x0, hand_kernel.step_batch_scalar),
        "integrator": lambda: bs._integrator_alone(batch),
        "study": lambda: step_study(cfg, levels=lv, record=False, progress=False),
    }
    for fn in contenders.values():  # compile or load, then warm
        fn()
    timed = {name: t for name, (t, _) in interleaved(contenders, rounds).items()}
    hand = timed["hand"]
    ratios = {name: timed[name] / hand for name in ("integrator", "study")}
    print({name: round(t, 3) for name, t in timed.items()},
          ", ".join(f"{name}/hand {r:.2f}" for name, r in ratios.items()))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
