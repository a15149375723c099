"""Figures of a measured log (``nsea analyze``): the response with its tests marked, the
frequency response read from it with its coherence, the transparency error, and the overlay of
the model's prediction on the measurement."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter

__all__ = [
    "plot_log_bode",
    "plot_log_overlay",
    "plot_log_response",
    "plot_log_transparency",
]

_KIND_COLOR = {"step": "C0", "sine": "C1", "chirp": "C2", "transparency": "C4"}
_MAX_POINTS = 4000
"""Samples drawn per line at most: longer records are drawn as their min/max envelope."""


def _nm(value: float) -> str:
    return f"{round(float(value), 3) + 0.0:g}"


def _axes(ax, *, nrows=1, ncols=1, figsize=(7.0, 4.5), sharex=False, margins=None):
    """The given axes and their figure, or a new figure laid out by fixed margins (a
    constrained layout measures every label twice: half the drawing time of these figures)."""
    if ax is not None:
        return np.atleast_1d(ax).ravel()[0].figure, ax
    fig = Figure(figsize=figsize)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=True)
    w, h = figsize
    left, right, bottom, top = margins or (0.85, 0.2, 0.55, 0.45)  # inches
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h,
                        hspace=0.35 if nrows > 1 else 0.2, wspace=0.35)  # fmt: skip
    return fig, axes


def _plain_log(axes, *, y: bool = False) -> None:
    """Log-axis ticks as plain numbers (1, 10, 100; 0.01, 0.1), no minor labels: the default
    10^x labels are mathtext, whose parser alone costs a large part of drawing a figure."""
    for a in np.atleast_1d(axes).ravel():
        for axis in (a.xaxis, a.yaxis) if y else (a.xaxis,):
            axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            axis.set_minor_formatter(NullFormatter())


def _envelope(t: np.ndarray, y: np.ndarray, n_max: int = _MAX_POINTS):
    """``(t, lo, hi)`` of blocks of samples (every sample when few), for a fast long plot."""
    if t.size <= n_max:
        return t, y, y
    k = int(np.ceil(t.size / (n_max // 2)))
    m = (t.size // k) * k
    tb = t[:m].reshape(-1, k)[:, 0]
    yb = y[:m].reshape(-1, k)
    return tb, yb.min(axis=1), yb.max(axis=1)


def _coverage(t: np.ndarray, tests) -> tuple[np.ndarray, np.ndarray]:
    """``(t, inside)`` on the drawing grid: where one of ``tests`` has its window."""
    delta = np.zeros(t.size + 1, dtype=np.int64)
    np.add.at(delta, [x.i_start for x in tests], 1)
    np.add.at(delta, [x.i_end for x in tests], -1)
    inside = np.cumsum(delta[:-1]) > 0
    tb, _, hi = _envelope(t, inside.astype(float))
    return tb, hi > 0


def _line(ax, t, y, **kw) -> None:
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
        tb, inside = _coverage(lg.t, [x for x in analysis.detection.tests if x.kind == kind])
        for axis in axes:
            axis.fill_between(tb, 0, 1, where=inside, step="post", lw=0, alpha=0.15,
                              color=_KIND_COLOR[kind], transform=axis.get_xaxis_transform(),
                              label=kind if axis is a else None)  # fmt: skip
    a.set_ylabel("torque [Nm]")
    a.legend(loc="best", fontsize="small")
    a.grid(True, alpha=0.3)
    a.set_title(f"{lg.source}: {', '.join(analysis.detection.kinds)} "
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
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
    _plain_log(axes)
    am.legend(loc="lower left", fontsize="x-small")
    ac.legend(loc="lower left", fontsize="x-small")
    am.set_title("Frequency response from the log (dashed: model)")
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
    a.grid(True, which="both", alpha=0.3)
    _plain_log(a, y=True)
    a.legend(loc="best", fontsize="small")
    a.set_title("Transparency from the log (lower is more transparent)")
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
                      margins=(0.8, 0.2, 0.55, 0.75))  # fmt: skip
    axes = np.atleast_1d(axes).ravel()
    for k, x in enumerate(tests):
        a = axes[k]
        w, mw = windows[k], model[k]
        t0 = w.t[0]
        a.plot(w.t - t0, w.tau, color="C0", lw=1.0, label="measured")
        if mw is not None:
            a.plot(mw.t - t0, mw.tau, color="C3", lw=1.0, ls="--", label="model")
        a.plot(w.t - t0, w.tau_ref, color="k", lw=0.8, ls=":", label="tau_ref")
        a.set_title(x.describe(), fontsize="small")
        a.set_xlabel(f"time from {t0:.4g} s [s]")
        a.set_ylabel("torque [Nm]")
        a.grid(True, alpha=0.3)
    for a in axes[len(tests) :]:
        a.set_visible(False)
    axes[0].legend(loc="best", fontsize="x-small")
    ctrl = analysis.prediction.controller if analysis.prediction is not None else "-"
    fig.suptitle(f"Measurement and model ({ctrl} controller on the config's actuator)")
    return fig
