"""Figures of the gain schedule."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .base import new_figure

__all__ = ["plot_discrete_gains", "plot_gains"]


def plot_gains(sweep, *, fit=None, ax: Axes | Sequence[Axes] | None = None) -> Figure:
    """N1 and N2 of an LQR sweep over stiffness, with the fitted N2 law dashed.

    Parameters
    ----------
    sweep : LQRSweep
    fit : ScheduleFit, optional
        Drawn dashed over N2, its worst relative error in the legend.
    ax : sequence of 2 or 3 Axes, optional
        Axes for N1, N2 and (with a fit) the fit's relative error; new figure when omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    ax3 = None
    if ax is None:
        ratios = [1.0, 1.4, 0.7] if fit is not None else [1.0, 1.4]
        fig, axes = new_figure(len(ratios), 1, (7.0, 6.5), sharex=True, height_ratios=ratios)
        ax1, ax2 = axes[:2]
        ax3 = axes[2] if fit is not None else None
    else:
        ax1, ax2, *rest = ax
        ax3 = rest[0] if rest else None
        fig = ax1.figure
    unit = "A" if sweep.input == "current" else "Nm"
    ax1.plot(sweep.k, sweep.N1, color="C0", lw=2, label="N1 (LQR)")
    ax1.set_ylabel(f"N1 [{unit}/Nm]")
    ax1.axhline(sweep.N_FF, color="C3", ls=":", label=f"N_FF = {sweep.N_FF:.4g} {unit}/Nm")
    ax1.legend(loc="best")
    ax1.grid(True, alpha=0.3)
    ax1.set_title(f"Gain schedule ({sweep.engine} LQR, {sweep.k.size} points)")
    ax2.plot(sweep.k, sweep.N2, color="C1", lw=2, label="N2 (LQR)")
    if fit is not None:
        k_dense = np.linspace(sweep.k[0], sweep.k[-1], 400)
        ax2.plot(
            k_dense,
            fit(k_dense),
            "k--",
            lw=1.3,
            label=f"{fit.form} fit (max rel. error {100 * fit.max_rel_error:.2g} %)",
        )
    ax2.set_ylabel(f"N2 [{unit} s/Nm]")
    ax2.legend(loc="best")
    ax2.grid(True, alpha=0.3)
    (ax3 or ax2).set_xlabel("stiffness k [Nm/rad]")
    if ax3 is not None and fit is not None:
        ax3.plot(sweep.k, 100 * (fit(sweep.k) / sweep.N2 - 1), "k.-", ms=3, lw=0.8)
        ax3.axhline(0, color="0.5", lw=0.8)
        ax3.set_ylabel("fit error [%]")
        ax3.grid(True, alpha=0.3)
    return fig


def plot_discrete_gains(
    sweep, *, continuous=None, fits=None, ax: Axes | Sequence[Axes] | None = None
) -> Figure:
    """N1d, N2d (and N_ud with delay) of a discrete LQR sweep over stiffness.

    Parameters
    ----------
    sweep : DiscreteLQRSweep
    continuous : LQRSweep, optional
        The continuous design, drawn dotted for comparison.
    fits : dict of str to GainFit, optional
        Laws of the gains (``{"N1d": fit, ...}``), drawn dashed, with a last panel of their
        relative errors on the grid.
    ax : sequence of Axes, optional
        One per gain (2, 3 with delay), and one more for the errors with ``fits``; new figure
        when omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n_gains = 3 if sweep.delay else 2
    n_panels = n_gains + (1 if fits else 0)
    if ax is None:
        fig, axes = new_figure(n_panels, 1, (7.0, 2.6 * n_panels + 1.0), sharex=True,
                               squeeze=False)  # fmt: skip
        axes = list(axes[:, 0])
    else:
        axes = list(ax)
        fig = axes[0].figure
    unit = "A" if sweep.input == "current" else "Nm"
    delay = ", 1-sample delay" if sweep.delay else ""
    panels = [
        ("N1d", sweep.N1d, f"N1d [{unit}/Nm]", "N1"),
        ("N2d", sweep.N2d, f"N2d [{unit} s/Nm]", "N2"),
    ]
    if sweep.delay:
        panels.append(("N_ud", sweep.N_ud, "N_ud [-]", None))
    k_dense = np.linspace(sweep.k[0], sweep.k[-1], 400)
    for axis, (label, values, ylabel, cont) in zip(axes, panels, strict=False):
        axis.plot(sweep.k, values, lw=2, label=f"{label} ({sweep.method}, {sweep.rate_hz:g} Hz)")
        if fits and label in fits:
            fit = fits[label]
            text = f"{fit.form} law (max rel. error {100 * fit.max_rel_error:.2g} %)"
            axis.plot(k_dense, fit(k_dense), "k--", lw=1.3, label=text)
        if continuous is not None and cont is not None:
            axis.plot(continuous.k, getattr(continuous, cont), ":", color="0.45", lw=1.2,
                      label=f"{cont} (continuous)")  # fmt: skip
        axis.set_ylabel(ylabel)
        axis.grid(True, alpha=0.3)
        axis.legend(loc="best")
    if fits:
        err_ax = axes[n_gains]
        for label, values, _, _ in panels:
            if label in fits:
                err_ax.plot(sweep.k, 100 * (fits[label](sweep.k) / values - 1), ".-", ms=3,
                            lw=0.8, label=label)  # fmt: skip
        err_ax.axhline(0, color="0.5", lw=0.8)
        err_ax.set_ylabel("law error [%]")
        err_ax.grid(True, alpha=0.3)
        err_ax.legend(loc="best")
    axes[0].set_title(f"Discrete gain schedule ({sweep.k.size} points{delay})")
    axes[n_panels - 1].set_xlabel("stiffness k [Nm/rad]")
    return fig
