"""Figures of the datasheet studies: torque-bandwidth map, feasible amplitude, impedance,
limits."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .base import new_axes, plain_log_ticks

__all__ = ["plot_bandwidth_lines", "plot_bandwidth_map", "plot_comparison", "plot_feasible",
           "plot_impedance",
           "plot_limits"]  # fmt: skip


def plot_bandwidth_map(m, ax=None) -> Figure:
    """Heat map of the -3 dB bandwidth [Hz] over preload x amplitude; cells without a bandwidth
    hatched and labelled with the reason's first word."""
    fig, ax = new_axes(ax, figsize=(8.0, 5.0))
    data = np.ma.masked_invalid(m.bandwidth_hz.T)
    im = ax.imshow(
        data,
        origin="lower",
        aspect="auto",
        cmap="viridis",
        extent=(-0.5, m.preloads_Nm.size - 0.5, -0.5, m.amplitudes_Nm.size - 0.5),
    )
    for i in range(m.preloads_Nm.size):
        for j in range(m.amplitudes_Nm.size):
            b = m.bandwidth_hz[i, j]
            if np.isfinite(b):
                text = f"{b:.3g}" + ("*" if m.saturated[i, j] else "")
                ax.text(i, j, text, ha="center", va="center", fontsize=7, color="w")
            else:
                ax.add_patch(_hatch(i, j))
                ax.text(i, j, m.reason[i, j].split(" ")[0][:9], ha="center", va="center",
                        fontsize=6, color="0.3")  # fmt: skip
    ax.set_xticks(range(m.preloads_Nm.size), [f"{t:.3g}" for t in m.preloads_Nm], fontsize=7)
    ax.set_yticks(range(m.amplitudes_Nm.size), [f"{a:.3g}" for a in m.amplitudes_Nm], fontsize=7)
    ax.set_xlabel("preload tau0 [Nm]")
    ax.set_ylabel("amplitude A [Nm]")
    ax.set_title("-3 dB torque bandwidth [Hz] (* current limit reached)", fontsize=10)
    fig.colorbar(im, ax=ax, label="bandwidth [Hz]")
    return fig


def _hatch(i, j):
    from matplotlib.patches import Rectangle

    return Rectangle((i - 0.5, j - 0.5), 1, 1, fill=False, hatch="///", color="0.6", lw=0)


