"""Figures of the simulation studies, in the style of the paper's Sec. V figures.

Step responses per torque region (one panel per level, controllers overlaid, reference dashed);
Bode magnitude and phase of the tracking study (one colour per plant, one line style per offset,
linearised loops dotted, -3 dB line); torque error amplitude over frequency (transparency).
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .base import new_axes

__all__ = [
    "plot_simulation",
    "plot_step_study",
    "plot_tracking_study",
    "plot_transparency_study",
]

_CTRL_STYLE = {
    "gs": {"color": "C0", "label": "GS"},
    "low": {"color": "C2", "label": "low (k = 30)"},
    "high": {"color": "C3", "label": "high (k = 300)"},
}
_PLANT_COLOR = {"nonlinear": "C0"}
_OFFSET_STYLE = ("-", "--", "-.", ":")


def _plant_color(name: str, index: int) -> str:
    return _PLANT_COLOR.get(name, f"C{index + 1}")


def plot_simulation(result, *, ax: Axes | None = None) -> Figure:
    """Torque (solid) and reference (dashed) of every scenario of a :class:`SimulationResult`."""
    fig, ax = new_axes(ax)
    for j in range(result.n_scenarios):
        (line,) = ax.plot(result.t[j], result.tau[j], lw=1.2, label=result.labels[j])
        ax.plot(result.t[j], result.tau_ref[j], ls="--", lw=0.8, color=line.get_color())
    ax.set_xlabel("time [s]")
    ax.set_ylabel("torque [Nm]")
    ax.grid(True, alpha=0.3)
    if result.n_scenarios <= 12:
        ax.legend(loc="best", fontsize="small")
    ax.set_title(f"Simulation ({result.message})")
    return fig


def plot_step_study(study, *, ax=None) -> Figure:
    """Step responses per level: one panel per (from, to) pair, the controllers overlaid.

    Parameters
    ----------
    study : StepStudy
    ax : sequence of Axes, optional
        One axes per level; a new figure when omitted.
    """
    levels = list(dict.fromkeys(zip(study.tau_from.tolist(), study.tau_to.tolist(), strict=True)))
    if ax is None:
        fig, axes = new_axes(ncols=len(levels), figsize=(4.0 * len(levels), 3.8))
        axes = np.atleast_1d(axes)
    else:
        axes = np.atleast_1d(ax)
        fig = axes[0].figure
    sim = study.simulation
    for a, (lo, hi) in zip(axes, levels, strict=True):
        for j, name in enumerate(study.controller):
            if (study.tau_from[j], study.tau_to[j]) != (lo, hi):
                continue
            style = dict(_CTRL_STYLE.get(name, {"label": name}))
            if not study.stable[j]:
                style["label"] = f"{style['label']} (unstable)"
            a.plot(sim.t[j] - study.t_step, sim.tau[j], lw=1.4, **style)
        j0 = next(
            j
            for j in range(len(study.controller))
            if (study.tau_from[j], study.tau_to[j]) == (lo, hi)
        )
        a.plot(sim.t[j0] - study.t_step, sim.tau_ref[j0], "k--", lw=0.9, label="reference")
        span = hi - lo
        a.set_ylim(min(lo, hi) - 0.25 * abs(span), max(lo, hi) + 0.6 * abs(span))
        a.set_xlim(-0.02, min(0.3, sim.t[j0, -1] - study.t_step))
        a.set_title(f"{lo:g} -> {hi:g} Nm")
        a.set_xlabel("time after step [s]")
        a.grid(True, alpha=0.3)
    axes[0].set_ylabel("output torque [Nm]")
    axes[0].legend(loc="lower right", fontsize="small")
    return fig


def plot_tracking_study(study, *, ax=None) -> Figure:
    """Bode magnitude [dB] and phase [deg] of the tracking study.

    Parameters
    ----------
    study : TrackingStudy
    ax : pair of Axes, optional
        Magnitude and phase axes; a new figure when omitted.
    """
    if ax is None:
        fig, (am, ap) = new_axes(nrows=2, sharex=True, figsize=(7.5, 6.0))
    else:
        am, ap = ax
        fig = am.figure
    f = study.freqs_hz
    for i, plant in enumerate(study.plants):
        color = _plant_color(plant, i)
        for j, off in enumerate(study.offsets):
            ls = _OFFSET_STYLE[j % len(_OFFSET_STYLE)]
            bw = study.bandwidth_hz[i, j]
            label = f"{plant}, {off:g} Nm (BW {bw:.3g} Hz)"
            am.semilogx(f, 20 * np.log10(study.gain[i, j]), color=color, ls=ls, lw=1.5, label=label)
            ap.semilogx(f, study.phase_deg[i, j], color=color, ls=ls, lw=1.5)
            lin = study.linearised_response[i, j]
            am.semilogx(f, 20 * np.log10(np.abs(lin)), color=color, ls=":", lw=0.8)
    am.axhline(-3.0, color="0.4", lw=0.8, ls="--")
    am.set_ylabel("magnitude [dB]")
    am.set_title("Torque tracking (dotted: linearised closed loop)")
    am.grid(True, which="both", alpha=0.3)
    am.legend(loc="lower left", fontsize="x-small")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [Hz]")
    ap.grid(True, which="both", alpha=0.3)
    return fig


def plot_transparency_study(study, *, ax: Axes | None = None) -> Figure:
    """Torque error amplitude [Nm] over the frequency of the imposed output velocity."""
    fig, ax = new_axes(ax)
    for i, plant in enumerate(study.plants):
        color = _plant_color(plant, i)
        for j, ref in enumerate(study.tau_refs):
            ls = _OFFSET_STYLE[j % len(_OFFSET_STYLE)]
            ax.loglog(
                study.freqs_hz,
                study.error_amp[i, j],
                color=color,
                ls=ls,
                lw=1.5,
                marker=".",
                label=f"{plant}, tau_ref = {ref:g} Nm",
            )
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("torque error amplitude [Nm]")
    ax.set_title(f"Transparency (output velocity amplitude {study.velocity_amplitude:g} rad/s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig
