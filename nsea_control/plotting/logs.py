"""Figures of a measured log (``nsea analyze``): the response with its tests marked, the
frequency response read from it with its coherence, the transparency error, and the overlay of
the model's prediction on the measurement."""

from __future__ import annotations

import matplotlib as mpl
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullLocator

from .base import new_figure, plain_number

__all__ = [
    "plot_log_bode",
    "plot_log_overlay",
    "plot_log_response",
    "plot_log_transparency",
]

_KIND_COLOR = {"step": "C0", "sine": "C1", "chirp": "C2", "transparency": "C4"}
_MAX_POINTS = 2000
"""Samples drawn per line at most: longer records are drawn as the min/max envelope of
``_MAX_POINTS // 2`` blocks, about one per pixel column of a 9-inch figure at 130 dpi."""


def _nm(value: float) -> str:
    return f"{round(float(value), 3) + 0.0:g}"


def _axes(ax, *, nrows=1, ncols=1, figsize=(7.0, 4.5), sharex=False, margins=None):
    """The given axes and their figure, or a new figure laid out by fixed margins
    (:func:`~nsea_control.plotting.base.new_figure`)."""
    if ax is not None:
        return np.atleast_1d(ax).ravel()[0].figure, ax
    return new_figure(nrows, ncols, figsize, sharex=sharex, margins=margins)


def _title(ax, text: str, **kw) -> None:
    """``ax.set_title`` at its default place, fixed: an automatic title is moved above any
    tick labels on top at every draw, which lays out every tick of the axes once more (these
    axes have none on top, so the title stays where it is)."""
    ax.set_title(text, y=1.0, **kw)


def _log_grid(axes, *, y: bool = False) -> None:
    """Grid of log axes (x, and y with ``y``): major ticks labelled as plain numbers (1, 10,
    100; 0.01, 0.1), and the minor grid (2..9 of each decade) as one line collection per axes
    instead of minor ticks. Call it once the data is drawn (it reads the limits).

    The default 10^x labels are mathtext, whose parser alone costs a large part of drawing a
    figure; a minor tick is five artists laid out and drawn one by one, a hundred of them in a
    Bode figure (a quarter of its drawing time). The minor grid looks the same without its
    tick marks.
    """
    style = {"colors": mpl.rcParams["grid.color"], "linewidths": mpl.rcParams["grid.linewidth"],
             "linestyles": mpl.rcParams["grid.linestyle"], "alpha": 0.3,
             "zorder": 1.5}  # fmt: skip
    for a in np.atleast_1d(axes).ravel():
        a.grid(True, alpha=0.3)
        for which in ("x", "y") if y else ("x",):
            axis = a.xaxis if which == "x" else a.yaxis
            axis.set_major_formatter(FuncFormatter(plain_number))
            axis.set_minor_locator(NullLocator())
            lo, hi = sorted(a.get_xlim() if which == "x" else a.get_ylim())
            decades = np.arange(np.floor(np.log10(lo)), np.ceil(np.log10(hi)) + 1)
            minor = (np.arange(2, 10)[None, :] * 10.0 ** decades[:, None]).ravel()
            minor = minor[(minor > lo) & (minor < hi)]
            ends = np.zeros((minor.size, 2, 2))
            ends[:, :, 0 if which == "x" else 1] = minor[:, None]
            ends[:, 1, 1 if which == "x" else 0] = 1.0
            transform = a.get_xaxis_transform() if which == "x" else a.get_yaxis_transform()
            a.add_collection(LineCollection(ends, transform=transform, **style), autolim=False)


