"""Batched discrete algebraic Riccati equations (DARE) for the sampled-data design.

Every array here is *batch-last*: a batch of ``(p, q)`` matrices has shape ``(p, q, n_points)``,
so each entry is a contiguous vector and the algebra is a few numpy calls per entry. The DARE is

    P = A'PA - (A'PB + N)(R + B'PB)^-1 (B'PA + N') + Q,     K = (R + B'PB)^-1 (B'PA + N')

with one input (``B`` a column, ``R`` a scalar per point). Two solvers:

- :func:`dare_closed_form`: state dimension 2, exact. The return-difference identity
  ``(R + B'PB) beta(z) beta(1/z) = R alpha(z) alpha(1/z) + psi(1/z)' Q psi(z)`` (``N``
  eliminated: ``A <- A - B N'/R``, ``Q <- Q - N N'/R``; ``alpha(z) = det(zI - A)``,
  ``psi(z) = adj(zI - A) B``) is a quadratic in ``v = z + 1/z - 2``; its two stable roots are
  the closed-loop poles ``z = 1 + delta`` and pole placement gives ``K``. Everything is written
  in ``delta = z - 1`` and ``M = I - A`` so that nothing cancels at fast sampling (``A -> I``).
  ``P`` follows from the Stein equation of the closed loop, and one Newton (Hewer) step
  ``K_N = (R + B'PB)^-1 B'PA`` measures the error of ``K`` (it is zero at the exact solution).
- :func:`dare_sda`: any state dimension, the structure-preserving doubling algorithm (Chu, Fan
  and Lin 2005), quadratically convergent, with a per-point convergence test.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "STABILITY_MARGIN",
    "dare_closed_form",
    "dare_sda",
    "mm",
    "riccati_residual",
    "schur_stable",
    "tr",
]

_TOL = 1e-15  # relative size of the last doubling update at convergence
STABILITY_MARGIN = 1e-9
"""A closed-loop pole closer than this to the unit circle counts as not stabilised: such a
pole is a rounding error away from a Riccati equation without a stabilising solution (a mode
the sampled input cannot reach, on the unit circle)."""


def mm(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Batched product, ``(p, q, N) @ (q, r, N) -> (p, r, N)``."""
    out = X[:, 0, None, :] * Y[None, 0, :, :]
    for j in range(1, X.shape[1]):
        out += X[:, j, None, :] * Y[None, j, :, :]
    return out


def tr(X: np.ndarray) -> np.ndarray:
    """Batched transpose, ``(p, q, N) -> (q, p, N)`` (a view)."""
    return X.transpose(1, 0, 2)


def _inv(X: np.ndarray) -> np.ndarray:
    """Batched inverse of (n, n, N): cofactors for n = 2, 3, LAPACK otherwise."""
    n = X.shape[0]
    if n == 2:
        adj = np.array([[X[1, 1], -X[0, 1]], [-X[1, 0], X[0, 0]]])
        return adj / (X[0, 0] * X[1, 1] - X[0, 1] * X[1, 0])
    if n == 3:
        cof = np.empty_like(X)
        for i in range(3):
            r = [m for m in range(3) if m != i]
            for j in range(3):
                s = [m for m in range(3) if m != j]
                minor = X[r[0], s[0]] * X[r[1], s[1]] - X[r[0], s[1]] * X[r[1], s[0]]
                cof[j, i] = minor if (i + j) % 2 == 0 else -minor
        return cof / np.einsum("jn,jn->n", X[0], cof[:, 0])
    return np.moveaxis(np.linalg.inv(np.moveaxis(X, -1, 0)), 0, -1)


