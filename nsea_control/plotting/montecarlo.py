"""Figures of the Monte Carlo study: metric distributions (CDFs) and the sensitivity ranking."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .base import new_axes

__all__ = ["plot_montecarlo", "plot_sensitivity"]

_PANELS = (
    ("rise_time_s", "rise time [ms]", 1e3, "max_settling_time_s"),
    ("settling_time_s", "2 % settling time [ms]", 1e3, "max_settling_time_s"),
    ("overshoot_pct", "overshoot [%]", 1.0, "max_overshoot_pct"),
    ("steady_state_error_Nm", "|steady-state error| [mNm]", 1e3, "max_steady_state_error_Nm"),
)


def plot_montecarlo(study, ax=None) -> Figure:
    """Empirical CDF of each step metric over the samples, one line per controller and step, with
    the yield limit of ``[uncertainty]`` as a dashed line."""
    fig, axes = new_axes(ax, nrows=2, ncols=2, figsize=(10.0, 7.0))
    axes = np.atleast_1d(axes).ravel()
    u = study.config.uncertainty
    p = np.linspace(0.0, 1.0, study.n_samples, endpoint=False) + 0.5 / study.n_samples
    for a, (metric, label, scale, limit) in zip(axes, _PANELS, strict=False):
        j = study.metric_names.index(metric)
        for s, (ctrl, lo, hi) in enumerate(study.labels):
            v = study.metrics[:, s, j] * scale
            v = np.sort(np.abs(v) if metric == "steady_state_error_Nm" else v)
            a.step(v, p, where="post", label=f"{ctrl} {lo:g}->{hi:g} Nm")
        if metric != "rise_time_s":
            a.axvline(getattr(u, limit) * scale, color="k", ls="--", lw=1, label="yield limit")
        a.set_xlabel(label)
        a.set_ylabel("fraction of samples")
        a.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=1)
    fig.suptitle(f"Monte Carlo, {study.n_samples} samples: yield {study.yield_pct():.1f} % "
                 f"(varied: {', '.join(study.varied()) or 'nothing'})")  # fmt: skip
    return fig


def plot_sensitivity(study, ax=None) -> Figure:
    """Spearman rank correlation of each varied parameter with each step metric (largest in
    magnitude over the steps), as grouped bars."""
    fig, a = new_axes(ax, figsize=(7.0, 4.0))
    sens = study.sensitivity()
    params = study.varied()
    metrics = list(sens)
    width = 0.8 / max(len(params), 1)
    x = np.arange(len(metrics))
    for k, name in enumerate(params):
        a.bar(x + k * width, [sens[m].get(name, 0.0) for m in metrics], width, label=name)
    a.set_xticks(x + 0.4 - width / 2, [m.removesuffix("_s").removesuffix("_Nm") for m in metrics])
    a.set_ylim(-1.05, 1.05)
    a.axhline(0.0, color="k", lw=0.8)
    a.set_ylabel("Spearman rank correlation [-]")
    a.set_title("Which parameter moves which metric")
    if params:
        a.legend(fontsize=8)
    a.grid(True, axis="y", alpha=0.3)
    return fig
