"""What a log holds: torque steps, stepped sines, a chirp, imposed output motion.

The reference ``tau_ref`` is cut into *flat* runs (constant to a tolerance, at least
:data:`MIN_FLAT_S` long) and *moving* runs between them:

- two flat runs meeting within :data:`MAX_TRANSITION` samples are a **step** (the test window
  runs from up to :data:`PRE_STEP_S` before it to the end of the new level's hold);
- a moving run is read through its extrema (peaks and troughs, prominence-filtered, refined by
  a parabola): half-periods that agree to :data:`FREQ_TOL` for at least two periods are a
  **stepped sine** at that frequency; a run whose half-periods sweep monotonically over at
  least a factor :data:`MIN_SWEEP` (and hold no stepped sine) is a **chirp**;
- a flat run over which ``q_rad`` moves is an **imposed-motion** (transparency) test: the same
  extrema reading of ``q`` gives its constant-frequency segments.

Everything is vectorised over samples; Python loops run over runs and segments only.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from ..exceptions import ConfigError
from ..metrics import fundamental
from .filters import median, swing_extrema
from .resample import UniformLog

__all__ = [
    "CHIRP_PAD_S",
    "FREQ_TOL",
    "MAX_NOTES",
    "MAX_TRANSITION",
    "MEASURE_FRACTION",
    "MIN_FLAT_S",
    "MIN_HOLD_S",
    "MIN_SWEEP",
    "PRE_STEP_S",
    "ChirpTest",
    "Detection",
    "LogTest",
    "MotionTest",
    "SineTest",
    "StepTest",
    "detect_tests",
    "flat_runs",
]

MIN_FLAT_S = 0.02
"""Shortest constant stretch of the reference that counts as a hold [s] (also >= 20 samples)."""
MAX_TRANSITION = 3
"""Most samples between two holds for the change to be a step (a jump logged mid-way)."""
MIN_HOLD_S = 0.02
"""Shortest hold after a step for its metrics [s]."""
PRE_STEP_S = 0.05
"""Time kept before a step in its test window [s] (the step study's ``t_step_s``)."""
FREQ_TOL = 0.01
"""Relative change between consecutive half-periods that still is one frequency."""
CHIRP_PAD_S = 0.2
"""Time of the holds before and after a chirp taken into its window [s]."""
MIN_SWEEP = 1.5
"""Smallest ratio of highest to lowest frequency of a chirp."""
MEASURE_FRACTION = 1.0 / 3.0
"""Fraction of a constant-frequency segment's whole periods analysed (the last ones; the first
two thirds settle, as the tracking study's 4 settle + 2 measured periods)."""
MAX_NOTES = 10
"""Notes kept about stretches not analysed (the rest counted)."""
_REL_TOL = 1e-6
"""Flat: sample-to-sample change below this fraction of the reference's span (+ 1e-12 Nm)."""


def nm(value: float) -> str:
    """A torque for labels, to the mNm (an offset of 0 read back as 3e-5 Nm prints "0").

    Examples
    --------
    >>> nm(2.9e-5), nm(9.0001), nm(-0.25)
    ('0', '9', '-0.25')
    """
    return f"{round(float(value), 3) + 0.0:g}"


@dataclass(frozen=True)
class LogTest:
    """A test found in a log: its kind and its window of samples ``[i_start, i_end)``."""

    kind: ClassVar[str] = ""
    i_start: int
    """First sample of the test window."""
    i_end: int
    """One past its last sample."""

    def describe(self) -> str:  # pragma: no cover - every kind overrides it
        """One line for tables."""
        return self.kind

    def to_dict(self, t: np.ndarray) -> dict[str, Any]:
        """Flat record: kind, window times [s] and the kind's own fields."""
        out = {"kind": self.kind, "t_start_s": float(t[self.i_start]),
               "t_end_s": float(t[self.i_end - 1])}  # fmt: skip
        for name in self.__dataclass_fields__:
            if name not in ("i_start", "i_end"):
                out[name] = getattr(self, name)
        out["description"] = self.describe()
        return out


@dataclass(frozen=True)
class StepTest(LogTest):
    """A step of the reference from one hold to the next."""

    kind: ClassVar[str] = "step"
    i_step: int
    """First sample at (or past) the new level."""
    t_step_s: float
    """Time of that sample [s]."""
    tau_from_Nm: float
    """Level before [Nm]."""
    tau_to_Nm: float
    """Level after [Nm]."""

    def describe(self) -> str:
        return f"step {self.tau_from_Nm:g} -> {self.tau_to_Nm:g} Nm at {self.t_step_s:.4g} s"


@dataclass(frozen=True)
class SineTest(LogTest):
    """A segment of the reference at one frequency (a stepped-sine point)."""

    kind: ClassVar[str] = "sine"
    i_measure: int
    """First sample of the analysed window (the last whole periods up to ``i_end``)."""
    freq_hz: float
    """Frequency [Hz] (from the extrema: periods counted over their span)."""
    offset_Nm: float
    """Mean of the reference [Nm] (from the extrema)."""
    amplitude_Nm: float
    """Amplitude of the reference [Nm] (from the extrema)."""
    periods: float
    """Periods between the segment's first and last extremum."""

    def describe(self) -> str:
        return (f"sine {self.freq_hz:.4g} Hz, {nm(self.offset_Nm)} +- {nm(self.amplitude_Nm)} "
                f"Nm, {self.periods:.3g} periods")  # fmt: skip


@dataclass(frozen=True)
class ChirpTest(LogTest):
    """A run of the reference sweeping its frequency."""

    kind: ClassVar[str] = "chirp"
    f_lo_hz: float
    """Lowest instantaneous frequency [Hz]."""
    f_hi_hz: float
    """Highest instantaneous frequency [Hz]."""
    offset_Nm: float
    """Mean of the reference [Nm]."""
    amplitude_Nm: float
    """Amplitude of the reference [Nm] (median over the half-periods)."""

    def describe(self) -> str:
        return (f"chirp {self.f_lo_hz:.3g} to {self.f_hi_hz:.3g} Hz, {nm(self.offset_Nm)} +- "
                f"{nm(self.amplitude_Nm)} Nm")  # fmt: skip


@dataclass(frozen=True)
class MotionTest(LogTest):
    """Imposed output motion at one frequency under a constant reference (transparency)."""

    kind: ClassVar[str] = "transparency"
    i_measure: int
    """First sample of the analysed window."""
    freq_hz: float
    """Frequency of the output motion [Hz]."""
    tau_ref_Nm: float
    """The constant reference [Nm]."""
    periods: float
    """Periods in the segment."""

    def describe(self) -> str:
        return (f"output motion {self.freq_hz:.4g} Hz at tau_ref {self.tau_ref_Nm:g} Nm, "
                f"{self.periods:.3g} periods")  # fmt: skip


@dataclass(frozen=True)
class Detection:
    """The tests of a log, in time order, and what was seen but not analysed."""

    tests: tuple[LogTest, ...]
    """Every test found."""
    notes: tuple[str, ...]
    """Stretches that looked like a test but were not analysed, and why."""

    def of_kind(self, kind: str) -> list[LogTest]:
        """The tests of one kind (``"step"``, ``"sine"``, ``"chirp"``, ``"transparency"``)."""
        return [t for t in self.tests if t.kind == kind]

    @property
    def kinds(self) -> tuple[str, ...]:
        """Kinds present, in a fixed order."""
        have = {t.kind for t in self.tests}
        return tuple(k for k in ("step", "sine", "chirp", "transparency") if k in have)


# --- runs ------------------------------------------------------------------------------------
def _runs(mask: np.ndarray) -> np.ndarray:
    """``[start, end)`` of every run of True, shape (n_runs, 2)."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.stack([np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)], axis=1)


def flat_runs(x: np.ndarray, *, tol: float, min_len: int) -> np.ndarray:
    """Stretches where ``x`` stays constant to ``tol``: ``[start, end)`` sample ranges.

    Parameters
    ----------
    x : ndarray, shape (n,)
    tol : float
        Largest sample-to-sample change inside a flat stretch.
    min_len : int
        Fewest samples of a flat stretch.

    Returns
    -------
    ndarray of int, shape (n_runs, 2)

    Examples
    --------
    >>> flat_runs(np.array([0, 0, 0, 1, 1, 1, 1, 2, 3]), tol=0.0, min_len=3).tolist()
    [[0, 3], [3, 7]]
    """
    same = np.abs(np.diff(x)) <= tol  # same[i]: x[i + 1] continues x[i]
    pairs = _runs(same)
    runs = np.stack([pairs[:, 0], pairs[:, 1] + 1], axis=1) if pairs.size else pairs
    return runs[(runs[:, 1] - runs[:, 0]) >= min_len].reshape(-1, 2)


# --- extrema and frequencies ----------------------------------------------------------------
def _extrema(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Alternating peaks and troughs of ``x``: times (parabola-refined), values, +1/-1.

    An extremum must stand out by more than the record's noise (6 sigma of its second
    differences), three quantisation steps (an encoder toggling between two counts) and 1e-4 of
    the record's span, whatever its own amplitude (a position under a constant-velocity-amplitude
    sweep shrinks as 1/f).
    """
    if x.size < 5 or np.ptp(x) <= 0:
        return np.empty(0), np.empty(0), np.empty(0)
    d = np.abs(np.diff(x))
    quantum = float(d[d > 0].min())
    d2 = np.diff(x, 2)
    sigma = 1.4826 * float(median(np.abs(d2 - median(d2)))) / np.sqrt(6.0)
    prom = max(6.0 * sigma, 3.0 * quantum, 1e-4 * float(np.ptp(x)))
    pos, values, sign = swing_extrema(x, prom)
    dt = (t[-1] - t[0]) / (t.size - 1)
    return t[0] + pos * dt, values, sign


@dataclass(frozen=True)
class _Segment:
    t0: float  # first extremum [s]
    t1: float  # last extremum [s]
    freq: float
    offset: float
    amplitude: float


def _constant_segments(times, values) -> tuple[list[_Segment], np.ndarray]:
    """Constant-frequency segments of alternating extrema, and the frequency of every period.

    Periods are read peak to peak and trough to trough (a waveform whose rise and fall differ,
    or a bias between peaks and troughs, leaves them exact where half-periods alternate).
    """
    if times.size < 5:
        return [], np.empty(0)
    f = 1.0 / (times[2:] - times[:-2])  # period starting at extremum i
    change = np.abs(f[1:] / f[:-1] - 1.0) > FREQ_TOL
    group = np.concatenate([[0], np.cumsum(change)])
    segments = []
    for g in np.unique(group):
        members = np.flatnonzero(group == g)
        if members.size < 3:  # two periods at least: extrema a .. a + 4
            continue
        fg = f[members]
        if fg.max() / fg.min() - 1.0 > 1.5 * FREQ_TOL:  # drifting: part of a sweep
            continue
        a, b = members[0], members[-1] + 2  # extrema a..b
        freq = 0.5 * (b - a) / (times[b] - times[a])
        v = values[a : b + 1]
        swing = np.abs(np.diff(v))
        mid = 0.5 * (v[1:] + v[:-1])
        segments.append(_Segment(times[a], times[b], float(freq),
                                 float(median(mid)), float(0.5 * median(swing))))  # fmt: skip
    return segments, f


def _sweep_ends(times: np.ndarray, f: np.ndarray) -> tuple[float, float]:
    """Frequencies at the two ends of a sweep [Hz]: the period estimates (each the mean over a
    period, at its middle extremum) extrapolated in log f over time to a quarter period before
    the first extremum and after the last (at most a factor 2 beyond the nearest estimate)."""
    mid = times[1:-1]
    out = []
    for sel, edge in ((slice(0, 3), times[0] - 0.25 / f[0]), (slice(-3, None),
                                                            times[-1] + 0.25 / f[-1])):  # fmt: skip
        slope, icpt = np.polyfit(mid[sel], np.log(f[sel]), 1)
        near = f[sel][0] if sel.start == 0 else f[sel][-1]
        out.append(float(np.clip(np.exp(icpt + slope * edge), near / 2, near * 2)))
    return out[0], out[1]


def _is_sweep(f: np.ndarray) -> bool:
    if f.size < 6 or f.max() / f.min() < MIN_SWEEP:
        return False
    d = np.diff(np.log(f))
    big = d[np.abs(d) > 1e-4]
    if big.size == 0:
        return False
    up = np.mean(big > 0)
    return bool(max(up, 1.0 - up) >= 0.9)


def _snap(value: float, scale: float, rel: float = 1e-6) -> float:
    """``value``, or 0 when it is zero to ``rel`` of ``scale`` (an offset of 0 Nm read back)."""
    return 0.0 if abs(value) <= rel * abs(scale) else float(value)


def _index(t: np.ndarray, time: float) -> int:
    return int(np.clip(np.searchsorted(t, time - 1e-9 * (t[1] - t[0])), 0, t.size))


def _periodic_tests(t, x, i0, i1, kind, level=None) -> tuple[list[LogTest], list[str]]:
    """Stepped-sine (or motion) segments, or a chirp, of ``x`` over ``[i0, i1)``."""
    tt, xx = t[i0:i1], x[i0:i1]
    times, values, _ = _extrema(tt, xx)
    segments, f = _constant_segments(times, values)
    tests: list[LogTest] = []
    notes: list[str] = []
    covered = sum(s.t1 - s.t0 for s in segments)
    what = "q_rad" if kind == "transparency" else "tau_ref_Nm"
    span = f"{tt[0]:.4g} to {tt[-1]:.4g} s"
    if kind == "sine" and segments and covered < 0.5 * (tt[-1] - tt[0]) and _is_sweep(f):
        segments = []
    if not segments:
        if kind == "sine" and _is_sweep(f):
            v = values
            amp = float(0.5 * median(np.abs(np.diff(v))))
            f_a, f_b = _sweep_ends(times, f)
            tests.append(ChirpTest(i0, i1, min(f_a, f_b), max(f_a, f_b),
                                   _snap(float(median(0.5 * (v[1:] + v[:-1]))), amp, 1e-3),
                                   amp))  # fmt: skip
        else:
            notes.append(f"{what} {span}: moves, but neither at a constant frequency for two "
                         "periods nor sweeping: not analysed")  # fmt: skip
        return tests, notes
    for s in segments:
        # the window: from a quarter period before the first extremum (where the segment's
        # sine starts when it starts from its offset) to the last extremum, not beyond (the
        # next segment may start there); the analysed periods: whole ones, ending at it
        a = max(i0, _index(t, s.t0 - 0.25 / s.freq))
        b = min(i1, int(np.searchsorted(t, s.t1 + 1e-9 * (t[1] - t[0]), side="right")))
        periods = (s.t1 - s.t0) * s.freq
        n_meas = max(1, int(np.floor(periods * MEASURE_FRACTION + 1e-6)))
        m = max(a, _index(t, s.t1 - n_meas / s.freq))
        if kind == "sine":  # offset and amplitude: least squares over the analysed periods
            mean, phasor = fundamental(t[a:b], x[a:b][None], s.freq, t_start=float(t[m]))
            tests.append(SineTest(a, b, m, s.freq, _snap(mean[0], s.amplitude, 1e-4),
                                  float(abs(phasor[0])), float(periods)))  # fmt: skip
        else:
            tests.append(MotionTest(a, b, m, s.freq, float(level), float(periods)))
    return tests, notes


# --- the detector ----------------------------------------------------------------------------
def detect_tests(log: UniformLog) -> Detection:
    """Find the steps, stepped sines, chirps and imposed-motion tests of a log.

    Parameters
    ----------
    log : UniformLog

    Returns
    -------
    Detection

    Raises
    ------
    ConfigError
        When the log holds no test (naming ``tau_ref_Nm``, and ``q_rad`` when present).

    Examples
    --------
    >>> from nsea_control.logs.resample import Resampling
    >>> t = np.arange(0, 1.0, 1e-3)
    >>> ref = np.where(t < 0.3, 0.0, 1.0)
    >>> grid = Resampling(False, 1e-3, t.size, t.size, 0, 0, 1e-3, (1e-3, 1e-3))
    >>> d = detect_tests(UniformLog(t, ref, ref, None, None, None, grid, "log.csv"))
    >>> [x.describe() for x in d.tests]
    ['step 0 -> 1 Nm at 0.3 s']
    """
    t, ref, dt = log.t, log.tau_ref, log.dt
    span = float(np.ptp(ref))
    tol = _REL_TOL * span + 1e-12
    min_flat = max(20, round(MIN_FLAT_S / dt))
    flats = flat_runs(ref, tol=tol, min_len=min_flat)
    tests: list[LogTest] = []
    notes: list[str] = []
    levels = [median(ref[a:b]) for a, b in flats]
    n_pre = max(1, round(PRE_STEP_S / dt))
    min_hold = max(20, round(MIN_HOLD_S / dt))
    # steps between holds; moving stretches between holds that are not steps
    moving = []  # (start of the hold before, start, end, end of the hold after)
    prev_end, prev_start = 0, 0
    for k, (a, b) in enumerate(flats):
        if a - prev_end > MAX_TRANSITION or (k == 0 and a > 0):
            moving.append((prev_start, prev_end, a, b))
        if k > 0:
            pa, pb = flats[k - 1]
            if a - pb <= MAX_TRANSITION:
                jump = levels[k] - levels[k - 1]
                if abs(jump) > max(1e-3 * span, 100 * tol):
                    if b - a >= min_hold:
                        tests.append(StepTest(max(pa, pb - n_pre), b, pb, float(t[pb]),
                                              levels[k - 1], levels[k]))  # fmt: skip
                    else:
                        notes.append(f"step at {t[pb]:.4g} s: held {1e3 * (b - a) * dt:.3g} ms "
                                     f"only (fewer than {1e3 * min_hold * dt:.3g} ms): not "
                                     "analysed")  # fmt: skip
        prev_end, prev_start = b, a
    if len(flats) == 0:
        moving = [(0, 0, t.size, t.size)]
    elif prev_end < t.size - MAX_TRANSITION:
        moving.append((prev_start, prev_end, t.size, t.size))
    n_pad = round(CHIRP_PAD_S / dt)
    for lo, a, b, hi in moving:
        if b - a < 20:
            continue
        # split at jumps inside the moving stretch (a new offset): a change 10 times larger
        # than those of the two samples on either side
        d = np.abs(np.diff(ref[a:b]))
        pad = np.concatenate([[0.0, 0.0], d, [0.0, 0.0]])
        near = np.maximum.reduce([pad[:-4], pad[1:-3], pad[3:-1], pad[4:]])
        cuts = np.flatnonzero((d > 10 * near) & (d > 1e-3 * span)) + a + 1
        bounds = [a, *cuts.tolist(), b]
        for c0, c1 in itertools.pairwise(bounds):
            if c1 - c0 >= 20:
                found, why = _periodic_tests(t, ref, c0, c1, "sine")
                # a chirp's window takes in the holds around it (up to CHIRP_PAD_S): the
                # response starts and ends at rest, so the record holds all of it
                found = [replace(x, i_start=max(lo, x.i_start - n_pad) if c0 == a else c0,
                                 i_end=min(hi, x.i_end + n_pad) if c1 == b else c1)
                         if isinstance(x, ChirpTest) else x for x in found]  # fmt: skip
                tests += found
                notes += why
    if log.q is not None:
        q = log.q
        dq = np.abs(np.diff(q))
        quantum = float(dq[dq > 0].min()) if np.any(dq > 0) else 0.0
        d2 = np.diff(q, 2)
        sigma = 1.4826 * float(median(np.abs(d2 - median(d2)))) / np.sqrt(6.0)
        moving_q = max(1e-4, 5 * quantum, 10 * sigma)  # [rad]: beyond encoder steps and noise
        for a, b in flats:
            seg = q[a:b]
            if np.ptp(seg) > moving_q:
                found, why = _periodic_tests(t, q, a, b, "transparency",
                                             level=median(ref[a:b]))  # fmt: skip
                tests += found
                notes += why
    if not tests:
        cols = "tau_ref_Nm" + (", q_rad" if log.q is not None else "")
        seen = ("; " + "; ".join(notes)) if notes else ""
        raise ConfigError(cols, "no test found in the log: no step between holds of "
                          f"{1e3 * MIN_FLAT_S:g} ms, no sine of two periods at one frequency, "
                          "no chirp" + (", no output motion at a constant reference"
                                        if log.q is not None else "") + seen,
                          "steps, stepped sines or a chirp in tau_ref_Nm, or output motion in "
                          "q_rad under a constant tau_ref_Nm", log.source)  # fmt: skip
    tests.sort(key=lambda x: x.i_start)
    if len(notes) > MAX_NOTES:
        notes = [*notes[:MAX_NOTES], f"... and {len(notes) - MAX_NOTES} more such stretches"]
    return Detection(tuple(tests), tuple(notes))
