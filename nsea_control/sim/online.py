"""Figures computed while integrating, so that a batch never keeps every sample.

Step figures (:func:`step_update`) follow :func:`nsea_control.metrics.step_metrics` sample for
sample (same crossing interpolation, same settling band rule), and the fundamental sums
(:func:`fundamental_update`) are the right-hand side of the least-squares fit of
:func:`nsea_control.metrics.fundamental` (mean, fundamental and three harmonics); the normal
equations are solved after the run (:func:`fundamental_phasor`). ``tests/test_sim_online.py``
holds both against the offline functions on recorded runs.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit_inline, tuple_setitem

__all__ = [
    "FUND_START",
    "N_FUND",
    "N_STEP_ACC",
    "STEP_START",
    "fundamental_phasor",
    "fundamental_update",
    "step_figures",
    "step_update",
]

# step accumulator slots
_PREV_T, _PREV_Z, _HAVE_PREV = 0, 1, 2
_LO, _HI = 3, 4  # first crossing times of 10 % and 90 % (NaN: not yet)
_DEFER_LO, _DEFER_HI = 5, 6  # reached at the very first sample: interpolate with the next
_ZMAX, _ANY_OUT, _E0, _T0, _E1, _T1, _PENDING = 7, 8, 9, 10, 11, 12, 13
_NONFINITE, _TAIL, _Y_LAST = 14, 15, 16
N_STEP_ACC = 17
_BAND = 0.02
_RISE = (0.1, 0.9)

# fundamental accumulator slots: 9 sums, sample count, first window time
N_FUND = 11
_HARMONICS = 4


STEP_START = (0.0, 0.0, 0.0, np.nan, np.nan, 0.0, 0.0, -np.inf, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
              0.0, 0.0, 0.0)  # fmt: skip
"""The step accumulator before the first sample."""
FUND_START = (0.0,) * N_FUND
"""A fundamental accumulator before the first sample."""


@njit_inline
def _crossing(t0, z0, t1, z1, level):
    frac = (level - z0) / (z1 - z0) if z1 != z0 else 0.0
    if frac != frac:
        return np.nan
    return t0 + min(max(frac, 0.0), 1.0) * (t1 - t0)


@njit_inline
def _rise_update(acc, slot, defer, level, t, z, after):
    if acc[defer] > 0.0:
        acc = tuple_setitem(acc, slot, _crossing(acc[_PREV_T], acc[_PREV_Z], t, z, level))
        return tuple_setitem(acc, defer, 0.0)
    if acc[slot] != acc[slot] and after and z >= level:
        if acc[_HAVE_PREV] > 0.0:
            return tuple_setitem(acc, slot, _crossing(acc[_PREV_T], acc[_PREV_Z], t, z, level))
        acc = tuple_setitem(acc, defer, 1.0)
        return tuple_setitem(acc, slot, -np.inf)  # found; its time comes with the next sample
    return acc


@njit_inline
def _band_update(acc, z, t):
    if z != z:
        acc = tuple_setitem(acc, _ZMAX, np.nan)
    elif z > acc[_ZMAX]:
        acc = tuple_setitem(acc, _ZMAX, z)
    err = abs(z - 1.0)
    if not (err <= _BAND):
        acc = tuple_setitem(acc, _ANY_OUT, 1.0)
        acc = tuple_setitem(acc, _E0, err - _BAND)
        acc = tuple_setitem(acc, _T0, t)
        return tuple_setitem(acc, _PENDING, 1.0)
    if acc[_PENDING] > 0.0:
        acc = tuple_setitem(acc, _E1, err - _BAND)
        acc = tuple_setitem(acc, _T1, t)
        return tuple_setitem(acc, _PENDING, 0.0)
    return acc


@njit_inline
def step_update(acc, t, y, spec):
    """The accumulator after the sample ``(t, y)``; ``spec = (t_step, y_from, y_to, t_tail)``."""
    t_step, y_from, y_to, t_tail = spec
    z = (y - y_from) / (y_to - y_from)
    after = t >= t_step - 1e-12
    acc = _rise_update(acc, _LO, _DEFER_LO, _RISE[0], t, z, after)
    acc = _rise_update(acc, _HI, _DEFER_HI, _RISE[1], t, z, after)
    if z != z or math.isinf(z):
        acc = tuple_setitem(acc, _NONFINITE, 1.0)
    if after:
        acc = _band_update(acc, z, t)
    if t >= t_tail:
        e = abs(y - y_to)
        if e != e or e > acc[_TAIL]:
            acc = tuple_setitem(acc, _TAIL, e)
    acc = tuple_setitem(acc, _PREV_T, t)
    acc = tuple_setitem(acc, _PREV_Z, z)
    acc = tuple_setitem(acc, _HAVE_PREV, 1.0)
    return tuple_setitem(acc, _Y_LAST, y)


def step_figures(acc: np.ndarray, spec: np.ndarray) -> dict[str, np.ndarray]:
    """Rise time, settling time [s], overshoot [%], final error and tail error per scenario.

    Parameters
    ----------
    acc : ndarray, shape (n_scenarios, N_STEP_ACC)
    spec : ndarray, shape (n_scenarios, 4)
        ``(t_step, y_from, y_to, t_tail)`` per scenario.
    """
    t_step, y_to = spec[:, 0], spec[:, 2]
    rise = acc[:, _HI] - acc[:, _LO]
    e0, e1 = acc[:, _E0], acc[:, _E1]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(e0 != e1, e0 / (e0 - e1), 0.0)
    t_enter = acc[:, _T0] + np.clip(frac, 0.0, 1.0) * (acc[:, _T1] - acc[:, _T0])
    settling = np.where(acc[:, _ANY_OUT] > 0, t_enter - t_step, 0.0)
    ok = (acc[:, _PENDING] == 0) & (acc[:, _NONFINITE] == 0)
    settling = np.where(ok, settling, np.nan)
    overshoot = 100.0 * np.maximum(acc[:, _ZMAX] - 1.0, 0.0)
    return {
        "rise_time_s": rise,
        "settling_time_s": settling,
        "overshoot_pct": overshoot,
        "steady_state_error": acc[:, _Y_LAST] - y_to,
        "tail_error": acc[:, _TAIL],
    }


@njit_inline
def fundamental_update(acc, t, y, freq_hz, t_start):
    """The accumulator after the sample ``(t, y)`` (unchanged before ``t_start``)."""
    if t < t_start - 1e-12:
        return acc
    if acc[9] == 0.0:
        acc = tuple_setitem(acc, 10, t)
    acc = tuple_setitem(acc, 9, acc[9] + 1.0)
    acc = tuple_setitem(acc, 0, acc[0] + y)
    wt = (2.0 * math.pi * freq_hz) * (t - acc[10])
    c1, s1 = math.cos(wt), math.sin(wt)
    c, s = c1, s1
    for h in range(_HARMONICS):
        acc = tuple_setitem(acc, 1 + 2 * h, acc[1 + 2 * h] + y * c)
        acc = tuple_setitem(acc, 2 + 2 * h, acc[2 + 2 * h] + y * s)
        c, s = c * c1 - s * s1, s * c1 + c * s1
    return acc


def fundamental_phasor(acc: np.ndarray, freq_hz: np.ndarray, dt: np.ndarray):
    """Mean and fundamental phasor from the sums (a sine ``sin(2 pi f t)`` has phasor ``-1j``).

    Parameters
    ----------
    acc : ndarray, shape (n, N_FUND)
    freq_hz, dt : ndarray, shape (n,)
        Analysed frequency [Hz] and sample step [s] of every scenario.

    Returns
    -------
    mean : ndarray, shape (n,)
    phasor : ndarray, shape (n,), complex
    """
    n = acc.shape[0]
    mean = np.full(n, np.nan)
    phasor = np.full(n, np.nan + 0j)
    count = acc[:, 9].astype(int)
    ok = (count >= 2 * _HARMONICS + 1) & np.all(np.isfinite(acc[:, :9]), axis=1)
    # scenarios with the same samples per period and window length share one normal matrix
    groups: dict[tuple[int, float], list[int]] = {}
    for b in np.flatnonzero(ok):
        groups.setdefault((int(count[b]), round(float(freq_hz[b] * dt[b]), 12)), []).append(b)
    for (m, fdt), idx in groups.items():
        wt = 2.0 * np.pi * fdt * np.arange(m)
        cols = [np.ones_like(wt)]
        for h in range(1, _HARMONICS + 1):
            cols += [np.cos(h * wt), np.sin(h * wt)]
        X = np.stack(cols, axis=1)
        coef = np.linalg.solve(X.T @ X, acc[idx, :9].T).T
        mean[idx] = coef[:, 0]
        phasor[idx] = (coef[:, 1] - 1j * coef[:, 2]) * np.exp(-2j * np.pi * freq_hz[idx]
                                                               * acc[idx, 10])  # fmt: skip
    return mean, phasor
