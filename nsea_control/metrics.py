"""Response metrics: step-response figures, fundamental of a periodic response, -3 dB bandwidth.

All functions are vectorised over a leading batch axis and interpolate between samples (a figure
is never quantised to the sample or frequency grid).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["StepMetrics", "bandwidth", "fundamental", "step_metrics"]


@dataclass(frozen=True)
class StepMetrics:
    """Figures of step responses, one entry per scenario (NaN where undefined)."""

    rise_time_s: np.ndarray
    """Time from 10 % to 90 % of the step [s], shape (n_scenarios,)."""
    settling_time_s: np.ndarray
    """Time from the step instant to the last entry into the band of +-2 % of the step size
    around the target [s] (NaN: not settled by the end), shape (n_scenarios,)."""
    overshoot_pct: np.ndarray
    """Peak beyond the target in % of the step size (0 if none), shape (n_scenarios,)."""
    steady_state_error: np.ndarray
    """Final value minus target (same unit as the signal), shape (n_scenarios,)."""

    def to_dict(self) -> dict[str, Any]:
        """Arrays as lists."""
        return {k: getattr(self, k).tolist() for k in self.__dataclass_fields__}


def _crossing_time(t: np.ndarray, z: np.ndarray, idx: np.ndarray, level: float) -> np.ndarray:
    """Linear interpolation of the time where ``z`` reaches ``level`` between idx-1 and idx."""
    rows = np.arange(z.shape[0])
    i1 = np.maximum(idx, 1)
    z0, z1 = z[rows, i1 - 1], z[rows, i1]
    t0, t1 = t[rows, i1 - 1], t[rows, i1]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(z1 != z0, (level - z0) / (z1 - z0), 0.0)
    return t0 + np.clip(frac, 0.0, 1.0) * (t1 - t0)


def step_metrics(
    t: np.ndarray,
    y: np.ndarray,
    *,
    t_step: float,
    y_from: np.ndarray | float,
    y_to: np.ndarray | float,
    band: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
) -> StepMetrics:
    """Rise time, settling time, overshoot and steady-state error of step responses.

    Parameters
    ----------
    t : ndarray, shape (n_samples,) or (n_scenarios, n_samples)
        Sample times [s], increasing.
    y : ndarray, shape (n_scenarios, n_samples)
        Responses.
    t_step : float
        Step instant [s]; settling time is measured from it.
    y_from, y_to : float or ndarray, shape (n_scenarios,)
        Level before the step and target.
    band : float
        Settling band as a fraction of the step size.
    rise_limits : (float, float)
        Fractions of the step between which the rise time is measured.

    Returns
    -------
    StepMetrics

    Examples
    --------
    >>> t = np.linspace(0, 5, 5001)
    >>> m = step_metrics(t, 1 - np.exp(-t)[None], t_step=0.0, y_from=0.0, y_to=1.0)
    >>> round(float(m.rise_time_s[0]), 3), round(float(m.settling_time_s[0]), 3)
    (2.197, 3.912)
    """
    y = np.atleast_2d(np.asarray(y, dtype=float))
    t = np.broadcast_to(np.asarray(t, dtype=float), y.shape)
    B = y.shape[0]
    y_from = np.broadcast_to(np.asarray(y_from, dtype=float), (B,))
    y_to = np.broadcast_to(np.asarray(y_to, dtype=float), (B,))
    size = y_to - y_from
    with np.errstate(invalid="ignore", divide="ignore"):
        z = (y - y_from[:, None]) / size[:, None]
    after = t >= t_step - 1e-12
    rows = np.arange(B)

    def first_reach(level: float) -> np.ndarray:
        hit = after & (z >= level)
        idx = np.argmax(hit, axis=1)
        time = _crossing_time(t, z, idx, level)
        return np.where(hit.any(axis=1), time, np.nan)

    lo, hi = rise_limits
    rise = first_reach(hi) - first_reach(lo)
    err = np.abs(z - 1.0)
    outside = after & ~(err <= band)
    any_out = outside.any(axis=1)
    last = z.shape[1] - 1 - np.argmax(outside[:, ::-1], axis=1)
    settled = ~outside[:, -1]
    nxt = np.minimum(last + 1, z.shape[1] - 1)
    e0, e1 = err[rows, last] - band, err[rows, nxt] - band
    t0, t1 = t[rows, last], t[rows, nxt]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(e0 != e1, e0 / (e0 - e1), 0.0)
    t_enter = t0 + np.clip(frac, 0.0, 1.0) * (t1 - t0)
    settling = np.where(any_out, t_enter - t_step, 0.0)
    settling = np.where(settled & np.all(np.isfinite(z), axis=1), settling, np.nan)
    zmax = np.max(np.where(after, z, -np.inf), axis=1)
    overshoot = 100.0 * np.maximum(zmax - 1.0, 0.0)
    sse = y[:, -1] - y_to
    return StepMetrics(
        rise_time_s=rise,
        settling_time_s=settling,
        overshoot_pct=overshoot,
        steady_state_error=sse,
    )


def fundamental(
    t: np.ndarray,
    y: np.ndarray,
    freq_hz: np.ndarray | float,
    *,
    t_start: np.ndarray | float = 0.0,
    harmonics: int = 3,
) -> tuple[np.ndarray, np.ndarray]:
    """Mean and fundamental phasor of periodic responses by least squares.

    The fit is ``y = mean + Re(phasor exp(j 2 pi f t)) + higher harmonics`` on the samples with
    ``t >= t_start``; with an integer number of periods it equals the DFT bin.

    Parameters
    ----------
    t : ndarray, shape (n_scenarios, n_samples) or (n_samples,)
        Sample times [s].
    y : ndarray, shape (n_scenarios, n_samples)
    freq_hz : float or ndarray, shape (n_scenarios,)
        Fundamental frequency [Hz].
    t_start : float or ndarray, shape (n_scenarios,)
        Start of the analysed window [s].
    harmonics : int
        Harmonics fitted (and discarded) besides the fundamental, to keep them out of it.

    Returns
    -------
    mean : ndarray, shape (n_scenarios,)
    phasor : ndarray, shape (n_scenarios,), complex
        ``|phasor|`` is the amplitude; a sine ``sin(2 pi f t)`` has phasor ``-1j``.

    Examples
    --------
    >>> t = np.linspace(0, 2, 2001)
    >>> m, p = fundamental(t, (0.5 + 2 * np.sin(2 * np.pi * t + 0.3))[None], 1.0)
    >>> round(float(m[0]), 6), round(float(abs(p[0])), 6), round(float(np.angle(p[0] * 1j)), 6)
    (0.5, 2.0, 0.3)
    """
    y = np.atleast_2d(np.asarray(y, dtype=float))
    B = y.shape[0]
    t = np.broadcast_to(np.asarray(t, dtype=float), y.shape)
    f = np.broadcast_to(np.asarray(freq_hz, dtype=float), (B,))
    t0 = np.broadcast_to(np.asarray(t_start, dtype=float), (B,))
    mean = np.full(B, np.nan)
    phasor = np.full(B, np.nan + 0j)
    for b in range(B):
        sel = (t[b] >= t0[b] - 1e-12) & np.isfinite(y[b])
        tt, yy = t[b, sel], y[b, sel]
        if tt.size < 2 * harmonics + 3:
            continue
        wt = 2.0 * np.pi * f[b] * (tt - tt[0])
        cols = [np.ones_like(wt)]
        for h in range(1, harmonics + 2):
            cols += [np.cos(h * wt), np.sin(h * wt)]
        X = np.stack(cols, axis=1)
        coef = np.linalg.lstsq(X, yy, rcond=None)[0]
        mean[b] = coef[0]
        # shift the phase reference from tt[0] back to t = 0
        phasor[b] = (coef[1] - 1j * coef[2]) * np.exp(-2j * np.pi * f[b] * tt[0])
    return mean, phasor


def _pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Derivatives ``dy/dx`` at the knots of the monotone cubic (PCHIP) through ``(x, y)``.

    The Fritsch-Carlson weighted harmonic mean inside, Moler's shape-preserving three-point
    formula at the ends: the derivatives of ``scipy.interpolate.PchipInterpolator``, written
    out so that a bandwidth needs numpy only (scipy.interpolate takes about a second to import).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Increasing knots, n >= 2.
    y : ndarray, shape (n,)
        Values at the knots.

    Returns
    -------
    ndarray, shape (n,)
        Derivatives at the knots [unit of y / unit of x].
    """
    h = np.diff(x)
    m = np.diff(y) / h
    if x.size == 2:
        return np.array([m[0], m[0]])
    d = np.zeros_like(y)
    w1, w2 = 2 * h[1:] + h[:-1], h[1:] + 2 * h[:-1]
    flat = (np.sign(m[1:]) != np.sign(m[:-1])) | (m[1:] == 0) | (m[:-1] == 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        inner = (w1 + w2) / (w1 / m[:-1] + w2 / m[1:])
    d[1:-1] = np.where(flat, 0.0, inner)
    for end, (h0, h1, m0, m1) in ((0, (h[0], h[1], m[0], m[1])),
                                  (-1, (h[-1], h[-2], m[-1], m[-2]))):  # fmt: skip
        e = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        if np.sign(e) != np.sign(m0):
            e = 0.0
        elif np.sign(m0) != np.sign(m1) and abs(e) > 3 * abs(m0):
            e = 3 * m0
        d[end] = e
    return d


def _hermite_root(x0: float, x1: float, y0: float, y1: float, d0: float, d1: float) -> float:
    """The zero in ``[x0, x1]`` of the cubic Hermite segment with values ``y0 >= 0 > y1`` and
    end slopes ``d0, d1`` (monotone there, as a PCHIP segment is), by bisection to the last bit.

    Returns
    -------
    float
        The crossing, in the unit of ``x``.
    """
    h = x1 - x0

    def value(s: float) -> float:
        s2, s3 = s * s, s * s * s
        return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * d0
                + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * h * d1)  # fmt: skip

    lo, hi = 0.0, 1.0
    for _ in range(60):  # 2**-60 of the segment: below the spacing of doubles near x
        mid = 0.5 * (lo + hi)
        if value(mid) >= 0.0:
            lo = mid
        else:
            hi = mid
    return x0 + 0.5 * (lo + hi) * h


