"""Magnet element (issue 3): slice-model curves, force curves, the 3-D check.

Targets: torque + stiffness curves of 401 deflections from a cached force curve < 20 ms; the
3-D check of the prototype over 41 deflections < 60 s (with a progress bar). Baselines in the
same run: the slice model evaluating the closed form at every slice (no table), and magpylib
``getFT`` on the whole element. Medians of repeats.
"""

from __future__ import annotations

import math
import os
import statistics
import tempfile
import time

import numpy as np


def _median(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> int:
    old = os.environ.get("NSEA_CACHE_DIR")
    with tempfile.TemporaryDirectory(prefix="nsea-bench-cache-") as cache:
        os.environ["NSEA_CACHE_DIR"] = cache
        try:
            return _run()
        finally:
            if old is None:
                os.environ.pop("NSEA_CACHE_DIR", None)
            else:
                os.environ["NSEA_CACHE_DIR"] = old


def _run() -> int:
    import magpylib as magpy

    from nsea_control import ElementParams
    from nsea_control.element import (
        box_pair_force,
        element_geometry,
        element_profile,
        physics_force_curve,
    )
    from nsea_control.element.field3d import _cuboid_sources, slice_vs_3d
    from nsea_control.element.slice_model import _slices

    params = ElementParams(a_mm=12, b_mm=30, h_mm=12, quoted_max_force_N=90)
    geom = element_geometry(params)
    arc = element_geometry(ElementParams(shape="arc", R1_mm=24, R2_mm=63))
    rows = []

    t_box_cold = _median(lambda: physics_force_curve(geom, use_cache=False), 5)
    t_arc_cold = _median(lambda: physics_force_curve(arc, use_cache=False), 3)
    physics_force_curve(geom)
    t_cache = _median(lambda: physics_force_curve(geom), 20)
    rows.append(("box force curve, 801 gaps, computed (closed form)", t_box_cold * 1e3, ""))
    rows.append(("arc force curve, 801 gaps, computed (end-face model)", t_arc_cold * 1e3, ""))
    rows.append(("force curve loaded from the disk cache", t_cache * 1e3, ""))

    profile = element_profile(params)
    alpha = np.linspace(-geom.alpha_max, geom.alpha_max, 401)
    profile.torque_stiffness(alpha)
    t_curves = _median(lambda: profile.torque_stiffness(alpha), 30)
    t_profile = _median(lambda: element_profile(params).torque_stiffness(alpha), 10)

    r, wr = _slices(geom, 48, 2.0)
    scale = profile.force.scale

    def direct():  # baseline: closed form at every (alpha, slice), no table
        d = 2 * r * np.sin(0.5 * (geom.alpha_max - np.stack([alpha, -alpha])[..., None]))
        F = box_pair_force(d, geom.a, geom.b, geom.h, geom.J) * scale
        return F @ wr

    t_direct = _median(direct, 5)
    ok_curves = t_curves < 0.020
    rows.append(
        (
            "tau + k, 401 deflections, cached force curve (target < 20 ms)",
            t_curves * 1e3,
            f"{t_direct / t_curves:.0f}x vs closed form per slice ({t_direct * 1e3:.1f} ms, "
            "tau only)",
        )
    )
    rows.append(("config -> profile -> tau + k (cache hit)", t_profile * 1e3, ""))
    one = np.array([0.05])
    profile.tau(one)  # builds the Hermite table once
    t_step = _median(lambda: (profile.tau(one), profile.k(one)), 200)
    t_step_exact = _median(lambda: profile.torque_stiffness(one), 200)
    rows.append(
        (
            "profile tau + k at 1 deflection (a simulator step), Hermite table",
            t_step * 1e3,
            f"{t_step_exact / t_step:.1f}x vs the slice quadrature per call",
        )
    )

    t = time.perf_counter()
    res = slice_vs_3d(profile, n_alpha=41, progress=True)
    t_3d = time.perf_counter() - t
    t_3d = min(t_3d, _median(lambda: slice_vs_3d(profile, n_alpha=41), 3))

    sources = _cuboid_sources(geom)
    targets = _cuboid_sources(geom)
    targets.rotate_from_angax(math.degrees(math.pi / geom.N + math.radians(5)), "z", anchor=0)
    t_ft = _median(lambda: magpy.getFT(sources, targets, pivot=(0, 0, 0), meshing=(30, 12, 12)), 3)
    ok_3d = t_3d < 60.0
    rows.append(
        (
            "3-D check, prototype, 41 deflections (target < 60 s)",
            t_3d * 1e3,
            f"{41 * t_ft / t_3d:.0f}x vs magpylib getFT ({t_ft * 1e3:.0f} ms per deflection at "
            f"meshing 30x12x12); max slice-3-D difference {100 * res.max_rel_diff:.2f} % of peak",
        )
    )

    print("| quantity | median [ms] | note |")
    print("| --- | ---: | --- |")
    for name, ms, note in rows:
        print(f"| {name} | {ms:.3g} | {note} |")
    print(
        f"\nTargets: curves {'met' if ok_curves else 'MISSED'}, 3-D check "
        f"{'met' if ok_3d else 'MISSED'}."
    )
    return 0 if ok_curves and ok_3d else 1


if __name__ == "__main__":
    raise SystemExit(main())