def _char_poly(X: np.ndarray) -> list[np.ndarray]:
    """``[c_{n-1}, ..., c_0]`` of ``det(zI - X) = z^n + c_{n-1} z^{n-1} + ...`` (n = 2, 3)."""
    if X.shape[0] == 2:
        return [-(X[0, 0] + X[1, 1]), X[0, 0] * X[1, 1] - X[0, 1] * X[1, 0]]
    trace = X[0, 0] + X[1, 1] + X[2, 2]
    minors = sum(X[i, i] * X[j, j] - X[i, j] * X[j, i] for i, j in ((0, 1), (0, 2), (1, 2)))
    cof0 = [
        X[1, 1] * X[2, 2] - X[1, 2] * X[2, 1],
        X[1, 2] * X[2, 0] - X[1, 0] * X[2, 2],
        X[1, 0] * X[2, 1] - X[1, 1] * X[2, 0],
    ]
    det = X[0, 0] * cof0[0] + X[0, 1] * cof0[1] + X[0, 2] * cof0[2]
    return [-trace, minors, -det]


def _jury(coeffs: list[np.ndarray], rho: float) -> np.ndarray:
    """Jury's test that every root of ``z^n + c_{n-1} z^{n-1} + ... + c_0`` (n = 2, 3) has
    modulus below ``rho``: the test of the polynomial in ``w = z/rho``."""
    scaled = [c / rho ** (i + 1) for i, c in enumerate(coeffs)]
    if len(scaled) == 2:
        c1, c0 = scaled
        return (np.abs(c0) < 1.0) & (np.abs(c1) < 1.0 + c0)
    a2, a1, a0 = scaled
    return (
        (1.0 + a2 + a1 + a0 > 0.0)
        & (1.0 - a2 + a1 - a0 > 0.0)
        & (np.abs(a0) < 1.0)
        & (np.abs(a0 * a0 - 1.0) > np.abs(a0 * a2 - a1))
    )


def schur_stable(X: np.ndarray, margin: float = STABILITY_MARGIN) -> np.ndarray:
    """Whether every eigenvalue of each (n, n) matrix has modulus below ``1 - margin``,
    shape (N,). Jury's test for n = 2, 3; eigenvalues otherwise."""
    if X.shape[0] in (2, 3):
        return _jury(_char_poly(X), 1.0 - margin)
    z = np.linalg.eigvals(np.moveaxis(X, -1, 0))
    return np.all(np.abs(z) < 1.0 - margin, axis=-1)


def riccati_residual(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, N: np.ndarray, K: np.ndarray, P: np.ndarray
) -> np.ndarray:
    """Relative residual ``|A'PA - P - (A'PB + N) K + Q| / max(|A'PA|, |P|, |Q|)``, shape (N,).

    Batch-last: A, Q, P (n, n, N); B, N (n, 1, N); K (1, n, N).
    """
    ApA = mm(tr(A), mm(P, A))
    ApB = mm(tr(A), mm(P, B))
    res = ApA - P - mm(ApB + N, K) + Q
    scale = np.maximum.reduce([np.abs(M).max(axis=(0, 1)) for M in (ApA, P, Q)])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.abs(res).max(axis=(0, 1)) / scale


def dare_sda(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, N: np.ndarray, max_iter: int
) -> dict[str, Any]:
    """Stabilising DARE solution by structure-preserving doubling, any state dimension n.

    Parameters
    ----------
    A, Q : ndarray, shape (n, n, N)
    B, N : ndarray, shape (n, 1, N)
    R : ndarray, shape (N,), > 0
    max_iter : int
        Iteration cap; the iteration stops once every point's last update of ``P`` is below
        ``1e-15`` relative (updates shrink like ``rho(A - BK)^(2^j)``).

    Returns
    -------
    dict
        ``K`` (1, n, N), ``P`` (n, n, N), ``iterations`` (int), ``converged`` (N,) bool.
    """
    n = A.shape[0]
    BR = B / R
    Ak = A - mm(BR, tr(N))
    G = mm(BR, tr(B))
    H = Q - mm(N / R, tr(N))
    eye = np.eye(n)[:, :, None]
    converged = np.zeros(R.shape, dtype=bool)
    it = 0
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        while it < max_iter and not converged.all():
            it += 1
            Winv = _inv(eye + mm(G, H))
            V1 = mm(Winv, Ak)
            dH = mm(tr(Ak), mm(H, V1))
            G = G + mm(mm(Ak, mm(Winv, G)), tr(Ak))
            G = 0.5 * (G + tr(G))
            H = H + 0.5 * (dH + tr(dH))
            converged = np.abs(dH).max(axis=(0, 1)) <= _TOL * np.abs(H).max(axis=(0, 1))
            # A_k -> 0 like rho^(2^k): zero it where converged, before it turns subnormal
            # (and every later operation on it a hundred times slower)
            Ak = np.where(converged, 0.0, mm(Ak, V1))
        BtP = mm(tr(B), H)
        K = (mm(BtP, A) + tr(N)) / (R + mm(BtP, B)[0, 0])
    return {"K": K, "P": H, "iterations": it, "converged": converged}


