"""The whole element in 3-D: torque about the axis from magnet fields, to verify the slice model.

Every magnet of both halves is placed in 3-D in the layout of SPEC section 2
(:mod:`nsea_control.element.geometry`), half B rotated by ``alpha``. The torque on a rigid,
uniformly polarised magnet with no volume charge in an external field is exactly
``T = sum over its charged faces of int sigma (r x B) dA`` with ``sigma = M . n``
(the ``M x B`` terms cancel against the moment of the volume force), so the axial torque on half
B is a surface quadrature (Gauss-Legendre on each pole face) of the field of half A. By the
N-fold symmetry only one segment of half B is evaluated (the torque of half B on itself is zero)
and the result multiplied by ``N``.

Field engines:

- ``"magpylib"`` (box magnets): half A as ``magpylib.magnet.Cuboid`` sources, ``getB``;
- ``"sheets"`` (both shapes): the exact closed-form field of uniformly charged rectangles (the
  pole faces). A circumferentially polarised arc has no volume and no side-face charge, so its
  field is exactly that of its two end faces; magpylib's ``CylinderSegment`` is homogeneously
  polarised only (a circumferential arc would need many pieces, ~100x slower). The sheet engine
  is checked against magpylib's Cuboid field and ``getFT`` torque in the tests.

The element torque is ``tau_3d(alpha) = -T_z`` on half B (the torque holding the deflection),
the sign convention of the slice model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._version import __version__
from ..exceptions import ConfigError
from ._sheets import Faces, quadrature, sheet_field
from .force import MU0
from .geometry import ElementGeometry
from .slice_model import K_MAX_MARGIN

__all__ = [
    "Element3DResult",
    "element_faces",
    "element_torque_3d",
    "sheet_field",
    "slice_vs_3d",
]

ENGINES = ("auto", "magpylib", "sheets")


def _er(t):
    return np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=-1)


def _et(t):
    return np.stack([-np.sin(t), np.cos(t), np.zeros_like(t)], axis=-1)


def _segment_centres(g: ElementGeometry, half: str, alpha: float, segments) -> np.ndarray:
    j = np.arange(g.N) if segments is None else np.asarray(segments)
    base = 2 * np.pi * j / g.N
    return base if half == "A" else base + np.pi / g.N + alpha


def element_faces(
    geometry: ElementGeometry, half: str, alpha: float = 0.0, *, segments=None
) -> Faces:
    """Charged pole faces of one half of the element.

    Parameters
    ----------
    geometry : ElementGeometry
    half : {"A", "B"}
        Inner hub A (segments centred at ``2 pi j/N``) or outer hub B (centred at
        ``2 pi j/N + pi/N + alpha``).
    alpha : float
        Rotation of half B [rad].
    segments : sequence of int, optional
        Segment indices (default all ``N``).

    Returns
    -------
    Faces
        Box: 4 faces per segment (two pole faces on the segment's radial edges, ``sigma = +J``,
        and the two back faces ``a`` inside, ``-J``). Arc: 2 end faces per segment, ``+-J``
        alternating between the halves so that every gap pair repels.
    """
    g = geometry
    tc = _segment_centres(g, half, alpha, segments)
    rho = 0.5 * (g.R1 + g.R2)
    z = np.array([0.0, 0.0, 1.0])
    centers, us, normals, sig = [], [], [], []
    for side in (+1.0, -1.0):  # + edge and - edge of each segment
        te = tc + side * g.beta / 2
        er, et = _er(te), _et(te)
        out = side * et  # outward normal of the pole face, towards the gap
        if g.shape == "box":
            centers += [rho * er, rho * er - g.a * out]
            us += [er, er]
            normals += [out, -out]
            sig += [np.full(te.size, g.J), np.full(te.size, -g.J)]
        else:
            polar = 1.0 if half == "A" else -1.0  # M = +-J e_theta
            centers.append(rho * er)
            us.append(er)
            normals.append(out)
            sig.append(np.full(te.size, polar * side * g.J))
    center = np.concatenate(centers)
    n = center.shape[0]
    return Faces(
        center=center,
        u=np.concatenate(us),
        v=np.tile(z, (n, 1)),
        normal=np.concatenate(normals),
        half_u=np.full(n, g.b / 2),
        half_v=np.full(n, g.h / 2),
        sigma=np.concatenate(sig),
    )


def _cuboid_sources(g: ElementGeometry):
    import magpylib as magpy
    from scipy.spatial.transform import Rotation

    tc = _segment_centres(g, "A", 0.0, None)
    rho = 0.5 * (g.R1 + g.R2)
    coll = magpy.Collection()
    for side in (+1.0, -1.0):
        for te in tc + side * g.beta / 2:
            er = np.array([math.cos(te), math.sin(te), 0.0])
            et = np.array([-math.sin(te), math.cos(te), 0.0])
            center = rho * er - side * et * g.a / 2
            coll.add(
                magpy.magnet.Cuboid(
                    dimension=(g.b, g.a, g.h),
                    polarization=(0.0, side * g.J, 0.0),
                    position=center,
                    orientation=Rotation.from_rotvec([0.0, 0.0, te]),
                )
            )
    return coll


def element_torque_3d(
    geometry: ElementGeometry,
    alpha,
    *,
    engine: str = "auto",
    quadrature_points: tuple[int, int] = (24, 12),
    progress: bool = False,
) -> np.ndarray:
    """Element torque ``-T_z`` on half B at deflections ``alpha``, from the 3-D field.

    Parameters
    ----------
    geometry : ElementGeometry
    alpha : array_like, shape (n,)
        Deflections [rad], ``|alpha| <= alpha_max``.
    engine : {"auto", "magpylib", "sheets"}
        Field of half A: magpylib Cuboids (box only) or the exact charge-sheet closed form;
        ``auto`` picks magpylib for boxes and sheets for arcs.
    quadrature_points : (int, int)
        Gauss-Legendre points along the radial and axial side of each face.
    progress : bool
        Show a tqdm progress bar over the deflections.

    Returns
    -------
    ndarray, shape (n,)
        Torque [Nm].
    """
    g = geometry
    if engine not in ENGINES:
        raise ConfigError("engine", f"unknown {engine!r}", ", ".join(ENGINES), "argument")
    if engine == "auto":
        engine = "magpylib" if g.shape == "box" else "sheets"
    if engine == "magpylib" and g.shape != "box":
        raise ConfigError(
            "engine",
            "magpylib has no circumferentially polarised arc",
            "'sheets' or 'auto' for arc magnets",
            "argument",
        )
    alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
    if np.any(np.abs(alpha) > g.alpha_max * (1 + 1e-9)):
        worst = float(alpha[np.argmax(np.abs(alpha))])
        raise ConfigError(
            "alpha",
            f"deflection {math.degrees(worst):.6g} deg is beyond contact",
            f"|alpha| <= {math.degrees(g.alpha_max):.6g} deg",
            "argument",
        )
    sources_a = element_faces(g, "A")
    cuboids = _cuboid_sources(g) if engine == "magpylib" else None
    out = np.empty(alpha.size)
    iterator = range(alpha.size)
    if progress:
        from tqdm import tqdm

        iterator = tqdm(iterator, desc=f"3-D {g.shape} element", unit="deflection", disable=None)
    for i in iterator:
        target = element_faces(g, "B", float(alpha[i]), segments=[0])
        pts, w, sigma = quadrature(target, *quadrature_points)
        flat = pts.reshape(-1, 3)
        B = cuboids.getB(flat) if cuboids is not None else sheet_field(flat, sources_a)
        B = B.reshape(pts.shape)
        moment = pts[..., 0] * B[..., 1] - pts[..., 1] * B[..., 0]  # (r x B)_z
        Tz = np.sum((sigma / MU0)[:, None] * w * moment)
        out[i] = -g.N * Tz
    return out


@dataclass(frozen=True)
class Element3DResult:
    """Slice model against the full 3-D model over deflection."""

    alpha: np.ndarray = field(repr=False)
    """Deflections [rad], shape (n,)."""
    tau_3d: np.ndarray = field(repr=False)
    """3-D torque [Nm], shape (n,)."""
    tau_slice: np.ndarray = field(repr=False)
    """Slice-model torque [Nm], shape (n,)."""
    peak_torque_3d: float
    """3-D torque at contact ``tau_3d(alpha_max)`` [Nm]."""
    k0_3d: float
    """3-D base stiffness (central difference at 0 over +-0.1 deg) [Nm/rad]."""
    max_rel_diff: float
    """Largest ``|tau_3d - tau_slice|`` over ``|alpha| <= alpha_max - 0.5 deg``, relative to the
    slice model's peak torque [-]."""
    alpha_worst: float
    """Deflection of that largest difference [rad]."""
    engine: str
    """Field engine used."""
    geometry: dict
    """Geometry (config units)."""
    version: str = __version__
    """Toolbox version."""

    @property
    def rel_diff(self) -> np.ndarray:
        """``(tau_3d - tau_slice) / max|tau_slice|`` per deflection [-]."""
        return (self.tau_3d - self.tau_slice) / np.max(np.abs(self.tau_slice))

    def to_dict(self) -> dict[str, Any]:
        return {
            "peak_torque_3d_Nm": self.peak_torque_3d,
            "k0_3d_Nm_per_rad": self.k0_3d,
            "slice_vs_3d_max_rel_diff": self.max_rel_diff,
            "slice_vs_3d_alpha_worst_deg": math.degrees(self.alpha_worst),
            "engine": self.engine,
            "geometry": self.geometry,
            "alpha_rad": self.alpha.tolist(),
            "tau_3d_Nm": self.tau_3d.tolist(),
            "tau_slice_Nm": self.tau_slice.tolist(),
            "version": self.version,
        }

    def plot(self, ax=None):
        """3-D and slice torque over deflection, with the difference; returns the figure."""
        from ..plotting import plot_slice_vs_3d

        return plot_slice_vs_3d(self, ax=ax)


