"""Figures of the gain schedule."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .base import new_axes

__all__ = ["plot_gains"]


def plot_gains(sweep, *, fit=None, ax: Axes | Sequence[Axes] | None = None) -> Figure:
    """N1 and N2 of an LQR sweep over stiffness, with the fitted N2 law dashed.

    Parameters
    ----------
    sweep : LQRSweep
    fit : ScheduleFit, optional
        Drawn dashed over N2, its worst relative error in the legend.
    ax : pair of Axes, optional
        Axes for N1 and N2; new figure when omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if ax is None:
        fig, (ax1, ax2) = new_axes(nrows=2, sharex=True, figsize=(7.0, 5.5))
    else:
        ax1, ax2 = ax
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
    ax2.set_xlabel("stiffness k [Nm/rad]")
    ax2.set_ylabel(f"N2 [{unit} s/Nm]")
    ax2.legend(loc="best")
    ax2.grid(True, alpha=0.3)
    return fig
