"""Signal tools in numpy alone (``scipy.signal`` takes seconds to import, more than the
whole analysis of a 10-minute log): extrema that swing by a threshold, a zero-phase
Savitzky-Golay smoother, and the median of a short record without ``np.median``'s overhead."""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["median", "savgol_smooth", "swing_extrema"]


def median(x: np.ndarray) -> float:
    """Median of a finite record: ``np.median(x)``, the same number, at a third of its cost.

    ``np.median`` checks for NaN (its first call imports ``numpy.ma``, 50 ms) and goes through
    the general reduction machinery: a detection takes the median of a thousand holds.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Finite values (validated at the boundary: a log holds no NaN).

    Returns
    -------
    float
        The middle value, or the mean of the two middle values for an even ``n`` (NaN for
        an empty record).

    Examples
    --------
    >>> median(np.array([3.0, 1.0, 2.0, 10.0]))
    2.5
    """
    n = x.size
    k = n // 2
    if n == 0:
        return float("nan")
    if n % 2:
        return float(np.partition(x, k)[k])
    part = np.partition(x, [k - 1, k])
    return float((part[k - 1] + part[k]) / 2)


def _candidates(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Interior local extrema of ``x`` with plateaus merged: (position, value, +1 max / -1 min);
    a plateau's position is its middle (a half-integer for an even plateau)."""
    change = np.flatnonzero(np.diff(x) != 0) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [x.size]])  # exclusive
    v = x[starts]
    if v.size < 3:
        return np.empty(0), np.empty(0), np.empty(0)
    up = v[1:-1] > v[:-2]
    down = v[1:-1] > v[2:]
    is_max = up & down
    is_min = ~up & ~down
    k = np.flatnonzero(is_max | is_min) + 1
    pos = 0.5 * (starts[k] + ends[k] - 1)
    return pos, v[k], np.where(is_max[k - 1], 1.0, -1.0)


def swing_extrema(x: np.ndarray, threshold: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Alternating peaks and troughs of ``x``, each swinging more than ``threshold`` from the
    last one (a zig-zag filter: noise and quantisation steps smaller than it are passed over).

    Parameters
    ----------
    x : ndarray, shape (n,)
    threshold : float
        Smallest swing between a peak and the next trough (or the reverse).

    Returns
    -------
    position : ndarray
        Sample positions, refined by a parabola through the three samples around a sharp
        extremum, the middle of a plateau (fractional).
    value : ndarray
        ``x`` at the extremum's sample.
    sign : ndarray
        +1 for a peak, -1 for a trough.

    Examples
    --------
    >>> x = np.round(np.sin(np.linspace(0, 4 * np.pi, 401)), 2)  # quantised: flat tops
    >>> pos, val, sign = swing_extrema(x, 0.5)
    >>> np.round(pos).tolist(), sign.tolist()
    ([50.0, 150.0, 250.0, 350.0], [1.0, -1.0, 1.0, -1.0])
    """
    x = np.asarray(x, dtype=float)
    pos, val, sign = _candidates(x)
    # the two ends take part (a swing up to the last sample confirms the last extremum) but
    # are never extrema themselves
    pos = np.concatenate([[0.0], pos, [x.size - 1.0]])
    val = np.concatenate([[x[0]], val, [x[-1]]])
    sign = np.concatenate([[0.0], sign, [0.0]])
    n = pos.size
    keep: list[int] = []
    if n:
        trend, hi, lo = 0, 0, 0
        for k in range(1, n):  # over candidates only (a few per period), not samples
            v = val[k]
            if trend == 0:
                if v > val[hi]:
                    hi = k
                if v < val[lo]:
                    lo = k
                if val[hi] - val[lo] > threshold:
                    if hi < lo:
                        keep.append(hi)
                        trend = -1
                    else:
                        keep.append(lo)
                        trend = 1
            elif trend < 0:  # after a peak: the lowest point until the signal rises again
                if v < val[lo]:
                    lo = k
                elif v - val[lo] > threshold:
                    keep.append(lo)
                    trend, hi = 1, k
            else:
                if v > val[hi]:
                    hi = k
                elif val[hi] - v > threshold:
                    keep.append(hi)
                    trend, lo = -1, k
    idx = np.array([k for k in keep if 0 < k < n - 1], dtype=int)
    pos, val, sign = pos[idx], val[idx], sign[idx]
    sharp = pos == np.round(pos)
    i = pos[sharp].astype(int)
    inner = (i > 0) & (i < x.size - 1)
    j = i[inner]
    y0, y1, y2 = x[j - 1], x[j], x[j + 1]
    den = y0 - 2 * y1 + y2
    with np.errstate(invalid="ignore", divide="ignore"):
        delta = np.where(den != 0, 0.5 * (y0 - y2) / den, 0.0)
    refined = pos[sharp]
    refined[inner] += np.clip(delta, -0.5, 0.5)
    pos = pos.copy()
    pos[sharp] = refined
    return pos, val, sign


@functools.lru_cache(maxsize=64)
def _savgol_matrix(window: int, order: int) -> np.ndarray:
    """Projection onto polynomials of ``order`` over ``window`` samples, shape (window, window)."""
    m = (window - 1) // 2
    A = np.vander(np.arange(-m, m + 1, dtype=float), order + 1, increasing=True)
    return A @ np.linalg.pinv(A)


def savgol_smooth(y: np.ndarray, window: int, order: int = 3) -> np.ndarray:
    """Savitzky-Golay smoothing (zero phase) along the last axis: the least-squares polynomial
    of ``order`` over ``window`` samples centred on each one; the first and last half-windows
    take the polynomial of the first and last window (scipy's ``mode="interp"``).

    Parameters
    ----------
    y : ndarray, shape (..., n)
    window : int
        Odd number of samples, ``order < window <= n``.
    order : int
        Polynomial order.

    Returns
    -------
    ndarray, shape (..., n)

    Examples
    --------
    >>> t = np.linspace(0, 1, 50)
    >>> bool(np.allclose(savgol_smooth(t**3 - t, 11, 3), t**3 - t))   # cubics pass unchanged
    True
    """
    y = np.asarray(y, dtype=float)
    n = y.shape[-1]
    if window % 2 == 0 or window <= order or window > n:
        raise ValueError(f"window {window}: odd, > order {order} and <= {n} samples")
    P = _savgol_matrix(window, order)
    m = (window - 1) // 2
    # one convolution over the rows laid end to end: only each row's first and last m outputs
    # see its neighbours, and those are replaced by the end windows' polynomials below
    out = np.convolve(y.ravel(), P[m][::-1], mode="same").reshape(y.shape)
    out[..., :m] = y[..., :window] @ P[:m].T
    out[..., n - m :] = y[..., n - window :] @ P[m + 1 :].T
    return out