def bandwidth(
    freqs_hz: np.ndarray, gain: np.ndarray, *, level_db: float = -3.0
) -> np.ndarray | float:
    """First frequency where the gain falls ``level_db`` below the lowest-frequency gain.

    The gain in dB is interpolated over ``log f`` with a monotone cubic (PCHIP, the same
    curve as ``scipy.interpolate.PchipInterpolator``) and the crossing is solved between the
    grid points that bracket it. numpy only.

    Parameters
    ----------
    freqs_hz : ndarray, shape (n_freqs,)
        Increasing test frequencies [Hz].
    gain : ndarray, shape (..., n_freqs)
        Gain magnitudes (linear).
    level_db : float
        Drop that defines the bandwidth [dB] (negative).

    Returns
    -------
    float or ndarray, shape (...)
        Bandwidth [Hz]; NaN where the gain never falls that far on the grid.

    Examples
    --------
    >>> f = np.geomspace(0.1, 100, 30)
    >>> g = 1 / np.abs(1 + 1j * f / 10.0)   # first-order low pass, corner 10 Hz
    >>> round(float(bandwidth(f, g)), 2)
    9.98
    """
    f = np.asarray(freqs_hz, dtype=float)
    g = np.asarray(gain, dtype=float)
    flat = g.reshape(-1, f.size)
    out = np.full(flat.shape[0], np.nan)
    logf = np.log(f)
    for b, row in enumerate(flat):
        if not np.all(np.isfinite(row)) or row[0] <= 0:
            continue
        with np.errstate(divide="ignore"):
            db = np.maximum(20.0 * np.log10(row / row[0]) - level_db, -1e3)
        below = np.flatnonzero(db < 0)
        if below.size == 0 or below[0] == 0:
            continue
        i = int(below[0])
        d = _pchip_slopes(logf, db)
        root = _hermite_root(logf[i - 1], logf[i], db[i - 1], db[i], d[i - 1], d[i])
        out[b] = float(np.exp(root))
    out = out.reshape(g.shape[:-1])
    return float(out) if out.ndim == 0 else out
