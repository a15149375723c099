"""The elastic element as the compiled model sees it: one evaluator for every profile family.

A :class:`~nsea_control.profile.Profile` is encoded once as :class:`SpringData`: a family code,
three floats and a table in the shared parameter blob. :func:`spring_eval` returns the torque
``tau(alpha)`` [Nm] and the stiffness ``k(alpha)`` [Nm/rad] of every family:

- ``SPRING_SINH``: ``tau = k0 lam sinh(alpha/lam)`` written with one exponential,
  ``e = exp(alpha/lam)``: ``tau = (k0 lam/2)(e - 1/e)``, ``k = (k0/2)(e + 1/e)``;
- ``SPRING_POLY``: odd polynomial ``tau = alpha sum_j c_j alpha^(2j)``,
  ``k = sum_j (2j+1) c_j alpha^(2j)`` (a linear spring is one coefficient);
- ``SPRING_HERMITE``: piecewise cubic Hermite through nodes ``alpha_j`` with values ``tau_j`` and
  slopes ``k_j`` (the exact form of a PCHIP table profile and of a magnet-element table); beyond
  the end nodes the end cubic continues, as scipy's ``PPoly`` extrapolates.

The same compiled function serves the plant's spring and a controller's belief of it, in the
batch integrator, the scipy reference and the linearisation. A profile of another class is
tabulated into a Hermite table on 2001 nodes (exact torque and stiffness at the nodes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit, njit_inline, table_get
from ..profile import HermiteProfile, PolynomialProfile, Profile, SinhProfile, TableProfile

__all__ = [
    "SPRING_HERMITE",
    "SPRING_POLY",
    "SPRING_SINH",
    "SpringData",
    "pack_spring",
    "spring_data",
    "spring_eval",
]

SPRING_SINH = 0
SPRING_POLY = 1
SPRING_HERMITE = 2
_FALLBACK_NODES = 2001


@dataclass(frozen=True)
class SpringData:
    """A profile in the form the compiled model evaluates."""

    kind: int
    """Family: ``SPRING_SINH``, ``SPRING_POLY`` or ``SPRING_HERMITE``."""
    coeffs: tuple[float, float, float]
    """Sinh: ``(1/lam [1/rad], k0 lam/2 [Nm], k0/2 [Nm/rad])``; others unused (zeros)."""
    table: np.ndarray
    """Poly: the coefficients ``c_j``; Hermite: nodes, values and slopes stacked, shape (3 m,)."""
    alpha_min: float
    """Start of the valid range [rad]."""
    alpha_max: float
    """End of the valid range [rad]."""


def _hermite(nodes: np.ndarray, tau: np.ndarray, k: np.ndarray) -> np.ndarray:
    return np.concatenate([nodes, tau, k]).astype(float)


def spring_data(profile: Profile) -> SpringData:
    """Encode a profile for :func:`spring_eval`.

    Parameters
    ----------
    profile : Profile

    Returns
    -------
    SpringData

    Examples
    --------
    >>> d = spring_data(SinhProfile(30.0, 0.0413, 0.17))
    >>> d.kind == SPRING_SINH, round(d.coeffs[2], 6)
    (True, 15.0)
    """
    lo, hi = float(profile.alpha_min), float(profile.alpha_max)
    if isinstance(profile, SinhProfile):
        c = (1.0 / profile.lam, 0.5 * profile.k0 * profile.lam, 0.5 * profile.k0)
        return SpringData(SPRING_SINH, c, np.zeros(0), lo, hi)
    if isinstance(profile, PolynomialProfile):
        return SpringData(SPRING_POLY, (0.0, 0.0, 0.0), profile.coeffs.astype(float), lo, hi)
    if isinstance(profile, HermiteProfile):
        table = _hermite(profile.alpha_points, profile.tau_points, profile.k_points)
        return SpringData(SPRING_HERMITE, (0.0, 0.0, 0.0), table, lo, hi)
    if isinstance(profile, TableProfile):
        x = profile.alpha_points
        table = _hermite(x, profile._interp(x), profile._deriv(x))
        return SpringData(SPRING_HERMITE, (0.0, 0.0, 0.0), table, lo, hi)
    spline = getattr(profile, "_spline", None)
    if callable(spline) and getattr(profile, "table_points", 0) >= 2:
        tau_s, k_s = spline()
        x = tau_s.x
        return SpringData(SPRING_HERMITE, (0.0, 0.0, 0.0), _hermite(x, tau_s(x), k_s(x)), lo, hi)
    x = np.linspace(lo, hi, _FALLBACK_NODES)
    table = _hermite(x, profile.tau(x), profile.k(x))
    return SpringData(SPRING_HERMITE, (0.0, 0.0, 0.0), table, lo, hi)


@njit
def _hermite_eval(table, off, m, alpha):
    """Cubic Hermite through ``m`` nodes at ``table_get(table, off:off + 3m)``: ``(tau, k)``."""
    lo, hi = 0, m - 2
    if alpha >= table_get(table, off + m - 2):
        lo = m - 2
    elif alpha > table_get(table, off):
        while hi - lo > 1:  # bisection: x[lo] <= alpha < x[hi]
            mid = (lo + hi) // 2
            if table_get(table, off + mid) <= alpha:
                lo = mid
            else:
                hi = mid
    j = lo
    x0 = table_get(table, off + j)
    h = table_get(table, off + j + 1) - x0
    s = (alpha - x0) / h
    y0, y1 = table_get(table, off + m + j), table_get(table, off + m + j + 1)
    d0, d1 = table_get(table, off + 2 * m + j) * h, table_get(table, off + 2 * m + j + 1) * h
    # Hermite basis in the power form of scipy's PPoly: y0 + d0 s + c2 s^2 + c3 s^3
    c2 = 3.0 * (y1 - y0) - 2.0 * d0 - d1
    c3 = 2.0 * (y0 - y1) + d0 + d1
    tau = y0 + s * (d0 + s * (c2 + s * c3))
    k = (d0 + s * (2.0 * c2 + s * 3.0 * c3)) / h
    return tau, k


@njit
def _poly_eval(table, off, m, alpha):
    a2 = alpha * alpha
    tau_sum = 0.0
    k_sum = 0.0
    for j in range(m - 1, -1, -1):
        c = table_get(table, off + j)
        tau_sum = tau_sum * a2 + c
        k_sum = k_sum * a2 + (2 * j + 1) * c
    return alpha * tau_sum, k_sum


@njit_inline
def spring_eval(kind, c0, c1, c2, off, m, table, alpha):
    """Torque [Nm] and stiffness [Nm/rad] of an encoded spring at deflection ``alpha`` [rad].

    ``kind``, the coefficients ``c0..c2``, the table offset ``off`` and length ``m`` are the six
    floats :func:`pack_spring` writes (passed as scalars: callers index their rows with
    constants, so the compiled code reads them from registers).
    """
    if kind == SPRING_SINH:
        e = math.exp(alpha * c0)
        ie = 1.0 / e
        return c1 * (e - ie), c2 * (e + ie)
    if kind == SPRING_POLY:
        return _poly_eval(table, int(off), int(m), alpha)
    return _hermite_eval(table, int(off), int(m), alpha)


def pack_spring(row: np.ndarray, f0: int, data: SpringData, offset: int) -> None:
    """Write the encoding of ``data`` (table at ``offset`` of the blob) at ``row[f0:f0 + 6]``."""
    m = data.table.size // 3 if data.kind == SPRING_HERMITE else data.table.size
    row[f0 : f0 + 6] = (data.kind, *data.coeffs, offset, m)