def slice_vs_3d(
    profile,
    *,
    n_alpha: int = 41,
    engine: str = "auto",
    quadrature_points: tuple[int, int] = (24, 12),
    progress: bool = False,
) -> Element3DResult:
    """Compare an :class:`~nsea_control.element.ElementProfile` with the 3-D model.

    The 3-D torque is scaled by the force curve's scale factor (a force curve scaled to a quoted
    maximum force scales the 3-D fields alike) so that both describe the same magnets.

    Parameters
    ----------
    profile : ElementProfile
    n_alpha : int
        Evenly spaced deflections over ``[-alpha_max, alpha_max]``.
    engine, quadrature_points, progress
        As :func:`element_torque_3d`.

    Returns
    -------
    Element3DResult
    """
    if isinstance(n_alpha, bool) or not isinstance(n_alpha, int | np.integer) or n_alpha < 3:
        raise ConfigError("n_alpha", f"{n_alpha!r} is too few deflections", ">= 3", "argument")
    g = profile.geometry
    am = g.alpha_max
    alpha = np.linspace(-am, am, n_alpha)
    delta = math.radians(0.1)
    grid = np.concatenate([alpha, [-delta, delta]])
    tau = element_torque_3d(
        g, grid, engine=engine, quadrature_points=quadrature_points, progress=progress
    )
    tau = tau * profile.force.scale
    tau_3d, (tm, tp) = tau[:n_alpha], tau[n_alpha:]
    tau_slice = profile.torque_stiffness(alpha)[0]
    inside = np.abs(alpha) <= am - K_MAX_MARGIN + 1e-12
    diff = np.abs(tau_3d - tau_slice) / np.max(np.abs(tau_slice))
    j = int(np.argmax(np.where(inside, diff, -1.0)))
    used = engine if engine != "auto" else ("magpylib" if g.shape == "box" else "sheets")
    return Element3DResult(
        alpha=alpha,
        tau_3d=tau_3d,
        tau_slice=tau_slice,
        peak_torque_3d=float(tau_3d[-1]),
        k0_3d=float((tp - tm) / (2 * delta)),
        max_rel_diff=float(diff[j]),
        alpha_worst=float(alpha[j]),
        engine=used,
        geometry=g.to_dict(),
    )
