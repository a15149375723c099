"""Figure of the software-in-the-loop comparison: step responses with the C and the Python
controller, and their difference."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .base import new_axes, plain_log_ticks

__all__ = ["plot_sil"]


def plot_sil(study, ax=None) -> Figure:
    """Top: the step responses with the C controller (solid) and the Python one (dashed);
    bottom: ``|tau_C - tau_py|`` [Nm] on a log axis with the tolerance."""
    fig, axes = new_axes(ax, nrows=2, figsize=(7.5, 6.0), sharex=True)
    top, bottom = axes
    if study.step is None:
        top.text(0.5, 0.5, "no step study in this comparison", ha="center", transform=top.transAxes)
        return fig
    py, c = study.step
    t = py.simulation.t
    floor = 1e-18
    for j, name in enumerate(py.controller):
        label = f"{name} {py.tau_from[j]:g}->{py.tau_to[j]:g} Nm"
        (line,) = top.plot(t[j], c.simulation.tau[j], lw=1.2, label=label)
        top.plot(t[j], py.simulation.tau[j], ls="--", lw=0.9, color=line.get_color())
        d = np.abs(c.simulation.tau[j] - py.simulation.tau[j])
        bottom.semilogy(t[j], np.maximum(d, floor), lw=0.9, color=line.get_color())
    tol = study.records[0].tolerance_Nm
    bottom.axhline(tol, color="k", ls=":", lw=1.0, label=f"tolerance {tol:.3g} Nm")
    top.set_ylabel("output torque [Nm]")
    top.set_title(f"C controller ({study.real}, solid) vs Python (dashed) in the loop")
    top.legend(fontsize=7, ncol=3)
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("|tau_C - tau_Python| [Nm]")
    bottom.legend(fontsize=8, loc="lower right")
    plain_log_ticks(bottom, x=False, y=True)
    return fig
