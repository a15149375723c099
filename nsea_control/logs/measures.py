"""The studies' figures of merit, computed on a test window of a log (measured or simulated).

Every function takes a :class:`Window` (times and signals of one test) and the test; the same
functions run on the measurement and on the model's simulation of it, so the two are compared
like for like. The figures are those of :mod:`nsea_control.metrics` (step figures, fundamental
by least squares, -3 dB bandwidth), with what a noisy measurement needs on top:

- steps: the step study's figures (:func:`nsea_control.metrics.step_metrics`); when the noise
  is not negligible against the settling band, on the response smoothed by zero-phase cubic
  Savitzky-Golay filters: rise time over 11 samples, settling over about a rise time, and
  the overshoot from a parabola fitted to the raw samples around the peak (the raw maximum of
  a noisy record overstates it by about 3 sigma); the steady-state error is
  the mean of the last :data:`TAIL_FRACTION` of the hold (the study's final value, averaged:
  its standard error is sigma / sqrt(N), sigma the noise read from the hold's last half);
- stepped sines: fundamental of ``tau`` over that of ``tau_ref`` on the analysed periods;
- a chirp: the H1 estimate ``P_xy / P_xx`` with its coherence (:mod:`.spectral`, the whole
  record as one segment, averaged over frequency bands), bands below the coherence threshold
  dropped;
- imposed motion: fundamental of ``tau - tau_ref`` (the transparency study's torque error) and
  of the output velocity.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..metrics import bandwidth, fundamental, step_metrics
from .detect import ChirpTest, LogTest, MotionTest, SineTest, StepTest
from .filters import median, savgol_smooth
from .spectral import SpectralEstimate, band_average, h1_estimate

__all__ = [
    "MIN_COHERENCE",
    "SETTLING_BAND",
    "TAIL_FRACTION",
    "BodeCurve",
    "LogMetrics",
    "TransparencyCurve",
    "Window",
    "measure_tests",
    "noise_sigma",
    "step_record",
    "step_records",
]

SETTLING_BAND = 0.02
"""Settling band as a fraction of the step (the step study's 2 %)."""
TAIL_FRACTION = 0.2
"""Fraction of a hold, at its end, averaged for the steady-state error."""
MIN_COHERENCE = 0.8
"""Default coherence below which a band of a chirp's estimate is dropped."""
_HARMONICS = 3
_LIGHT = 11
"""Samples of the light smoothing (rise time, the peak's location) of a noisy step."""


def _peak_overshoot(Y, S, after, a, b, rise, dt) -> np.ndarray:
    """Overshoot [%] per row from a parabola fitted to the raw samples ``Y`` around the peak of
    the smoothed ``S`` (a quarter of the rise time either side, at least 3 samples; the vertex
    kept inside that window): the raw maximum of a noisy record overstates the peak by about 3
    sigma, the parabola by a fraction of sigma / sqrt(2k + 1). Shapes (B, L)."""
    B, L = Y.shape
    sign = np.where(b >= a, 1.0, -1.0)[:, None]
    Z, Zs = sign * (Y - b[:, None]), sign * (S - b[:, None])
    j = np.argmax(np.where(after, Zs, -np.inf), axis=1)
    first = np.argmax(after, axis=1)
    with np.errstate(invalid="ignore"):
        k = np.where(np.isfinite(rise), np.maximum(3, np.round(0.25 * rise / dt)), 3).astype(int)
    o = np.arange(-k.max(), k.max() + 1)
    cols = j[:, None] + o[None, :]
    W = ((np.abs(o)[None, :] <= k[:, None]) & (cols >= first[:, None]) & (cols < L)) * 1.0
    z = np.take_along_axis(Z, np.clip(cols, 0, L - 1), axis=1)
    x = np.broadcast_to(o, W.shape).astype(float)
    Sp = [np.sum(W * x**p, axis=1) for p in range(5)]
    Rp = [np.sum(W * z * x**p, axis=1) for p in range(3)]
    M = np.stack([np.stack(Sp[i : i + 3], axis=-1) for i in range(3)], axis=1)
    R = np.stack(Rp, axis=-1)
    peak = Zs[np.arange(B), j]
    ok = (W.sum(axis=1) >= 5) & (np.abs(np.linalg.det(M)) > 1e-12)
    if ok.any():
        c = np.linalg.solve(M[ok], R[ok][..., None])[..., 0]
        lo = np.min(np.where(W[ok] > 0, x[ok], np.inf), axis=1)
        hi = np.max(np.where(W[ok] > 0, x[ok], -np.inf), axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            vertex = np.where(c[:, 2] < 0, -c[:, 1] / (2 * c[:, 2]), 0.0)
        at = np.clip(vertex, lo, hi)
        fit = c[:, 0] + c[:, 1] * at + c[:, 2] * at**2
        peak[ok] = np.where(c[:, 2] < 0, fit, peak[ok])
    return 100.0 * np.maximum(peak, 0.0) / np.abs(b - a)


@dataclass(frozen=True)
class Window:
    """The samples of one test: times and signals on the log's grid."""

    t: np.ndarray
    """Times [s], shape (n,)."""
    tau_ref: np.ndarray
    """Torque reference [Nm], shape (n,)."""
    tau: np.ndarray
    """Torque [Nm], shape (n,)."""
    q: np.ndarray | None = None
    """Output angle [rad], shape (n,), for an imposed-motion test."""


def noise_sigma(y: np.ndarray) -> float:
    """Standard deviation of white noise on a smooth record [unit of y], from the median absolute
    second difference (robust to the record's own slow motion and to a few steps).

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> y = np.sin(np.linspace(0, 3, 5000)) + rng.normal(0, 0.01, 5000)
    >>> round(noise_sigma(y), 3)
    0.01
    """
    d2 = np.diff(np.asarray(y, dtype=float), 2)
    if d2.size == 0:
        return 0.0
    return float(1.4826 * median(np.abs(d2 - median(d2))) / np.sqrt(6.0))


def _row_median(A: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Median of each row of ``A`` over its entries where ``mask`` (0 for an empty row): one
    sort of the whole array, not a loop over rows."""
    count = mask.sum(axis=1)
    s = np.sort(np.where(mask, A, np.inf), axis=1)
    lo = np.maximum((count - 1) // 2, 0)
    hi = np.maximum(count // 2, 0)
    rows = np.arange(A.shape[0])
    out = 0.5 * (s[rows, lo] + s[rows, hi])
    return np.where(count > 0, out, 0.0)


def _pad(rows: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Rows of different lengths in one array, each continued with its last value, and their
    lengths (a step record continued at its final value keeps its figures)."""
    n = np.array([r.size for r in rows])
    out = np.empty((len(rows), int(n.max())))
    for k, r in enumerate(rows):
        out[k, : r.size] = r
        out[k, r.size :] = r[-1]
    return out, n


def step_records(
    windows: list[Window], tests: list[StepTest], *, band: float = SETTLING_BAND
) -> list[dict[str, Any]]:
    """Step figures of many steps at once (a few batches of arrays, whatever their number),
    under the step study's keys.

    Parameters
    ----------
    windows : list of Window
        Each from up to :data:`~nsea_control.logs.detect.PRE_STEP_S` before its step to the end
        of its hold, on a uniform grid.
    tests : list of StepTest
        The steps, one per window.
    band : float
        Settling band, fraction of the step size.

    Returns
    -------
    list of dict
        Per step: ``t_step_s``, ``tau_from_Nm``, ``tau_to_Nm``, ``rise_time_s`` (10-90 %),
        ``settling_time_s`` (2 % band, from the step), ``overshoot_pct``,
        ``steady_state_error_Nm`` (mean of the hold's last 20 %), ``steady_state_error_se_Nm``
        (its standard error), ``noise_Nm`` (sigma of the torque noise), ``smoothed`` and
        ``status`` (``"ok"`` or ``"not settled"``).
    """
    if not tests:
        return []
    # batches of windows of similar length (one long hold would pad every row to its length)
    lengths = np.array([w.t.size for w in windows])
    order = np.argsort(lengths, kind="stable")
    out: list[dict[str, Any] | None] = [None] * len(tests)
    start = 0
    while start < order.size:
        stop = start + int(np.searchsorted(lengths[order[start:]], 1.25 * lengths[order[start]],
                                           side="right"))  # fmt: skip
        chosen = order[start:stop]
        recs = _step_batch([windows[j] for j in chosen], [tests[j] for j in chosen], band)
        for j, r in zip(chosen, recs, strict=True):
            out[j] = r
        start = stop
    return out  # type: ignore[return-value]


def _step_batch(windows: list[Window], tests: list[StepTest], band: float) -> list[dict]:
    """:func:`step_records` of windows of similar length, as one array."""
    dt = np.array([(w.t[-1] - w.t[0]) / (w.t.size - 1) for w in windows])
    Y, n = _pad([np.asarray(w.tau, dtype=float) for w in windows])
    B, L = Y.shape
    col = np.arange(L)[None, :]
    # time from each step (step_metrics takes one step instant for the batch)
    T = (np.array([w.t[0] for w in windows]) - np.array([x.t_step_s for x in tests]))[:, None] + (
        dt[:, None] * col
    )
    a = np.array([x.tau_from_Nm for x in tests])
    b = np.array([x.tau_to_Nm for x in tests])
    t_step = np.array([x.t_step_s for x in tests])
    size = np.abs(b - a)
    valid = col < n[:, None]
    after = valid & (T >= -1e-9 * dt[:, None])
    # the hold's last half is settled: the median absolute second difference there is the
    # noise (robust, blind to a slow drift); its last 20 % averaged is the steady state
    n_after = after.sum(axis=1)
    n_tail = np.minimum(np.maximum(5, np.round(TAIL_FRACTION * n_after)), n).astype(int)
    n_half = np.minimum(np.maximum(n_tail, np.round(0.5 * n_after)), n).astype(int)
    k = np.arange(int(n_half.max()))[None, :]
    Yt = np.take_along_axis(Y, np.minimum((n - n_half)[:, None] + k, L - 1), axis=1)
    in_half = k < n_half[:, None]
    in_tail = in_half & (k >= (n_half - n_tail)[:, None])
    tail_mean = np.sum(np.where(in_tail, Yt, 0.0), axis=1) / n_tail
    ok2 = in_half[:, 2:]
    d2 = np.diff(Yt, 2, axis=1)
    med = _row_median(d2, ok2)
    sigma = 1.4826 * _row_median(np.abs(d2 - med[:, None]), ok2) / np.sqrt(6.0)
    rise, settling, overshoot = np.full(B, np.nan), np.full(B, np.nan), np.full(B, np.nan)
    smooth = (sigma > 0.05 * band * size) & (n >= 2 * _LIGHT + 1)
    raw = np.flatnonzero(~smooth)
    if raw.size:  # the step study's figures, as they are
        m = step_metrics(T[raw], Y[raw], t_step=0.0, y_from=a[raw], y_to=b[raw], band=band)
        rise[raw], settling[raw] = m.rise_time_s, m.settling_time_s
        overshoot[raw] = m.overshoot_pct
    idx = np.flatnonzero(smooth)
    if idx.size:  # the noisy steps: the figures of the smoothed responses
        light = savgol_smooth(Y[idx], _LIGHT, 3)
        kw = {"t_step": 0.0, "y_from": a[idx], "y_to": b[idx], "band": band}
        rise[idx] = step_metrics(T[idx], light, **kw).rise_time_s
        with np.errstate(invalid="ignore"):
            heavy_n = np.where(np.isfinite(rise[idx]), np.round(rise[idx] / dt[idx]), _LIGHT)
        heavy_n = np.minimum(np.clip(heavy_n, _LIGHT, 51).astype(int) | 1, (L // 2) * 2 - 1)
        for w in np.unique(heavy_n):
            sub = idx[heavy_n == w]
            heavy = savgol_smooth(Y[sub], int(w), 3)
            kw = {"t_step": 0.0, "y_from": a[sub], "y_to": b[sub], "band": band}
            settling[sub] = step_metrics(T[sub], heavy, **kw).settling_time_s
            overshoot[sub] = _peak_overshoot(Y[sub], heavy, after[sub], a[sub], b[sub],
                                             rise[sub], dt[sub])  # fmt: skip
    return [
        {
            "t_step_s": float(t_step[j]),
            "tau_from_Nm": float(a[j]),
            "tau_to_Nm": float(b[j]),
            "rise_time_s": float(rise[j]),
            "settling_time_s": float(settling[j]),
            "overshoot_pct": float(overshoot[j]),
            "steady_state_error_Nm": float(tail_mean[j] - b[j]),
            "steady_state_error_se_Nm": float(sigma[j] / np.sqrt(n_tail[j])),
            "noise_Nm": float(sigma[j]),
            "smoothed": bool(smooth[j]),
            "status": "ok" if np.isfinite(settling[j]) else "not settled",
        }
        for j in range(B)
    ]


def step_record(w: Window, test: StepTest, *, band: float = SETTLING_BAND) -> dict[str, Any]:
    """Step figures of one step (:func:`step_records` of one).

    Parameters
    ----------
    w : Window
    test : StepTest
    band : float
        Settling band, fraction of the step size.

    Returns
    -------
    dict
    """
    return step_records([w], [test], band=band)[0]


def _phasor(t, y, f, t_start) -> complex:
    _, p = fundamental(t, y[None], f, t_start=t_start, harmonics=_HARMONICS)
    return complex(p[0])


@dataclass(frozen=True)
class BodeCurve:
    """A frequency response read from a log: stepped sines at one offset, or one chirp."""

    method: str
    """``"stepped_sine"`` or ``"chirp"``."""
    offset_Nm: float
    """Mean torque reference [Nm]."""
    amplitude_Nm: float
    """Reference amplitude [Nm]."""
    freqs_hz: np.ndarray
    """Frequencies [Hz], increasing, shape (n,)."""
    response: np.ndarray
    """``tau`` over ``tau_ref``, complex, shape (n,)."""
    coherence: np.ndarray | None
    """Coherence of each band [-] (chirp), ``None`` for stepped sines."""
    tests: tuple[int, ...]
    """Indices of the tests it was read from."""
    dropped: int = 0
    """Bands dropped for a coherence below the threshold (chirp)."""

    @property
    def gain_db(self) -> np.ndarray:
        """Magnitude [dB], shape (n,)."""
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        """Unwrapped phase [deg], shape (n,)."""
        return np.degrees(np.unwrap(np.angle(self.response)))

    @functools.cached_property
    def bandwidth_hz(self) -> float:
        """-3 dB bandwidth below the lowest-frequency gain [Hz] (NaN: not reached, or fewer
        than 2 frequencies), :func:`nsea_control.metrics.bandwidth`."""
        if self.freqs_hz.size < 2:
            return float("nan")
        return float(bandwidth(self.freqs_hz, np.abs(self.response)))

    def record(self, source: str) -> dict[str, Any]:
        """Record under the tracking study's keys (``offset_Nm``, ``bandwidth_hz``) and the
        curve itself."""
        bw = self.bandwidth_hz
        return {
            "source": source,
            "method": self.method,
            "offset_Nm": self.offset_Nm,
            "amplitude_Nm": self.amplitude_Nm,
            "bandwidth_hz": bw,
            "freq_hz": self.freqs_hz.tolist(),
            "gain_db": self.gain_db.tolist(),
            "phase_deg": self.phase_deg.tolist(),
            "coherence": None if self.coherence is None else self.coherence.tolist(),
            "dropped_low_coherence": self.dropped,
            "status": "ok" if np.isfinite(bw) else "-3 dB not reached",
        }


@dataclass(frozen=True)
class TransparencyCurve:
    """Torque error under imposed output motion over frequency, at one constant reference."""

    tau_ref_Nm: float
    """The constant reference [Nm]."""
    freqs_hz: np.ndarray
    """Motion frequencies [Hz], increasing, shape (n,)."""
    error: np.ndarray
    """Fundamental of ``tau - tau_ref`` [Nm], complex, shape (n,)."""
    velocity_amp_rad_s: np.ndarray
    """Amplitude of the output velocity's fundamental [rad/s], shape (n,)."""
    tests: tuple[int, ...]
    """Indices of the tests it was read from."""

    @property
    def error_amp(self) -> np.ndarray:
        """Torque error amplitude [Nm], shape (n,)."""
        return np.abs(self.error)

    def record(self, source: str) -> dict[str, Any]:
        """Record under the transparency study's keys (``tau_ref_Nm``, ``freq_hz``,
        ``error_amp_Nm``) and the velocity of the log."""
        with np.errstate(invalid="ignore", divide="ignore"):
            per_velocity = self.error_amp / self.velocity_amp_rad_s
        return {
            "source": source,
            "tau_ref_Nm": self.tau_ref_Nm,
            "freq_hz": self.freqs_hz.tolist(),
            "error_amp_Nm": self.error_amp.tolist(),
            "velocity_amp_rad_s": self.velocity_amp_rad_s.tolist(),
            "error_per_velocity_Nms_rad": per_velocity.tolist(),
            "peak_error_amp_Nm": float(np.max(self.error_amp)),
            "status": "ok",
        }


@dataclass(frozen=True)
class LogMetrics:
    """Figures of every test of a log, from one source (the measurement or the model)."""

    source: str
    """``"measured"`` or ``"model"``."""
    steps: tuple[dict[str, Any], ...]
    """One record per step test (:func:`step_record`), with its test index ``test``."""
    bode: tuple[BodeCurve, ...]
    """Frequency responses: one per offset of stepped sines, one per chirp."""
    transparency: tuple[TransparencyCurve, ...]
    """One per constant reference with imposed motion."""

    def records(self) -> dict[str, list[dict[str, Any]]]:
        """``{"step": [...], "bode": [...], "transparency": [...]}``."""
        return {
            "step": [dict(r, source=self.source) for r in self.steps],
            "bode": [c.record(self.source) for c in self.bode],
            "transparency": [c.record(self.source) for c in self.transparency],
        }


def _cluster(keys: list[tuple[float, float]]) -> list[list[int]]:
    """Group (offset, amplitude) pairs that agree to 5 % of the amplitude / 10 % in amplitude."""
    groups: list[list[int]] = []
    for j, (o, a) in enumerate(keys):
        for g in groups:
            o0, a0 = keys[g[0]]
            if abs(o - o0) <= 0.05 * max(a0, 1e-9) and abs(a - a0) <= 0.1 * max(a0, 1e-9):
                g.append(j)
                break
        else:
            groups.append([j])
    return groups


def _curve_arrays(freqs, values) -> tuple[np.ndarray, np.ndarray]:
    """Sort by frequency; repeated frequencies (to 0.1 %) averaged."""
    order = np.argsort(freqs)
    f, v = np.asarray(freqs)[order], np.asarray(values)[order]
    out_f, out_v = [], []
    for fi, vi in zip(f, v, strict=True):
        if out_f and abs(fi / out_f[-1][-1] - 1) < 1e-3:
            out_f[-1].append(fi)
            out_v[-1].append(vi)
        else:
            out_f.append([fi])
            out_v.append([vi])
    return (np.array([np.mean(x) for x in out_f]),
            np.array([np.mean(x) for x in out_v], dtype=complex))  # fmt: skip


def chirp_curve(w: Window, test: ChirpTest, index: int, *, min_coherence: float) -> BodeCurve:
    """H1 estimate of a chirp window, averaged over log-spaced bands, low-coherence bands dropped.

    The chirp is one non-stationary record (each Welch segment would see only a part of the
    sweep), so the estimate takes the whole window as one segment (rectangular window; the
    window starts and ends in the holds around the sweep, at rest) and averages over
    frequency instead: bands of :data:`~nsea_control.logs.spectral.BANDS_PER_DECADE` per
    decade over the swept range, each with its coherence.
    """
    dt = (w.t[-1] - w.t[0]) / (w.t.size - 1)
    est = h1_estimate(w.tau_ref, w.tau, 1.0 / dt)
    f_lo, f_hi = test.f_lo_hz, min(test.f_hi_hz, 0.4 / dt)
    banded = band_average(est, f_lo, f_hi) if f_hi > f_lo else est.select(est.freqs_hz < 0)
    keep = banded.coherence >= min_coherence
    good: SpectralEstimate = banded.select(keep)
    return BodeCurve("chirp", test.offset_Nm, test.amplitude_Nm, good.freqs_hz, good.response,
                     good.coherence, (index,), int((~keep).sum()))  # fmt: skip


def measure_tests(
    tests: tuple[LogTest, ...],
    windows: list[Window | None],
    *,
    source: str,
    min_coherence: float = MIN_COHERENCE,
) -> LogMetrics:
    """The figures of every test from its window (``None``: not available from this source).

    Parameters
    ----------
    tests : tuple of LogTest
    windows : list of Window or None
        One per test.
    source : str
        ``"measured"`` or ``"model"``.
    min_coherence : float
        Coherence threshold of a chirp's bands.

    Returns
    -------
    LogMetrics
    """
    step_items: list[tuple[int, Window, StepTest]] = []
    sines: list[tuple[int, float, complex, float, float]] = []
    motions: list[tuple[int, float, complex, float, float]] = []
    chirps = []
    for j, (test, w) in enumerate(zip(tests, windows, strict=True)):
        if w is None:
            continue
        if isinstance(test, StepTest):
            step_items.append((j, w, test))
        elif isinstance(test, SineTest):
            t0 = float(w.t[test.i_measure - test.i_start])
            p_ref = _phasor(w.t, w.tau_ref, test.freq_hz, t0)
            p_tau = _phasor(w.t, w.tau, test.freq_hz, t0)
            sines.append((j, test.freq_hz, p_tau / p_ref, test.offset_Nm, test.amplitude_Nm))
        elif isinstance(test, ChirpTest):
            chirps.append(chirp_curve(w, test, j, min_coherence=min_coherence))
        elif isinstance(test, MotionTest):
            t0 = float(w.t[test.i_measure - test.i_start])
            p_q = _phasor(w.t, w.q, test.freq_hz, t0)
            p_e = _phasor(w.t, w.tau - w.tau_ref, test.freq_hz, t0)
            v_amp = 2 * np.pi * test.freq_hz * abs(p_q)
            motions.append((j, test.freq_hz, p_e, test.tau_ref_Nm, v_amp))
    recs = step_records([w for _, w, _ in step_items], [x for _, _, x in step_items])
    steps = [{"test": j, **r} for (j, _, _), r in zip(step_items, recs, strict=True)]
    bode = []
    for g in _cluster([(s[3], s[4]) for s in sines]):
        f, h = _curve_arrays([sines[k][1] for k in g], [sines[k][2] for k in g])
        bode.append(BodeCurve("stepped_sine", float(np.mean([sines[k][3] for k in g])),
                              float(np.mean([sines[k][4] for k in g])), f, h, None,
                              tuple(sines[k][0] for k in g)))  # fmt: skip
    bode += chirps
    transparency = []
    levels = [(m[3], 1.0) for m in motions]
    for g in _cluster(levels):
        f, e = _curve_arrays([motions[k][1] for k in g], [motions[k][2] for k in g])
        _, v = _curve_arrays([motions[k][1] for k in g], [motions[k][4] for k in g])
        transparency.append(TransparencyCurve(float(motions[g[0]][3]), f, e, v.real,
                                              tuple(motions[k][0] for k in g)))  # fmt: skip
    return LogMetrics(source, tuple(steps), tuple(bode), tuple(transparency))
