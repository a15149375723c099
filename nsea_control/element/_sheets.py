"""Uniformly charged rectangles: the exact field of magnet pole faces, and face quadrature.

A uniformly polarised box, and a circumferentially polarised arc, carry magnetic charge only on
their pole faces (``sigma = J . n``); their field outside the magnets is the field of those
rectangles, in closed form here (the building block of Akoun & Yonnet's formulas).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Faces", "quadrature", "sheet_field"]

_NUDGE = 1e-9
"""Quadrature points are moved this far inside their magnet [m] (evaluation at contact)."""


@dataclass(frozen=True)
class Faces:
    """Uniformly charged rectangles (pole faces), arrays of shape (n_faces, ...)."""

    center: np.ndarray
    """Centres [m], (n, 3)."""
    u: np.ndarray
    """Unit vector along the first side (radial), (n, 3)."""
    v: np.ndarray
    """Unit vector along the second side (axial), (n, 3)."""
    normal: np.ndarray
    """Outward unit normal of the magnet at the face, (n, 3)."""
    half_u: np.ndarray
    """Half length along ``u`` [m], (n,)."""
    half_v: np.ndarray
    """Half length along ``v`` [m], (n,)."""
    sigma: np.ndarray
    """Charge density ``J . normal`` [T], (n,)."""


def _log_r_plus(x, r, rest2):
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = np.log(np.where(r + x > 0, r + x, 1.0))
        neg = np.log(np.where(rest2 > 0, rest2, 1e-300)) - np.log(np.where(r - x > 0, r - x, 1.0))
    return np.where(x >= 0, pos, neg)


def sheet_field(points, faces: Faces) -> np.ndarray:
    """Magnetic flux density of uniformly charged rectangles, exact closed form.

    ``B(P) = sigma/(4 pi) int (P - P')/|P - P'|^3 dA'`` summed over the faces; points on a face
    plane take the limit from the side of its outward normal.

    Parameters
    ----------
    points : array_like, shape (m, 3)
        Observation points [m] (not on a face edge).
    faces : Faces

    Returns
    -------
    ndarray, shape (m, 3)
        Flux density [T].
    """
    P = np.asarray(points, dtype=float)
    rel = P[None, :, :] - faces.center[:, None, :]  # (f, m, 3)
    x = np.einsum("fmk,fk->fm", rel, faces.u)
    y = np.einsum("fmk,fk->fm", rel, faces.v)
    zc = np.einsum("fmk,fk->fm", rel, faces.normal)
    zc = np.where(zc == 0.0, 1e-15, zc)
    bx = np.zeros_like(x)
    by = np.zeros_like(x)
    bz = np.zeros_like(x)
    z2 = zc * zc
    for su, du in ((1.0, faces.half_u), (-1.0, -faces.half_u)):
        U = x + du[:, None]  # U = x - x' at x' = -du ... sign s: +1 upper limit
        for sv, dv in ((1.0, faces.half_v), (-1.0, -faces.half_v)):
            V = y + dv[:, None]
            s = su * sv
            R = np.sqrt(U * U + V * V + z2)
            bx -= s * _log_r_plus(V, R, U * U + z2)
            by -= s * _log_r_plus(U, R, V * V + z2)
            bz += s * np.arctan(U * V / (zc * R))
    k = faces.sigma[:, None] / (4 * np.pi)
    B = (
        (k * bx)[..., None] * faces.u[:, None, :]
        + (k * by)[..., None] * faces.v[:, None, :]
        + (k * bz)[..., None] * faces.normal[:, None, :]
    )
    return B.sum(axis=0)


def quadrature(faces: Faces, n_u: int, n_v: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss points (f, q, 3), weights (f, q) [m^2], and face charges."""
    xu, wu = np.polynomial.legendre.leggauss(n_u)
    xv, wv = np.polynomial.legendre.leggauss(n_v)
    XU, XV = np.meshgrid(xu, xv, indexing="ij")
    W = np.outer(wu, wv).ravel()
    pts = (
        faces.center[:, None, :]
        + (faces.half_u[:, None] * XU.ravel()[None, :])[..., None] * faces.u[:, None, :]
        + (faces.half_v[:, None] * XV.ravel()[None, :])[..., None] * faces.v[:, None, :]
        - _NUDGE * faces.normal[:, None, :]
    )
    weights = (faces.half_u * faces.half_v)[:, None] * W[None, :]
    return pts, weights, faces.sigma
