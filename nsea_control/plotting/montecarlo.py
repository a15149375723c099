"""Figures of the Monte Carlo study: metric distributions (CDFs) and the sensitivity ranking."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .base import new_axes

__all__ = ["plot_montecarlo", "plot_montecarlo_bode", "plot_sensitivity"]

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


def plot_montecarlo_bode(study, ax=None) -> Figure:
    """Empirical CDF of the -3 dB bandwidth and of the resonance peak over the samples, one line
    per controller and offset, with ``[uncertainty] min_bandwidth_hz`` as a dashed line (a
    bandwidth above the frequency grid is drawn at the grid's end)."""
    fig, axes = new_axes(ax, nrows=1, ncols=2, figsize=(10.0, 4.0))
    axes = np.atleast_1d(axes).ravel()
    f_max = study.config.tracking.f_max_hz
    p = np.linspace(0.0, 1.0, study.n_samples, endpoint=False) + 0.5 / study.n_samples
    for s, (ctrl, offset) in enumerate(study.bode_labels):
        m = study.bode_metrics[:, s]
        bw = np.where((m[:, 2] == 1.0) & np.isnan(m[:, 0]), f_max, m[:, 0])
        axes[0].step(np.sort(bw), p, where="post", label=f"{ctrl} at {offset:g} Nm")
        axes[1].step(np.sort(m[:, 1]), p, where="post")
    limit = study.config.uncertainty.min_bandwidth_hz
    if limit > 0:
        axes[0].axvline(limit, color="k", ls="--", lw=1, label="yield limit")
    for a, label in zip(axes, ("-3 dB torque bandwidth [Hz]", "resonance peak [dB]"),
                        strict=True):  # fmt: skip
        a.set_xlabel(label)
        a.set_ylabel("fraction of samples")
        a.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Monte Carlo bode study, {study.n_samples} samples "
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
