"""Design search over the shipped catalogue (issue 13 item 1): target under 5 minutes for at least
1,000 candidate designs, closed-loop evaluation of the survivors and the checks included.

Times ``design_search`` in this process (median of ``REPEATS`` runs after one warm-up that loads
the kernels and fills the force-table cache) per stage, for the paper's prototype requirements
and for the ``compact`` example (bandwidth and transparency required), and the whole command
``nsea design prototype`` once in a fresh process (imports, the search, writing the ~25k-row
``designs.csv``, the figure and the configs).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPEATS = 3
TARGET_S = 300.0


def _search(name: str):
    from nsea_control.studies.design_search import design_search, load_requirements

    return design_search(load_requirements(name), top=3, check=True, progress=False)


def main() -> int:
    rows = [
        "| requirements | candidates | static pass | feasible | element [s] | loop [s] | "
        "checks [s] | total, median [s] |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    ok = True
    for name in ("prototype", "compact"):
        _search(name)  # warm-up: kernels loaded, force tables cached
        runs = []
        for _ in range(REPEATS):
            t = time.perf_counter()
            s = _search(name)
            runs.append((time.perf_counter() - t, s))
        total = statistics.median(r[0] for r in runs)
        s = min(runs, key=lambda r: abs(r[0] - total))[1]
        t = s.timings
        n_static = int(s.columns["stage_element_pass"].sum())
        rows.append(
            f"| {name} | {s.n_candidates:,} | {n_static:,} | {s.n_feasible:,} | "
            f"{t['element_s']:.1f} | {t['loop_s']:.1f} | {t['check_s']:.1f} | {total:.1f} |"
        )
        ok &= s.n_candidates >= 1000 and total < TARGET_S
    with tempfile.TemporaryDirectory() as tmp:
        nsea = Path(sys.executable).with_name("nsea")
        cmd = [str(nsea), "design", "prototype", "--out", f"{tmp}/d", "--no-progress"]
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        whole = time.perf_counter() - t
    ok &= whole < TARGET_S
    print("\n".join(rows))
    print(
        f"\n`nsea design prototype` in a fresh process (one run, imports and every output "
        f"included): {whole:.1f} s (target < {TARGET_S:.0f} s) -> {'met' if ok else 'NOT met'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