def _envelope(t: np.ndarray, y: np.ndarray, n_max: int = _MAX_POINTS):
    """``(t, lo, hi)`` of blocks of samples (every sample when few), for a fast long plot."""
    if t.size <= n_max:
        return t, y, y
    k = int(np.ceil(t.size / (n_max // 2)))
    m = (t.size // k) * k
    tb = t[:m].reshape(-1, k)[:, 0]
    yb = y[:m].reshape(-1, k)
    return tb, yb.min(axis=1), yb.max(axis=1)


def _spans(t: np.ndarray, tests, n_max: int = _MAX_POINTS) -> list[tuple[float, float]]:
    """``(start, width)`` [s] of the stretches of time covered by ``tests``' windows, windows
    closer than a drawing block (:func:`_envelope`) merged into one stretch (a few rectangles
    to shade, whatever the count)."""
    if not tests:
        return []
    order = sorted((x.i_start, x.i_end) for x in tests)
    gap = int(np.ceil(t.size / (n_max // 2)))  # samples per drawing block
    merged = [list(order[0])]
    for i0, i1 in order[1:]:
        if i0 <= merged[-1][1] + gap:
            merged[-1][1] = max(merged[-1][1], i1)
        else:
            merged.append([i0, i1])
    last = t.size - 1
    return [(float(t[i0]), float(t[min(i1, last)] - t[i0])) for i0, i1 in merged]


def _line(ax, t, y, **kw) -> None:
    """``y`` over ``t``; a long record as the band between the minimum and the maximum of each
    block of samples (about one block per pixel column: every peak kept)."""
    tb, lo, hi = _envelope(t, y)
    if tb.size == t.size:
        ax.plot(t, y, **kw)
    else:
        ax.fill_between(tb, lo, hi, step="post", lw=0, alpha=kw.pop("alpha", 0.8),
                        color=kw.get("color"), label=kw.get("label"))  # fmt: skip


def plot_log_response(analysis, *, ax=None) -> Figure:
    """The measured torque and reference over the log [Nm] (and the output angle [rad] when
    logged), each test's window shaded by kind.

    Parameters
    ----------
    analysis : LogAnalysis
    ax : Axes or array of Axes, optional
        Torque axes (and output-angle axes below when ``q_rad`` was logged).
    """
    lg = analysis.log
    rows = 2 if lg.q is not None else 1
    fig, axes = _axes(ax, nrows=rows, figsize=(9.0, 3.2 * rows + 0.8), sharex=True)
    axes = np.atleast_1d(axes)
    a = axes[0]
    _line(a, lg.t, lg.tau, color="C0", lw=0.8, label="tau (measured)")
    _line(a, lg.t, lg.tau_ref, color="k", lw=0.8, ls="--", label="tau_ref", alpha=0.5)
    for kind in analysis.detection.kinds:  # one shaded artist per kind, whatever the count
        spans = _spans(lg.t, [x for x in analysis.detection.tests if x.kind == kind])
        for axis in axes:
            axis.broken_barh(spans, (0, 1), lw=0, alpha=0.15, color=_KIND_COLOR[kind],
                             transform=axis.get_xaxis_transform(),
                             label=kind if axis is a else None)  # fmt: skip
    a.set_ylabel("torque [Nm]")
    # a fixed corner: "best" would test every drawn vertex of a long log against each place
    a.legend(loc="upper right", fontsize="small", framealpha=0.9)
    a.grid(True, alpha=0.3)
    _title(a, f"{lg.source}: {', '.join(analysis.detection.kinds)} "
              f"({len(analysis.detection.tests)} tests)")  # fmt: skip
    if lg.q is not None:
        _line(axes[1], lg.t, lg.q, color="C4", lw=0.8, label="q (measured)")
        axes[1].set_ylabel("output angle q [rad]")
        axes[1].grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return fig


def plot_log_bode(analysis, *, ax=None) -> Figure:
    """Bode magnitude [dB] and phase [deg] read from the log (stepped sines: markers; chirp:
    line), the coherence of the chirp's bands [-] with the threshold, the model dashed.

    Parameters
    ----------
    analysis : LogAnalysis
    ax : array of 3 Axes, optional
        Magnitude, phase and coherence axes.
    """
    fig, axes = _axes(ax, nrows=3, figsize=(7.5, 8.0), sharex=True)
    am, ap, ac = axes
    model = analysis.model.bode if analysis.model is not None else ()
    for i, c in enumerate(analysis.measured.bode):
        color = f"C{i}"
        style = {"marker": "o", "ms": 4} if c.method == "stepped_sine" else {}
        bw = c.bandwidth_hz
        label = (f"{c.method.replace('_', ' ')} {_nm(c.offset_Nm)} +- {_nm(c.amplitude_Nm)} Nm "
                 f"(BW {bw:.3g} Hz)")  # fmt: skip
        am.semilogx(c.freqs_hz, c.gain_db, color=color, lw=1.4, label=label, **style)
        ap.semilogx(c.freqs_hz, c.phase_deg, color=color, lw=1.4, **style)
        if np.isfinite(bw):
            am.plot([bw], [c.gain_db[0] - 3.0], marker="x", ms=8, color=color)
        if c.coherence is not None:
            ac.semilogx(c.freqs_hz, c.coherence, color=color, lw=1.4, marker=".")
        if i < len(model) and model[i].freqs_hz.size:
            mc = model[i]
            am.semilogx(mc.freqs_hz, mc.gain_db, color=color, ls="--", lw=1.0,
                        label=f"model (BW {mc.bandwidth_hz:.3g} Hz)")  # fmt: skip
            ap.semilogx(mc.freqs_hz, mc.phase_deg, color=color, ls="--", lw=1.0)
    am.axhline(-3.0, color="0.4", lw=0.8, ls=":")
    ac.axhline(analysis.min_coherence, color="0.4", lw=0.8, ls=":",
               label=f"threshold {analysis.min_coherence:g}")  # fmt: skip
    am.set_ylabel("magnitude tau/tau_ref [dB]")
    ap.set_ylabel("phase [deg]")
    ac.set_ylabel("coherence [-]")
    ac.set_ylim(0.0, 1.05)
    ac.set_xlabel("frequency [Hz]")
    _log_grid(axes)
    am.legend(loc="lower left", fontsize="x-small")
    ac.legend(loc="lower left", fontsize="x-small")
    _title(am, "Frequency response from the log (dashed: model)")
    return fig


def plot_log_transparency(analysis, *, ax=None) -> Figure:
    """Torque error amplitude [Nm] over the output motion's frequency [Hz], per constant
    reference, the model dashed.

    Parameters
    ----------
    analysis : LogAnalysis
    ax : Axes, optional
    """
    fig, a = _axes(ax)
    model = analysis.model.transparency if analysis.model is not None else ()
    for i, c in enumerate(analysis.measured.transparency):
        color = f"C{i}"
        a.loglog(c.freqs_hz, c.error_amp, color=color, marker="o", ms=4, lw=1.4,
                 label=f"measured, tau_ref {c.tau_ref_Nm:g} Nm")  # fmt: skip
        if i < len(model):
            a.loglog(model[i].freqs_hz, model[i].error_amp, color=color, ls="--", lw=1.0,
                     label="model")  # fmt: skip
    a.set_xlabel("output motion frequency [Hz]")
    a.set_ylabel("torque error amplitude [Nm]")
    _log_grid(a, y=True)
    a.legend(loc="best", fontsize="small")
    _title(a, "Transparency from the log (lower is more transparent)")
    return fig


def plot_log_overlay(analysis, *, ax=None, max_panels: int = 6) -> Figure:
    """Measured torque, the model's prediction and the reference [Nm] over each test's window
    (time from the window's start [s]), one panel per test (the first ``max_panels``).

    Parameters
    ----------
    analysis : LogAnalysis
        With a model (a config was given).
    ax : array of Axes, optional
    max_panels : int
    """
    tests = analysis.detection.tests[:max_panels]
    windows = analysis.windows()
    model = analysis.prediction.windows if analysis.prediction is not None else [None] * len(
        analysis.detection.tests)  # fmt: skip
    n = max(1, len(tests))
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = _axes(ax, nrows=rows, ncols=cols, figsize=(4.2 * cols + 0.6, 3.2 * rows + 0.9),
                      margins=(0.8, 0.2, 0.55, 0.4))  # fmt: skip
    axes = np.atleast_1d(axes).ravel()
    for k, x in enumerate(tests):
        a = axes[k]
        w, mw = windows[k], model[k]
        t0 = w.t[0]
        a.plot(w.t - t0, w.tau, color="C0", lw=1.0, label="measured")
        if mw is not None:
            a.plot(mw.t - t0, mw.tau, color="C3", lw=1.0, ls="--", label="model")
        a.plot(w.t - t0, w.tau_ref, color="k", lw=0.8, ls=":", label="tau_ref")
        _title(a, x.describe(), fontsize="small")
        a.set_xlabel(f"time from {t0:.4g} s [s]")
        a.set_ylabel("torque [Nm]")
        a.grid(True, alpha=0.3)
    for a in axes[len(tests) :]:
        a.set_visible(False)
    axes[0].legend(loc="best", fontsize="x-small")
    ctrl = analysis.prediction.controller if analysis.prediction is not None else "-"
    fig.suptitle(f"Measurement and model ({ctrl} controller on the config's actuator)")
    return fig