def plot_bandwidth_lines(m, ax=None) -> Figure:
    """Bandwidth [Hz] against amplitude, one line per preload, the small-signal value dashed."""
    fig, ax = new_axes(ax, figsize=(7.5, 4.5))
    colors = [f"C{j % 10}" for j in range(m.preloads_Nm.size)]
    for i, t0 in enumerate(m.preloads_Nm):
        ax.semilogx(m.amplitudes_Nm, m.bandwidth_hz[i], "o-", color=colors[i], ms=3,
                    label=f"{t0:.3g} Nm")  # fmt: skip
        if np.isfinite(m.linearised_hz[i]):
            ax.axhline(m.linearised_hz[i], color=colors[i], ls="--", lw=0.7)
    ax.set_xlabel("amplitude A [Nm]")
    ax.set_ylabel("-3 dB bandwidth [Hz]")
    ax.set_title("bandwidth per preload (dashed: small-signal, linearised)", fontsize=10)
    ax.legend(fontsize=7, ncol=2, title="preload", title_fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    plain_log_ticks(ax)
    return fig


def plot_feasible(s, ax=None) -> Figure:
    """Feasible amplitude [Nm] against frequency per preload (log-log): the feasible line solid,
    the current and voltage bounds thin, the CJT-style line dotted, the resonance marked."""
    fig, ax = new_axes(ax, figsize=(7.5, 4.8))
    for i, t0 in enumerate(s.preloads_Nm):
        c = f"C{i % 10}"
        ax.loglog(s.freqs_hz, s.feasible[i], color=c, lw=1.8, label=f"{t0:.3g} Nm")
        if s.current_bound is not None:
            ax.loglog(s.freqs_hz, s.current_bound[i], color=c, lw=0.7, ls="-.")
        if s.voltage_bound is not None:
            ax.loglog(s.freqs_hz, s.voltage_bound[i], color=c, lw=0.7, ls="--")
        if s.cjt is not None:
            ax.loglog(s.freqs_hz, s.cjt[i], color=c, lw=0.9, ls=":")
        ax.axvline(s.resonance_hz[i], color=c, lw=0.5, alpha=0.6)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("torque amplitude [Nm]")
    ax.set_title("feasible amplitude (solid); current -. voltage -- bounds; CJT-style line :; "
                 "| locked-output resonance", fontsize=8)  # fmt: skip
    ax.legend(fontsize=7, title="preload", title_fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    plain_log_ticks(ax, y=True)
    return fig


def plot_impedance(z, ax=None) -> Figure:
    """|Z|, its phase and Re Z against frequency per preload, continuous (solid) and sampled
    (dashed)."""
    fig, (a1, a3, a2) = new_axes(ax, nrows=3, figsize=(7.5, 8.0), sharex=True)
    for i, t0 in enumerate(z.preloads_Nm):
        c = f"C{i % 10}"
        a1.loglog(z.freqs_hz, np.abs(z.Z_continuous[i]), color=c, label=f"{t0:.3g} Nm")
        a1.loglog(z.freqs_hz, np.abs(z.Z_sampled[i]), color=c, ls="--")
        a3.semilogx(z.freqs_hz, np.degrees(np.angle(z.Z_continuous[i])), color=c)
        a3.semilogx(z.freqs_hz, np.degrees(np.angle(z.Z_sampled[i])), color=c, ls="--")
        a2.semilogx(z.freqs_hz, z.Z_continuous[i].real, color=c)
        a2.semilogx(z.freqs_hz, z.Z_sampled[i].real, color=c, ls="--")
    a2.axhline(0.0, color="k", lw=0.8)
    for y in (-90.0, 90.0):
        a3.axhline(y, color="0.6", lw=0.6, ls=":")
    a1.set_ylabel("|Z| [Nm s/rad]")
    a3.set_ylabel("phase of Z [deg]")
    a3.set_ylim(-180, 180)
    a2.set_ylabel("Re Z [Nm s/rad]")
    a2.set_yscale("symlog", linthresh=1e-3)
    a2.set_xlabel("frequency [Hz]")
    a1.set_title(f"output impedance at constant tau_ref (dashed: sampled at {z.rate_hz:g} Hz); "
                 "|phase| > 90 deg, Re Z < 0: not passive", fontsize=9)  # fmt: skip
    a1.legend(fontsize=7, title="preload", title_fontsize=7)
    plain_log_ticks(a1, y=True)
    plain_log_ticks([a3, a2])
    plain_log_ticks(a2, x=False, y=True)  # symlog
    return fig


def plot_limits(lim, ax=None) -> Figure:
    """Torque-speed envelope (when motor data is given), spring energy and stiffness vs torque."""
    fig, axes = new_axes(ax, ncols=3, figsize=(11.0, 3.8))
    a0, a1, a2 = axes
    if lim.speeds_rad_s is not None:
        a0.plot(lim.speeds_rad_s, lim.peak_envelope_Nm, label="peak current")
        if lim.rated_envelope_Nm is not None:
            a0.plot(lim.speeds_rad_s, lim.rated_envelope_Nm, label="continuous (rated)")
        a0.legend(fontsize=7)
    else:
        a0.text(0.5, 0.5, "left out:\nno [motor] data", ha="center", va="center",
                transform=a0.transAxes)  # fmt: skip
    a0.set_xlabel("output speed [rad/s]")
    a0.set_ylabel("output torque [Nm]")
    a0.set_title("torque-speed envelope at V_bus", fontsize=9)
    a1.plot(lim.tau_Nm, lim.energy_J)
    a1.set_xlabel("spring torque [Nm]")
    a1.set_ylabel("stored energy [J]")
    a1.set_title("spring energy", fontsize=9)
    a2.plot(lim.tau_Nm, lim.stiffness_Nm_per_rad)
    a2.set_xlabel("spring torque [Nm]")
    a2.set_ylabel("stiffness [Nm/rad]")
    a2.set_title("stiffness vs torque", fontsize=9)
    return fig


def plot_comparison(cmp) -> list[Figure]:
    """Designs on shared axes: bandwidth vs preload (small-signal dashed, the map's smallest
    amplitude solid), feasible amplitude vs frequency at the preload nearest 0, stiffness vs
    torque."""
    fig1, ax = new_axes(figsize=(7.5, 4.5))
    fig2, ax2 = new_axes(figsize=(7.5, 4.5))
    fig3, ax3 = new_axes(figsize=(7.5, 4.5))
    for j, (name, res) in enumerate(zip(cmp.names, cmp.results, strict=True)):
        c = f"C{j % 10}"
        tb = res["torque_bandwidth"]
        ax.plot(tb.preloads_Nm, tb.bandwidth_hz[:, 0], "o-", color=c, ms=3,
                label=f"{name} (A = {tb.amplitudes_Nm[0]:.3g} Nm)")  # fmt: skip
        ax.plot(tb.preloads_Nm, tb.linearised_hz, "--", color=c, lw=0.9)
        fe = res["feasible"]
        i = int(np.argmin(np.abs(fe.preloads_Nm)))
        ax2.loglog(fe.freqs_hz, fe.feasible[i], color=c,
                   label=f"{name} (preload {fe.preloads_Nm[i]:.3g} Nm)")  # fmt: skip
        lim = res["limits"]
        ax3.plot(lim.tau_Nm, lim.stiffness_Nm_per_rad, color=c, label=name)
    ax.set_xlabel("preload [Nm]")
    ax.set_ylabel("-3 dB torque bandwidth [Hz]")
    ax.set_title("bandwidth vs preload (dashed: small-signal)", fontsize=10)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    ax2.set_xlabel("frequency [Hz]")
    ax2.set_ylabel("feasible torque amplitude [Nm]")
    ax2.set_title("feasible amplitude vs frequency", fontsize=10)
    ax2.legend(fontsize=7)
    ax2.grid(True, which="both", alpha=0.3)
    ax3.set_xlabel("spring torque [Nm]")
    ax3.set_ylabel("stiffness [Nm/rad]")
    ax3.set_yscale("log")
    ax3.set_title("stiffness vs torque", fontsize=10)
    ax3.legend(fontsize=7)
    plain_log_ticks(ax2, y=True)
    plain_log_ticks(ax3, x=False, y=True)
    return [fig1, fig2, fig3]