def _stable_quadratic_roots(e2, e1, e0) -> tuple[np.ndarray, np.ndarray]:
    """Both roots of ``e2 v^2 + e1 v + e0`` (complex), without cancellation."""
    sq = np.sqrt((e1 * e1 - 4.0 * e2 * e0).astype(complex))
    sign = np.where((np.conj(e1) * sq).real >= 0.0, 1.0, -1.0)
    q = -0.5 * (e1 + sign * sq)
    return q / e2, e0 / q


def _stable_delta(v: np.ndarray) -> np.ndarray:
    """The root ``delta = z - 1`` of ``z + 1/z - 2 = v`` (``delta^2 - v delta - v = 0``) with
    ``|z| < 1``; the other root is ``1/z - 1``."""
    r = np.sqrt(v * (v + 4.0))
    flip = (v.real * r.real + v.imag * r.imag) < 0.0  # pick the sign that adds magnitudes
    r[flip] *= -1.0
    big = 0.5 * (v + r)
    small = -v / big
    zs = 1.0 + small
    inside = zs.real * zs.real + zs.imag * zs.imag < 1.0
    return np.where(inside, small, big)


def _pole_sums(e2, e1, e0) -> tuple[np.ndarray, np.ndarray]:
    """``(delta1 + delta2, delta1 delta2)`` of the stable closed-loop poles ``z = 1 + delta``
    from the return-difference quadratic ``e2 v^2 + e1 v + e0`` in ``v = z + 1/z - 2``."""
    disc = e1 * e1 - 4.0 * e2 * e0
    if np.all(disc < 0.0):  # the usual case: v1, v2 and so delta1, delta2 conjugate
        v = np.empty(e2.shape, dtype=complex)
        v.real = -0.5 * e1 / e2
        v.imag = 0.5 * np.sqrt(-disc) / e2
        d1 = _stable_delta(v)
        return 2.0 * d1.real, d1.real * d1.real + d1.imag * d1.imag
    v1, v2 = _stable_quadratic_roots(e2, e1, e0)
    d1, d2 = _stable_delta(v1), _stable_delta(v2)
    return (d1 + d2).real, (d1 * d2).real


