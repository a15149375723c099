"""Figures of the gain schedule."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = ["plot_gains"]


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
        fig = Figure(figsize=(7.0, 6.5), layout="constrained")
        ratios = [1.0, 1.4, 0.7] if fit is not None else [1.0, 1.4]
        axes = fig.subplots(len(ratios), 1, sharex=True, height_ratios=ratios)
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
