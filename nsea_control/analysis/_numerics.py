"""Numerical pieces shared by the frozen-time verdict and the LMI certificate."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

__all__ = ["Coordinates", "cone_max", "coordinates", "spectral_norm"]


@dataclass(frozen=True)
class Coordinates:
    """Balanced, normalised coordinates of a family: ``x = diag(scale) x_s``, time in units of
    ``1/omega0`` (continuous), stiffness ``k = k_c + k_h xi`` with ``xi`` in ``[-1, 1]``."""

    scale: np.ndarray
    """Diagonal state scaling ``T``, shape (n,)."""
    omega0: float
    """Time normalisation [1/s] (1 for a sampled family)."""
    k_c: float
    """Centre of the interval [Nm/rad]."""
    k_h: float
    """Half width of the interval [Nm/rad]."""

    def matrices(self, A: np.ndarray) -> np.ndarray:
        """``T^-1 A T / omega0`` for a stack shape (m, n, n)."""
        return A * (self.scale[None, None, :] / self.scale[None, :, None]) / self.omega0

    def bound_norm(self, E: np.ndarray, *, exact: bool = True) -> np.ndarray:
        """Spectral-norm bound of ``T^-1 dA T / omega0`` from an entrywise bound ``E >= |dA|``
        (shape (c, n, n)): ``||M||_2 <= || |M| ||_2`` and ``|T^-1 dA T| <= T^-1 E T``."""
        return spectral_norm(self.matrices(np.abs(E)), exact=exact)


def spectral_norm(M: np.ndarray, *, exact: bool = True) -> np.ndarray:
    """Largest singular value of each matrix of a stack shape (m, p, q) -> (m,); with
    ``exact=False`` the cheaper upper bound ``sqrt(||M||_1 ||M||_inf)`` (Hoelder).

    The exact value is the square root of the largest eigenvalue of ``N' N`` (or ``N N'``,
    the smaller) for ``N = M / max|M_ij|``: as accurate as an SVD for the largest singular
    value (relative error of order ``p`` eps), in 60 % of its time on small matrices. A matrix
    with a NaN or an infinite entry has the bound ``inf`` (nothing is known of it), so that
    every bound built on it fails rather than reads as small."""
    if M.ndim != 3:
        raise ValueError(f"spectral_norm takes a stack of matrices (m, p, q), not {M.shape}")
    if M.shape[0] == 0:
        return np.zeros(0)
    absM = np.abs(M)
    finite = np.isfinite(M).all(axis=(-2, -1))
    if not exact:
        bound = np.sqrt(absM.sum(axis=-2).max(axis=-1)) * np.sqrt(absM.sum(axis=-1).max(axis=-1))
        return np.where(finite, bound, np.inf)
    scale = np.where(finite, absM.max(axis=(-2, -1)), 1.0)
    scale = np.where(scale > 0, scale, 1.0)
    N = np.where(finite[:, None, None], M, 0.0) / scale[:, None, None]
    NT = np.swapaxes(N, -1, -2)
    gram = NT @ N if M.shape[-1] <= M.shape[-2] else N @ NT
    norm = scale * np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[..., -1], 0.0))
    return np.where(finite, norm, np.inf)


def coordinates(family) -> Coordinates:
    """Balancing (``scipy.linalg.matrix_balance`` at the interval's centre) and the time unit
    (largest eigenvalue magnitude at the centre, continuous families)."""
    k_c = 0.5 * (family.k_min + family.k_max)
    k_h = 0.5 * (family.k_max - family.k_min)
    A = family.A(np.array([k_c]))[0]
    _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    omega0 = 1.0
    if not family.sampled:
        omega0 = float(np.max(np.abs(np.linalg.eigvals(A)))) or 1.0
    return Coordinates(np.asarray(scale, dtype=float), omega0, k_c, k_h)


def cone_max(
    fa: np.ndarray, fb: np.ndarray, sa: np.ndarray, sb: np.ndarray, h: np.ndarray
) -> np.ndarray:
    """Largest value on a cell of width ``h`` of ``min(fa + sa x, fb + sb (h - x))``.

    If ``f(x) <= fa + sa x`` and ``f(x) <= fb + sb (h - x)`` on ``[0, h]`` (cones from both
    ends, e.g. a Lipschitz or a Bauer-Fike bound), this bounds ``max f`` on the cell; with
    ``sa = sb = L`` it is ``(fa + fb)/2 + L h/2``. All arrays shape (c,).
    """
    s = sa + sb
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(s > 0, (fb - fa + sb * h) / s, 0.0)
    x = np.clip(x, 0.0, h)
    out = np.minimum(fa + sa * x, fb + sb * (h - x))
    return np.where(s > 0, out, np.maximum(fa, fb))
