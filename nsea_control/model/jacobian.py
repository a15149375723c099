"""Numerical Jacobians of the compiled right-hand sides (the one source of every linear model)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["jacobian"]

_STEP = 1e-4


def jacobian(fun: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, scale: np.ndarray):
    """``d fun / d x`` at ``x0`` by fourth-order central differences.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> ndarray, shape (m,)``.
    x0 : ndarray, shape (n,)
        Point of linearisation.
    scale : ndarray, shape (n,)
        Typical magnitude of each variable; the step is ``1e-4 max(|x0|, scale)``.

    Returns
    -------
    ndarray, shape (m, n)

    Examples
    --------
    >>> J = jacobian(lambda x: np.array([x[0] ** 2, np.sin(x[1])]), np.array([3.0, 0.0]),
    ...              np.ones(2))
    >>> np.allclose(J, [[6.0, 0.0], [0.0, 1.0]], atol=1e-10)
    True
    """
    x0 = np.asarray(x0, dtype=float)
    h = _STEP * np.maximum(np.abs(x0), np.asarray(scale, dtype=float))
    f0 = np.asarray(fun(x0), dtype=float)
    out = np.empty((f0.size, x0.size))
    for j in range(x0.size):
        e = np.zeros_like(x0)
        e[j] = h[j]
        f = [np.asarray(fun(x0 + c * e), dtype=float) for c in (-2.0, -1.0, 1.0, 2.0)]
        out[:, j] = ((f[0] - f[3]) + 8.0 * (f[2] - f[1])) / (12.0 * h[j])
    return out