def _stein(D: tuple, S: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(p00, p01, p11)`` of the 2x2 symmetric ``P`` with ``(I+D)'P(I+D) - P = -S``, i.e.
    ``D'P + PD + D'PD = -S`` (``D = (d00, d01, d10, d11)``, ``S = (s00, s01, s11)``); the form
    in ``D = A_cl - I`` keeps its accuracy as ``A_cl -> I``. Cramer's rule on 3 unknowns."""
    d00, d01, d10, d11 = D
    rows = (
        (d00 * (2.0 + d00), 2.0 * d10 * (1.0 + d00), d10 * d10),
        (d01 * (1.0 + d00), d00 + d11 + d00 * d11 + d01 * d10, d10 * (1.0 + d11)),
        (d01 * d01, 2.0 * d01 * (1.0 + d11), d11 * (2.0 + d11)),
    )
    rhs = (-S[0], -S[1], -S[2])

    def det3(m):
        return (
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        )

    det = det3(rows)
    out = []
    for j in range(3):
        cols = [[rhs[i] if jj == j else rows[i][jj] for jj in range(3)] for i in range(3)]
        out.append(det3(cols) / det)
    return out[0], out[1], out[2]


def dare_closed_form(
    Am: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, N: np.ndarray
) -> dict[str, Any]:
    """Exact DARE solution for state dimension 2 and one input (module docstring).

    Parameters
    ----------
    Am : ndarray, shape (2, 2, N)
        ``A - I`` (computed without cancellation by the caller).
    B, N : ndarray, shape (2, N)
    Q : ndarray, shape (2, 2, N)
    R : ndarray, shape (N,), > 0

    Returns
    -------
    dict
        ``K`` (2, N), ``P`` (2, 2, N), ``newton`` (N,): the relative change of ``K`` under one
        Newton step (an error estimate), ``stable`` (N,) bool.
    """
    nr = N / R
    M = -Am + B[:, None, :] * nr[None, :, :]  # I - (A - B N'/R)
    Qb = Q - N[:, None, :] * nr[None, :, :]
    t = M[0, 0] + M[1, 1]
    d = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    g = (M[1, 1] * B[0] - M[0, 1] * B[1], M[0, 0] * B[1] - M[1, 0] * B[0])  # adj(M) B
    qB = (Qb[0, 0] * B[0] + Qb[0, 1] * B[1], Qb[0, 1] * B[0] + Qb[1, 1] * B[1])
    qg = (Qb[0, 0] * g[0] + Qb[0, 1] * g[1], Qb[0, 1] * g[0] + Qb[1, 1] * g[1])
    e2 = R * (1.0 - t + d)
    e1 = R * (2.0 * d - t * t + t * d) + qB[0] * (g[0] - B[0]) + qB[1] * (g[1] - B[1])
    e0 = R * d * d + g[0] * qg[0] + g[1] * qg[1]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        dsum, dprod = _pole_sums(e2, e1, e0)
        s1 = -dsum - t  # beta(z) - alpha(z) = s1 delta + s0
        s0 = dprod - d
        det = B[0] * g[1] - g[0] * B[1]
        Kb = ((s1 * g[1] - s0 * B[1]) / det, (s0 * B[0] - s1 * g[0]) / det)
        return _closed_form_check(M, B, Qb, R, Kb, nr)


def _closed_form_check(M, B, Qb, R, Kb, nr) -> dict[str, Any]:
    """``P`` from the closed loop's Stein equation, the Newton gain check and stability."""
    D = tuple(-M[i, j] - B[i] * Kb[j] for i in (0, 1) for j in (0, 1))  # A_cl - I
    S = (
        Qb[0, 0] + R * Kb[0] * Kb[0],
        Qb[0, 1] + R * Kb[0] * Kb[1],
        Qb[1, 1] + R * Kb[1] * Kb[1],
    )
    p00, p01, p11 = _stein(D, S)
    PB = (p00 * B[0] + p01 * B[1], p01 * B[0] + p11 * B[1])
    re = R + B[0] * PB[0] + B[1] * PB[1]
    # K_N = B'P(I - M)/re, the Newton (Hewer) update of Kb
    KN = tuple((PB[j] - PB[0] * M[0, j] - PB[1] * M[1, j]) / re for j in (0, 1))
    scale = np.maximum(np.abs(Kb[0]), np.abs(Kb[1]))
    newton = np.maximum(np.abs(KN[0] - Kb[0]), np.abs(KN[1] - Kb[1])) / scale
    trace, det = D[0] + D[3], D[0] * D[3] - D[1] * D[2]
    # det(zI - (I + D)) = z^2 + c1 z + c0
    stable = _jury([-(2.0 + trace), 1.0 + trace + det], 1.0 - STABILITY_MARGIN)
    return {
        "K": np.array([Kb[0] + nr[0], Kb[1] + nr[1]]),
        "P": np.array([[p00, p01], [p01, p11]]),
        "newton": np.where(np.isfinite(newton), newton, np.inf),
        "stable": stable,
    }
