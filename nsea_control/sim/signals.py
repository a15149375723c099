"""Signals of a run: the torque reference and the imposed output motion, compiled.

Each signal has per-scenario parameters (arrays broadcast over the batch) and is evaluated by the
compiled integrator at every stage time, by the scipy reference and by ``__call__`` in numpy.
A signal occupies ``SIG_F = 8`` floats of a scenario's signal row (kind, three parameters, the
blob offset and length of a table); slot ``SLOT_REF`` is the torque reference, ``SLOT_MOTION``
the output motion.

- :class:`StepSignal`: ``before`` until ``t_step``, ``after`` from ``t_step`` on (inclusive, to
  1e-12 s, so that a step at a grid time acts from that grid time);
- :class:`SineSignal`: ``offset + amplitude sin(2 pi f t)``;
- :class:`PiecewiseConstant`: a sequence of levels switching at given times (a step sequence);
- :class:`TableSignal`: linear interpolation in a table of samples (a recorded reference),
  held at the end values outside it; shared, or one table per scenario on common times;
- :class:`SineVelocityMotion`: output velocity ``q' = A sin(2 pi f t)`` from rest,
  ``q = A/(2 pi f) (1 - cos(2 pi f t))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._jit import njit, njit_inline, table_get
from ..exceptions import SimulationError
from ..model.blob import Blob

__all__ = [
    "FixedMotion",
    "PiecewiseConstant",
    "Signal",
    "SineSignal",
    "SineVelocityMotion",
    "StepSignal",
    "TableSignal",
    "motion_value",
    "reference_value",
]

SIG_F = 8
N_SF = 16
SLOT_REF = 0
SLOT_MOTION = 1
N_SLOTS = 2
_REF = SLOT_REF * SIG_F
_MOT = SLOT_MOTION * SIG_F

KIND_STEP = 0
KIND_SINE = 1
KIND_PWC = 2
KIND_NONE = 3
KIND_SINE_VELOCITY = 4
KIND_TABLE = 5
_STEP_TOL = 1e-12


def _column(value, n: int, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim > 1 or (a.ndim == 1 and a.size not in (1, n)):
        raise SimulationError(f"{name}: got {a.size} values for {n} scenarios")
    return np.broadcast_to(a.ravel() if a.ndim else a, (n,))


class Signal:
    """Base of the run signals: ``pack`` writes a slot of the signal rows."""

    kind: int
    breakpoints: tuple[float, ...] = ()
    """Times where the signal jumps [s] (the scipy reference integrates up to them)."""

    def pack(self, sf: np.ndarray, slot: int, blob: Blob) -> None:
        """Write this signal into slot ``slot`` of the signal rows ``sf``, shape (B, N_SF)."""
        n = sf.shape[0]
        f0 = slot * SIG_F
        sf[:, f0] = self.kind
        for j, column in enumerate(self._columns(n)):
            sf[:, f0 + 1 + j] = column
        table = self._table()
        if table is not None:
            sf[:, f0 + 4] = blob.add(table)
            sf[:, f0 + 5] = table.size // 2 if self.kind == KIND_TABLE else self.times.size

    def _columns(self, n: int) -> list[np.ndarray]:
        return []

    def _table(self) -> np.ndarray | None:
        """The signal's table for the blob, if it has one."""
        return None


@dataclass(frozen=True)
class StepSignal(Signal):
    """Per-scenario step ``before -> after`` at ``t_step`` [s]."""

    before: np.ndarray
    """Value before the step, shape (n_scenarios,) or scalar."""
    after: np.ndarray
    """Value from the step on, shape (n_scenarios,) or scalar."""
    t_step: float
    """Step time [s]."""
    kind = KIND_STEP

    def __call__(self, t):
        return np.where(np.asarray(t) >= self.t_step - _STEP_TOL, self.after, self.before)

    @property
    def breakpoints(self) -> tuple[float, ...]:  # type: ignore[override]
        return (float(self.t_step),)

    def _columns(self, n):
        return [_column(self.before, n, "before"), _column(self.after, n, "after"),
                np.full(n, float(self.t_step))]  # fmt: skip


