"""Figures of the stability certificate: frozen-time spectra over k, certified vs physical rate."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .base import new_figure, plain_log_ticks

__all__ = ["plot_certified_rates", "plot_frozen", "plot_rate_certificates"]


def _label(name: str) -> str:
    return name.split("/")[0]


def _colors(names) -> dict[str, str]:
    """One colour per controller, the same in every panel and figure."""
    return {name: f"C{j % 10}" for j, name in enumerate(dict.fromkeys(names))}


def _axes_pair(ax, kinds: list[bool]):
    """One axes per kind present (continuous, sampled)."""
    if ax is not None:
        axes = list(ax) if isinstance(ax, Sequence | np.ndarray) else [ax] * len(kinds)
        return axes[0].figure, dict(zip(kinds, axes, strict=False))
    fig, axes = new_figure(1, len(kinds), (6.5 * len(kinds), 4.5), squeeze=False)
    axes = axes[0]
    return fig, dict(zip(kinds, axes, strict=True))


def plot_frozen(verdicts, ax: Axes | Sequence[Axes] | None = None) -> Figure:
    """Spectral abscissa (continuous) / spectral radius (sampled) over k, one line per family,
    the interval bound dashed and the stability boundary in grey.

    Parameters
    ----------
    verdicts : sequence of FrozenVerdict
    ax : Axes or sequence of Axes, optional
        One axes per kind present (continuous first); new figure when omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    kinds = sorted({v.sampled for v in verdicts})
    fig, axes = _axes_pair(ax, kinds)
    colors = _colors(_label(v.family) for v in verdicts)
    for v in verdicts:
        a = axes[v.sampled]
        color = colors[_label(v.family)]
        a.plot(v.k, v.value, color=color, lw=1.5, label=f"{_label(v.family)} (bound {v.bound:.4g})")
        a.axhline(v.bound, color=color, ls="--", lw=0.8)
    for sampled, a in axes.items():
        a.axhline(1.0 if sampled else 0.0, color="0.4", lw=1.0)
        mode = next(v for v in verdicts if v.sampled == sampled)
        title = f"sampled at {1 / mode.Ts:g} Hz" if sampled else "continuous"
        a.set_title(f"Frozen-time poles over k ({title})")
        a.set_xlabel("stiffness k [Nm/rad]")
        a.set_ylabel("spectral radius [-]" if sampled else "spectral abscissa [1/s]")
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize=8)
    return fig


def plot_rate_certificates(certificates, ax: Axes | None = None) -> Figure:
    """Certified scale of each certificate as a bar, its target as a marker (log scale;
    a common-P certificate is drawn at the top with "any rate").

    Parameters
    ----------
    certificates : sequence of RateCertificate
    ax : Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if ax is None:
        longest = max((len(c.family) for c in certificates), default=4)
        fig, ax = new_figure(margins=(0.3 + 0.075 * longest, 0.3, 0.6, 0.3))
    else:
        fig = ax.figure
    finite = [c.rate for c in certificates if math.isfinite(c.rate) and c.rate > 0]
    finite += [c.target for c in certificates if c.target]
    top = 10 * max(finite) if finite else 1.0
    y = np.arange(len(certificates))
    for j, c in enumerate(certificates):
        value = top if math.isinf(c.rate) else max(c.rate, top * 1e-9)
        ax.barh(j, value, color="C2" if c.certified else "C3", alpha=0.7)
        if c.target:
            ax.plot(c.target, j, "k|", ms=18, mew=2)
        if math.isinf(c.rate):
            ax.text(value, j, " any rate", va="center", fontsize=8)
    ax.set_yticks(y, [c.family for c in certificates])
    ax.set_xscale("log")
    plain_log_ticks(ax)
    unit = certificates[0].unit if certificates else ""
    ax.set_xlabel(f"certified {certificates[0].kind if certificates else 'rate'} [{unit}]")
    ax.grid(True, axis="x", alpha=0.3)
    return fig


def _rate_panel(a, records, physical, k, colors):
    w = physical.stiffness_slope(k[:-1], k[1:])
    km = 0.5 * (k[:-1] + k[1:])
    a.plot(km, physical.max_deflection_rate * w, "k-", lw=2,
           label=f"actuator: |dk/dalpha| x {physical.max_deflection_rate:.3g} rad/s")  # fmt: skip
    for r in records:
        color = colors[r.controller]
        d, s = r.deflection_rate, r.stiffness_rate
        if d is None:
            a.plot([], [], color=color, ls=":", label=f"{r.controller}: frozen-unstable")
            continue
        if d.common_p:
            a.plot([], [], color=color, lw=2, label=f"{r.controller}: any rate (common P)")
            continue
        a.plot(km, d.rate * w, color=color, lw=1.5,
               label=f"{r.controller}: {d.rate:.3g} rad/s x |dk/dalpha|")  # fmt: skip
        if s is not None and s.rate > 0 and math.isfinite(s.rate):
            a.axhline(s.rate, color=color, ls=":", lw=1.2)
    a.set_yscale("log")
    plain_log_ticks(a, x=False, y=True)
    a.set_xlabel("stiffness k [Nm/rad]")
    a.set_ylabel("stiffness rate |dk/dt| [Nm/(rad s)]")
    a.grid(True, which="both", alpha=0.3)
    a.legend(loc="lower right", fontsize=7)


def plot_certified_rates(study, ax: Axes | Sequence[Axes] | None = None) -> Figure:
    """Certified stiffness rate against the actuator's, over k, one panel per mode: the
    actuator's bound ``|dk/dalpha|(k) x max |alpha_dot|`` (black), each controller's certified
    deflection-rate scale times the same slope (solid) and its uniform ``nu*`` (dotted).

    Parameters
    ----------
    study : CertifyStudy
    ax : Axes or sequence of Axes, optional
        One per mode (in the study's order); new figure when omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    modes = list(dict.fromkeys(r.mode for r in study.records))
    if ax is None:
        fig, axes = new_figure(1, len(modes), (6.5 * len(modes), 4.8), squeeze=False)
        axes = axes[0]
    else:
        axes = list(ax) if isinstance(ax, Sequence | np.ndarray) else [ax] * len(modes)
        fig = axes[0].figure
    p = study.physical
    k = np.linspace(p.k_min, p.k_max, 401)
    colors = _colors(r.controller for r in study.records)
    for a, mode in zip(axes, modes, strict=False):
        _rate_panel(a, [r for r in study.records if r.mode == mode], p, k, colors)
        a.set_title(f"Certified vs physical stiffness rate ({mode})")
    return fig
