"""Figures of the simulation studies, in the style of the paper's Sec. V figures.

Step responses per torque region (one panel per level, controllers overlaid, reference dashed);
Bode magnitude and phase of the tracking study (one column per offset, one colour per plant,
linearised loops dotted, -3 dB line); torque error amplitude over frequency (transparency, one
panel per torque reference).
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .base import new_axes, new_figure, plain_log_ticks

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
            if study.status[j] != "ok":
                style["label"] = f"{style['label']} ({study.status[j]})"
            tau = sim.tau[j]
            if sim.hit_range_limit[j]:
                tau = np.where(sim.t[j] > sim.t_range_limit[j], np.nan, tau)  # after contact
            a.plot(sim.t[j] - study.t_step, tau, lw=1.4, **style)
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
        a.set_ylabel("output torque [Nm]")
        a.grid(True, alpha=0.3)
    axes[0].legend(loc="lower right", fontsize="small")
    return fig


def _plant_label(plant: str) -> str:
    return {
        "nonlinear": "non-linear, GS",
        "linear_k30": "linear SEA k = 30",
        "linear_k300": "linear SEA k = 300",
        "nonlinear_gs": "non-linear, GS continuous design, sampled",
        "nonlinear_gs_d": "non-linear, GS discrete design",
    }.get(plant, plant)


def _panel_grid(ax, nrows: int, ncols: int, figsize, *, sharey: str | bool = False):
    if ax is None:
        return new_figure(nrows, ncols, figsize, sharex=True, sharey=sharey, squeeze=False)
    axes = np.asarray(ax, dtype=object).reshape(nrows, ncols)
    return axes[0, 0].figure, axes


def plot_tracking_study(study, *, ax=None) -> Figure:
    """Bode magnitude [dB] and phase [deg] of the tracking study, one column per torque offset.

    Each column overlays the plants (non-linear with the scheduled controller, linear SEAs),
    their linearised closed loops dotted, the -3 dB line dashed and each bandwidth marked.

    Parameters
    ----------
    study : TrackingStudy
    ax : array of Axes, shape (2, n_offsets), optional
        Magnitude (row 0) and phase (row 1) axes per offset; a new figure when omitted.
    """
    n_off = len(study.offsets)
    fig, axes = _panel_grid(ax, 2, n_off, (4.6 * n_off + 0.8, 6.0), sharey="row")
    f = study.freqs_hz
    for j, off in enumerate(study.offsets):
        am, ap = axes[0, j], axes[1, j]
        for i, plant in enumerate(study.plants):
            color = _plant_color(plant, i)
            bw = study.bandwidth_hz[i, j]
            label = f"{_plant_label(plant)} (BW {bw:.3g} Hz)"
            z = 3 if plant == "nonlinear" else 2
            am.semilogx(
                f, 20 * np.log10(study.gain[i, j]), color=color, lw=1.6, label=label, zorder=z
            )
            ap.semilogx(f, study.phase_deg[i, j], color=color, lw=1.6, zorder=z)
            lin = study.linearised_response[i, j]
            am.semilogx(f, 20 * np.log10(np.abs(lin)), color=color, ls=":", lw=1.0)
            ap.semilogx(f, np.degrees(np.unwrap(np.angle(lin))), color=color, ls=":", lw=1.0)
            if np.isfinite(bw):
                am.plot([bw], [-3.0], marker="o", ms=4, color=color)
        am.axhline(-3.0, color="0.4", lw=0.8, ls="--")
        am.set_title(f"offset {off:g} Nm, amplitude {study.amplitude:g} Nm")
        am.grid(True, which="both", alpha=0.3)
        am.legend(loc="lower left", fontsize="x-small")
        ap.set_xlabel("frequency [Hz]")
        ap.grid(True, which="both", alpha=0.3)
    plain_log_ticks(axes)
    axes[0, 0].set_ylabel("magnitude [dB]")
    axes[1, 0].set_ylabel("phase [deg]")
    fig.suptitle("Torque tracking (solid: non-linear simulation, dotted: linearised closed loop)")
    return fig


def plot_transparency_study(study, *, ax=None) -> Figure:
    """Torque error amplitude [Nm] over the frequency of the imposed output motion, one panel
    per torque reference, the plants overlaid.

    Parameters
    ----------
    study : TransparencyStudy
    ax : sequence of Axes, one per torque reference, optional
    """
    n_ref = len(study.tau_refs)
    fig, axes = _panel_grid(ax, 1, n_ref, (4.6 * n_ref + 0.8, 4.2), sharey=True)
    for j, ref in enumerate(study.tau_refs):
        a = axes[0, j]
        for i, plant in enumerate(study.plants):
            a.loglog(
                study.freqs_hz,
                study.error_amp[i, j],
                color=_plant_color(plant, i),
                lw=1.5,
                marker=".",
                label=_plant_label(plant),
            )
        a.set_title(f"tau_ref = {ref:g} Nm")
        a.set_xlabel("frequency [Hz]")
        a.grid(True, which="both", alpha=0.3)
        a.legend(loc="best", fontsize="small")
    plain_log_ticks(axes, y=True)
    axes[0, 0].set_ylabel("torque error amplitude [Nm]")
    fig.suptitle(
        f"Transparency: imposed output velocity amplitude {study.velocity_amplitude:g} "
        "rad/s (lower is more transparent)"
    )
    return fig
