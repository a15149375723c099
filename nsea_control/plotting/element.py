"""Figures of the magnet element: curves, force, slice vs 3-D, measured fit, design space."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from .base import new_axes, plain_log_ticks

__all__ = [
    "plot_beta_max",
    "plot_element",
    "plot_force_curve",
    "plot_measured_fit",
    "plot_n_study",
    "plot_r2_study",
    "plot_slice_vs_3d",
]


def _pair(ax, figsize=(7.0, 6.0)):
    if ax is None:
        fig, (a1, a2) = new_axes(nrows=2, sharex=True, figsize=figsize)
        return fig, a1, a2
    a1, a2 = ax
    return a1.figure, a1, a2


def plot_element(metrics, *, ax=None, label: str | None = None) -> Figure:
    """Torque and stiffness of an element over deflection (``ElementMetrics``).

    Parameters
    ----------
    metrics : ElementMetrics
    ax : pair of Axes, optional
        Axes for torque and stiffness; a new figure when omitted.
    label : str, optional
        Legend label of the curves.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, a1, a2 = _pair(ax)
    deg = np.degrees(metrics.alpha)
    a1.plot(deg, metrics.tau, lw=2, label=label)
    a1.set_ylabel("torque [Nm]")
    a1.grid(True, alpha=0.3)
    a1.set_title(
        f"{metrics.geometry.get('shape', '')} element: peak {metrics.peak_torque:.3g} Nm, "
        f"k0 {metrics.k0:.3g} Nm/rad"
    )
    a2.plot(deg, metrics.k, lw=2, label=label)
    am = metrics.alpha_max_deg - 0.5
    a2.plot([am, -am], [metrics.k_max] * 2, "kx", label=f"k_max {metrics.k_max:.3g} Nm/rad")
    top = 1.3 * metrics.k_max
    a2.set_ylim(0, top)
    a2.set_ylabel("stiffness [Nm/rad]")
    a2.set_xlabel("deflection alpha [deg]")
    a2.grid(True, alpha=0.3)
    a2.legend(loc="upper center", fontsize="small")
    if label:
        a1.legend(loc="best", fontsize="small")
    return fig


def plot_force_curve(curve, *, ax=None) -> Figure:
    """Pair force over gap (``ForceCurve``)."""
    fig, ax = new_axes(ax)
    ax.plot(curve.d * 1e3, curve.F, lw=2, label=f"{curve.source} (scale {curve.scale:.3g})")
    ax.set_xlabel("gap d [mm]")
    ax.set_ylabel("repelling force F [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return fig


def plot_slice_vs_3d(result, *, ax=None) -> Figure:
    """3-D and slice-model torque over deflection, and their difference (``Element3DResult``)."""
    fig, a1, a2 = _pair(ax)
    deg = np.degrees(result.alpha)
    a1.plot(deg, result.tau_slice, lw=2, label="slice model (eqs 4-6)")
    a1.plot(deg, result.tau_3d, "o", ms=4, label=f"3-D ({result.engine})")
    a1.set_ylabel("torque [Nm]")
    a1.grid(True, alpha=0.3)
    a1.legend(loc="best")
    a1.set_title(
        f"slice vs 3-D: max difference {100 * result.max_rel_diff:.2g} % of peak at "
        f"{math.degrees(result.alpha_worst):.3g} deg"
    )
    a2.plot(deg, 100 * result.rel_diff, "o-", ms=3)
    a2.set_ylabel("(3-D - slice) / peak [%]")
    a2.set_xlabel("deflection alpha [deg]")
    a2.grid(True, alpha=0.3)
    return fig


def plot_measured_fit(fit, *, model=None, ax=None) -> Figure:
    """Measured static characterisation, the odd polynomial fit, and a model's prediction."""
    fig, a1, a2 = _pair(ax)
    a = np.linspace(-fit.alpha_max, fit.alpha_max, 401)
    p = fit.profile
    a1.plot(np.degrees(fit.alpha), fit.tau, "o", ms=4, label="measured")
    a1.plot(
        np.degrees(a), p.tau(a), lw=2, label=f"odd fit (rms residual {fit.residual_rms:.2g} Nm)"
    )
    a2.plot(np.degrees(a), p.k(a), lw=2, label="fit")
    if model is not None:
        am = min(fit.alpha_max, model.alpha_max - model.k_peak_margin)
        b = np.linspace(-am, am, 401)
        a1.plot(np.degrees(b), model.tau(b), "k--", lw=1.3, label="model")
        a2.plot(np.degrees(b), model.k(b), "k--", lw=1.3, label="model")
    a1.set_ylabel("torque [Nm]")
    a2.set_ylabel("stiffness [Nm/rad]")
    a2.set_xlabel("deflection alpha [deg]")
    for x in (a1, a2):
        x.grid(True, alpha=0.3)
        x.legend(loc="best", fontsize="small")
    a1.set_title("Static characterisation")
    return fig


def plot_beta_max(study, *, ax=None) -> Figure:
    """Magnet angle ``beta_max`` over ``alpha_max`` for several N (eq 1)."""
    fig, ax = new_axes(ax)
    for N, b in zip(study.N, study.beta_max, strict=True):
        ax.plot(np.degrees(study.alpha_max), np.degrees(b), lw=2, label=f"N = {N}")
    ax.set_xlabel("alpha_max [deg]")
    ax.set_ylabel("beta_max [deg]")
    ax.set_title("Angle per magnet, eq 1: beta_max = 180/N - alpha_max")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return fig


def plot_n_study(study, *, ax=None) -> Figure:
    """Torque and stiffness over deflection for each N."""
    fig, a1, a2 = _pair(ax)
    top, bottom = 0.0, np.inf
    for N, m in zip(study.N, study.metrics, strict=True):
        deg = np.degrees(m.alpha)
        a1.plot(deg, m.tau, lw=2, label=f"N = {N}")
        a2.plot(deg, m.k, lw=2, label=f"N = {N}")
        top, bottom = max(top, m.k_max), min(bottom, m.k0)
    a1.set_ylabel("torque [Nm]")
    a2.set_ylabel("stiffness [Nm/rad] (log)")
    a2.set_yscale("log")
    plain_log_ticks(a2, x=False, y=True)
    a2.set_ylim(0.5 * bottom, 2.0 * top)
    a2.set_xlabel("deflection alpha [deg]")
    a1.set_title(study.description, fontsize="small")
    for x in (a1, a2):
        x.grid(True, alpha=0.3)
        x.legend(loc="best", fontsize="small")
    return fig


def plot_r2_study(study, *, shape: str = "box", ax=None) -> Figure:
    """Magnet volume, peak torque, k0 and densities over R2 for one magnet shape."""
    table = study.box if shape == "box" else study.arc
    if ax is None:
        fig, axes = new_axes(nrows=2, ncols=2, figsize=(9.0, 6.5), sharex=True)
        axes = axes.ravel()
    else:
        axes = np.ravel(ax)
        fig = axes[0].figure
    R2 = table["R2_mm"]
    panels = (
        ("magnet_volume_mm3", "magnet volume (one) [mm^3]"),
        ("tau_max_Nm", "peak torque [Nm]"),
        ("k0_Nm_per_rad", "k0 [Nm/rad]"),
        (("tau_density_Nm_per_mm3", "k_density_Nm_per_rad_mm3"), "density per mm^3"),
    )
    for axis, (key, label) in zip(axes, panels, strict=False):
        if isinstance(key, tuple):
            axis.plot(R2, table[key[0]], "o-", label="torque [Nm/mm^3]")
            axis.plot(R2, table[key[1]], "s-", label="stiffness [Nm/(rad mm^3)]")
            axis.legend(loc="best", fontsize="small")
        else:
            axis.plot(R2, table[key], "o-")
        axis.set_ylabel(label)
        axis.grid(True, alpha=0.3)
    for axis in axes[-2:]:
        axis.set_xlabel("R2 [mm]")
    fig.suptitle(f"{shape} magnets: {study.description}", fontsize="small")
    return fig