@dataclass(frozen=True)
class SineSignal(Signal):
    """``offset + amplitude sin(2 pi freq_hz t)``, parameters per scenario (broadcastable)."""

    offset: np.ndarray
    """Offset, shape (n_scenarios,) or scalar."""
    amplitude: np.ndarray
    """Amplitude, shape (n_scenarios,) or scalar."""
    freq_hz: np.ndarray
    """Frequency [Hz], shape (n_scenarios,) or scalar."""
    kind = KIND_SINE

    def __call__(self, t):
        return self.offset + self.amplitude * np.sin((2.0 * np.pi * self.freq_hz) * t)

    def _columns(self, n):
        return [_column(self.offset, n, "offset"), _column(self.amplitude, n, "amplitude"),
                _column(self.freq_hz, n, "freq_hz")]  # fmt: skip


@dataclass(frozen=True)
class PiecewiseConstant(Signal):
    """``values[0]`` until ``times[0]``, then ``values[j + 1]`` from ``times[j]`` on; shared by
    every scenario of the batch."""

    times: np.ndarray = field(repr=False)
    """Switching times [s], increasing, shape (m,)."""
    values: np.ndarray = field(repr=False)
    """Levels, shape (m + 1,)."""
    kind = KIND_PWC

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float).ravel()
        v = np.asarray(self.values, dtype=float).ravel()
        if v.size != t.size + 1 or np.any(np.diff(t) <= 0):
            raise SimulationError("PiecewiseConstant: needs increasing times and one more value")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", v)

    def __call__(self, t):
        idx = np.searchsorted(self.times, np.asarray(t) + _STEP_TOL, side="right")
        return self.values[idx]

    @property
    def breakpoints(self) -> tuple[float, ...]:  # type: ignore[override]
        return tuple(float(v) for v in self.times)

    def _table(self) -> np.ndarray:
        return np.concatenate([self.times, self.values])


@dataclass(frozen=True)
class TableSignal(Signal):
    """Linear interpolation in ``(times, values)``, held at the end values outside the table:
    one table shared by every scenario, or one row of values per scenario on common times."""

    times: np.ndarray = field(repr=False)
    """Sample times [s], strictly increasing, shape (m,), m >= 2."""
    values: np.ndarray = field(repr=False)
    """Values at those times, shape (m,) (shared) or (n_scenarios, m) (one row per scenario)."""
    kind = KIND_TABLE

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float).ravel()
        v = np.asarray(self.values, dtype=float)
        v = v.ravel() if v.ndim < 2 else v
        if v.ndim > 2 or v.shape[-1] != t.size or t.size < 2 or np.any(np.diff(t) <= 0):
            raise SimulationError(
                "TableSignal: needs >= 2 strictly increasing times, one value each (per "
                "scenario: values of shape (n_scenarios, m))"
            )
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", v)

    def __call__(self, t):
        if self.values.ndim == 1:
            return np.interp(t, self.times, self.values)
        # per scenario, the compiled formula: v0 + (t - t0) / (t1 - t0) (v1 - v0), held outside
        rows = self.values.shape[0]
        tt = np.asarray(t, dtype=float)
        self._check_rows(tt.size if tt.ndim else rows)
        tt = np.broadcast_to(tt, (rows,))
        times = self.times
        lo = np.clip(np.searchsorted(times, tt, side="right") - 1, 0, times.size - 2)
        v0 = self.values[np.arange(rows), lo]
        v1 = self.values[np.arange(rows), lo + 1]
        inner = v0 + (tt - times[lo]) / (times[lo + 1] - times[lo]) * (v1 - v0)
        return np.where(tt <= times[0], self.values[:, 0],
                        np.where(tt >= times[-1], self.values[:, -1], inner))  # fmt: skip

    def pack(self, sf: np.ndarray, slot: int, blob: Blob) -> None:
        """Write the signal rows; a per-scenario table puts each row's table in the blob."""
        if self.values.ndim == 1:
            super().pack(sf, slot, blob)
            return
        self._check_rows(sf.shape[0])
        f0 = slot * SIG_F
        sf[:, f0] = self.kind
        for b, row in enumerate(self.values):
            sf[b, f0 + 4] = blob.add(np.concatenate([self.times, row]))
        sf[:, f0 + 5] = self.times.size

    def _check_rows(self, n: int) -> None:
        if self.values.shape[0] != n:
            raise SimulationError(f"TableSignal: got {self.values.shape[0]} rows of values for "
                                  f"{n} scenarios")  # fmt: skip

    def _table(self) -> np.ndarray:
        return np.concatenate([self.times, self.values])


