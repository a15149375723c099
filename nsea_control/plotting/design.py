"""Figure of the design search (``nsea design``): the Pareto front and the static trade-off."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .base import new_axes, plain_log_ticks

__all__ = ["plot_design_search"]


def plot_design_search(search, ax=None) -> Figure:
    """Two panels: (left) the designs that meet every requirement, magnet volume against the
    small-signal bandwidth the front maximises (the lowest over the preloads when a bandwidth is
    required, else at the highest preload), coloured by the transparency error, with
    the Pareto front (of the three objectives) ringed and the reported designs labelled;
    (right) every candidate, base stiffness against peak torque (those that meet every
    requirement, those that pass the element stage only, the rest), with the stated torque and
    stiffness requirements as lines. With ``ax`` (a pair of axes) it draws into them."""
    if ax is not None:
        left, right = np.atleast_1d(ax).ravel()[:2]
        fig = left.figure
    else:
        fig, axes = new_axes(None, ncols=2, figsize=(12.0, 4.8))
        left, right = axes
    c = search.columns
    vol = c["magnet_volume_total_mm3"] * 1e-3
    feas = c["feasible"] == 1
    shown = feas if np.any(feas) else c["loop_evaluated"] == 1
    column = search.bandwidth_column
    bw = c[column]
    err = c["transparency_error_Nm"]
    ok = shown & np.isfinite(bw) & np.isfinite(err)
    if np.any(ok):
        sc = left.scatter(vol[ok], bw[ok], c=err[ok], s=12, cmap="viridis_r", alpha=0.8)
        fig.colorbar(sc, ax=left, label="transparency error [Nm]")
    front = search.pareto[np.argsort(vol[search.pareto])]
    if front.size:
        label = f"Pareto front ({front.size}: volume, bandwidth, transparency)"
        left.plot(vol[front], bw[front], "o", color="C3", ms=7, mfc="none", mew=1.5, label=label)
    for d in search.designs:
        i = d.index
        if np.isfinite(bw[i]):
            left.annotate(f"#{d.rank}", (vol[i], bw[i]), textcoords="offset points",
                          xytext=(6, 10 * (d.rank - 1) - 4), fontsize=8, color="k",
                          arrowprops={"arrowstyle": "-", "lw": 0.5})  # fmt: skip
    req = search.requirements
    if req.min_bandwidth_hz is not None:
        left.axhline(req.min_bandwidth_hz, color="k", ls="--", lw=1, label="required bandwidth")
    left.set_xscale("log")
    left.set_xlabel("magnet volume, all magnets [cm^3]")
    top = max(search.requirements.preloads)
    where = "lowest over the preloads" if column == "bandwidth_min_hz" else f"at {top:g} Nm"
    left.set_ylabel(f"small-signal bandwidth, {where} [Hz]")
    title = "designs that meet every requirement" if np.any(feas) else \
        "no design meets every requirement: the closest"  # fmt: skip
    left.set_title(title)
    left.grid(True, which="both", alpha=0.3)
    plain_log_ticks(left)
    if left.get_legend_handles_labels()[0]:
        left.legend(fontsize=8)

    peak, k0 = c["peak_torque_Nm"], c["k0_Nm_per_rad"]
    stage = c["stage_element_pass"] == 1
    rest = ~stage & ~feas
    # markers of a line, not a scatter: tens of thousands of points draw in a fraction
    for sel, colour, size, label in ((rest, "0.75", 2, "miss a static requirement"),
                                     (stage & ~feas, "C1", 3, "miss a loop requirement"),
                                     (feas, "C2", 3, "meet every requirement")):  # fmt: skip
        right.plot(peak[sel], k0[sel], "o", ms=size, color=colour, ls="none", label=label)
    if req.torque_range_Nm is not None:
        right.axvline(req.torque_range_Nm, color="k", ls="--", lw=1, label="required torque")
    if req.min_base_stiffness_Nm_per_rad is not None:
        right.axhline(req.min_base_stiffness_Nm_per_rad, color="k", ls=":", lw=1,
                      label="required base stiffness")  # fmt: skip
    right.set_xscale("log")
    right.set_yscale("log")
    right.set_xlabel("peak torque tau(alpha_max) [Nm]")
    right.set_ylabel("base stiffness k0 [Nm/rad]")
    right.set_title(f"all {c['N'].size} candidates of the catalogue")
    right.grid(True, which="both", alpha=0.3)
    plain_log_ticks(right, y=True)
    right.legend(fontsize=8)
    return fig