@dataclass(frozen=True)
class FixedMotion(Signal):
    """No output motion (``q = 0``)."""

    kind = KIND_NONE

    def __call__(self, t):
        z = np.zeros(np.shape(t))
        return z, z


@dataclass(frozen=True)
class SineVelocityMotion(Signal):
    """Imposed output motion with velocity ``q_dot = amplitude sin(2 pi f t)`` and ``q(0) = 0``."""

    amplitude: np.ndarray
    """Velocity amplitude [rad/s], shape (n_scenarios,) or scalar."""
    freq_hz: np.ndarray
    """Frequency [Hz], shape (n_scenarios,) or scalar."""
    kind = KIND_SINE_VELOCITY

    def __call__(self, t):
        w = 2.0 * np.pi * np.asarray(self.freq_hz, dtype=float)
        wt = w * t
        return (self.amplitude / w) * (1.0 - np.cos(wt)), self.amplitude * np.sin(wt)

    def _columns(self, n):
        return [_column(self.amplitude, n, "amplitude"), _column(self.freq_hz, n, "freq_hz")]


@njit_inline
def reference_value(sig, blob, t):
    """The torque reference (slot ``SLOT_REF`` of the signal row ``sig``) at ``t`` [s]."""
    kind = sig[_REF]
    if kind == KIND_STEP:
        return sig[_REF + 2] if t >= sig[_REF + 3] - _STEP_TOL else sig[_REF + 1]
    if kind == KIND_SINE:
        return sig[_REF + 1] + sig[_REF + 2] * math.sin((2.0 * math.pi * sig[_REF + 3]) * t)
    if kind == KIND_PWC:
        return _pwc_value(blob, int(sig[_REF + 4]), int(sig[_REF + 5]), t)
    if kind == KIND_TABLE:
        return _table_value(blob, int(sig[_REF + 4]), int(sig[_REF + 5]), t)
    return 0.0


@njit
def _pwc_value(blob, off, m, t):
    j = 0
    while j < m and t + _STEP_TOL >= table_get(blob, off + j):
        j += 1
    return table_get(blob, off + m + j)


@njit
def _table_value(blob, off, m, t):
    """Linear interpolation at ``t`` in the ``m`` times and values at ``table_get(blob, off:)``."""
    if t <= table_get(blob, off):
        return table_get(blob, off + m)
    if t >= table_get(blob, off + m - 1):
        return table_get(blob, off + 2 * m - 1)
    lo, hi = 0, m - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if table_get(blob, off + mid) <= t:
            lo = mid
        else:
            hi = mid
    t0, t1 = table_get(blob, off + lo), table_get(blob, off + hi)
    v0, v1 = table_get(blob, off + m + lo), table_get(blob, off + m + hi)
    return v0 + (t - t0) / (t1 - t0) * (v1 - v0)


@njit_inline
def motion_value(sig, t):
    """Output angle [rad] and rate [rad/s] of the motion (slot ``SLOT_MOTION``) at ``t`` [s]."""
    if sig[_MOT] == KIND_SINE_VELOCITY:
        amp = sig[_MOT + 1]
        w = 2.0 * math.pi * sig[_MOT + 2]
        wt = w * t
        return (amp / w) * (1.0 - math.cos(wt)), amp * math.sin(wt)
    return 0.0, 0.0
