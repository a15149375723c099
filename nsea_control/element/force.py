"""Pair force ``F(d)`` of two repelling magnets with parallel pole faces at gap ``d``.

Three sources behind one interface, :class:`ForceCurve` (``F(d)`` [N] and ``dF/dd`` [N/m] on
``0 <= d <= d_max``):

- :func:`box_pair_force`: exact closed form for two identical, coaxial, parallel-magnetised boxes
  (Akoun & Yonnet 1984, the charge-sheet form), checked against magpylib ``getFT`` in the tests;
- :func:`arc_pair_force`: the arc-segment pair from its end-face charges (closed form for the
  facing faces, quadrature for the far ones; stated there);
- :func:`vendor_force_curve`: a vendor table (CSV ``gap_mm,force_N``), monotone interpolation;

and :meth:`ForceCurve.scaled` to scale any of them to a quoted maximum (contact) force.

Physics curves are tabulated once per geometry on a grid refined towards contact
(``d = d_max s^2``, ``s`` uniform) and interpolated by a cubic spline in ``s``; the tables are
cached on disk under ``$NSEA_CACHE_DIR`` or ``~/.cache/nsea-control``, keyed by a hash of every
input (model name and version, dimensions, remanence, grid).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from ..csvdata import read_numeric_csv
from ..exceptions import ConfigError
from ._sheets import Faces, quadrature, sheet_field
from .geometry import ElementGeometry

__all__ = [
    "MU0",
    "ForceCurve",
    "arc_pair_force",
    "box_pair_force",
    "cache_dir",
    "element_force_curve",
    "physics_force_curve",
    "sheet_pair_force",
    "vendor_force_curve",
]

MU0 = 4e-7 * math.pi
"""Vacuum permeability [T m/A] (the magpylib value to 1e-9)."""

_MODEL_VERSION = 1
_N_GRID = 801
_COVER = 1.05


def cache_dir() -> Path:
    """Folder of the physics-curve cache: ``$NSEA_CACHE_DIR`` or ``~/.cache/nsea-control``."""
    env = os.environ.get("NSEA_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "nsea-control"


# --- closed form --------------------------------------------------------------------------
def _log_r_plus(x: np.ndarray, r: np.ndarray, rest2: np.ndarray) -> np.ndarray:
    """``log(r + x)`` with ``r^2 = x^2 + rest2``, without cancellation for negative ``x``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = np.log(np.where(r + x > 0, r + x, 1.0))
        neg = np.log(np.where(rest2 > 0, rest2, 1.0)) - np.log(np.where(r - x > 0, r - x, 1.0))
    return np.where(x >= 0, pos, neg)


def _phi(U: np.ndarray, V: np.ndarray, W: np.ndarray) -> np.ndarray:
    """Fourth antiderivative of ``W / r^3`` in ``(u, u', v, v')`` (Akoun & Yonnet's phi_z).

    ``phi = U V atan(U V / (W r)) - W r + U W log(r + U) + V W log(r + V)``; ``W = 0`` gives
    the ``W -> 0+`` limit through ``arctan2`` (terms with ``U = 0`` or ``V = 0`` vanish).
    """
    U2, V2, W2 = U * U, V * V, W * W
    r = np.sqrt(U2 + V2 + W2)
    lu = np.where(U != 0, U * W * _log_r_plus(U, r, V2 + W2), 0.0)
    lv = np.where(V != 0, V * W * _log_r_plus(V, r, U2 + W2), 0.0)
    return np.abs(U * V) * np.arctan2(np.abs(U * V), W * r) - W * r + lu + lv


def sheet_pair_force(w, p: float, q: float) -> np.ndarray:
    """Normal interaction integral of two coaxial identical rectangles at separation ``w``.

    ``I(w) = integral over both rectangles of w / |x - x'|^3`` [m^2] for rectangles of half
    sides ``p`` and ``q`` [m] in parallel planes ``w`` [m] apart, centres on one normal. The
    normal force between uniform charge sheets of polarisations ``J1, J2`` is
    ``J1 J2 I(w) / (4 pi mu0)``.

    Examples
    --------
    >>> round(float(sheet_pair_force(1e-9, 0.5, 0.5)) / (2 * np.pi), 6)  # w -> 0: 2 pi area
    1.0
    """
    W = np.asarray(w, dtype=float)[..., None, None]
    U = np.array([2 * p, 0.0, -2 * p])[:, None]
    V = np.array([2 * q, 0.0, -2 * q])[None, :]
    s = np.array([1.0, -2.0, 1.0])
    weights = s[:, None] * s[None, :]
    return np.sum(weights * _phi(U, V, W), axis=(-2, -1))


def box_pair_force(d, a: float, b: float, h: float, J: float) -> np.ndarray:
    """Repelling force of two identical boxes with parallel, coaxial pole faces at gap ``d``.

    Exact for ideal magnets (uniform polarisation ``J``, permeability of vacuum): each box is
    two uniform charge sheets ``+-J`` on its pole faces (Akoun & Yonnet 1984), so
    ``F = J^2/(4 pi mu0) [I(d) - 2 I(d + a) + I(d + 2a)]`` with :func:`sheet_pair_force`.

    Parameters
    ----------
    d : array_like
        Gap between the pole faces [m], >= 0.
    a : float
        Thickness along the magnetisation [m].
    b, h : float
        Sides of the pole face [m].
    J : float
        Remanence [T].

    Returns
    -------
    ndarray
        Repelling force [N], shape of ``d``.

    Examples
    --------
    >>> f = box_pair_force([0.0, 0.001, 0.01], 0.012, 0.030, 0.012, 1.45)
    >>> bool(f[0] > f[1] > f[2] > 0)
    True
    """
    d = np.asarray(d, dtype=float)
    p, q = b / 2, h / 2
    integral = sheet_pair_force(d, p, q) - 2 * sheet_pair_force(d + a, p, q)
    integral = integral + sheet_pair_force(d + 2 * a, p, q)
    return J * J / (4 * math.pi * MU0) * integral


def _arc_faces(R1: float, R2: float, beta: float, h: float, J: float, d: np.ndarray, mirror: bool):
    """Near and far end faces of arc A (near face in the plane y = 0, arc towards -theta), or
    of its mirror image B across ``y = d/2`` (one per gap), as :class:`Faces`."""
    rho = 0.5 * (R1 + R2)
    c_far = rho * np.array([math.cos(beta), -math.sin(beta), 0.0])
    u_far = np.array([math.cos(beta), -math.sin(beta), 0.0])
    n_far = -np.array([math.sin(beta), math.cos(beta), 0.0])  # -e_theta(-beta)
    n = d.size
    flip = np.array([1.0, -1.0, 1.0]) if mirror else np.ones(3)
    shift = np.stack([np.zeros(n), d, np.zeros(n)], axis=-1) if mirror else np.zeros((n, 3))
    center = np.concatenate(
        [
            np.tile(np.array([rho, 0.0, 0.0]) * flip, (n, 1)) + shift,
            np.tile(c_far * flip, (n, 1)) + shift,
        ]
    )
    u = np.concatenate([np.tile([1.0, 0.0, 0.0], (n, 1)), np.tile(u_far * flip, (n, 1))])
    normal = np.concatenate(
        [np.tile(np.array([0.0, 1.0, 0.0]) * flip, (n, 1)), np.tile(n_far * flip, (n, 1))]
    )
    return Faces(
        center=center,
        u=u,
        v=np.tile([0.0, 0.0, 1.0], (2 * n, 1)),
        normal=normal,
        half_u=np.full(2 * n, (R2 - R1) / 2),
        half_v=np.full(2 * n, h / 2),
        sigma=np.concatenate([np.full(n, J), np.full(n, -J)]),
    )


def arc_pair_force(
    d, R1: float, R2: float, beta: float, h: float, J: float, *, quadrature_points=(32, 12)
) -> np.ndarray:
    """Repelling force of two circumferentially polarised arc segments at end-face gap ``d``.

    The pair: arc A (radii ``R1..R2``, angle ``beta``, height ``h``) and its mirror image B
    across the plane ``d/2`` in front of A's end face, polarised so that the facing end faces
    repel; ``F`` is the force normal to the facing faces. A circumferentially polarised arc has
    no volume charge (``div M = 0``) and no charge on its cylindrical faces (``M . n = 0``):
    its field is exactly that of its two end faces, rectangles ``(R2 - R1) x h`` carrying
    ``+-J``. The near-face pair is the coaxial rectangle pair of :func:`sheet_pair_force`
    (closed form, exact, carries the contact singularity); the three interactions with the
    far, tilted end faces are smooth and are integrated by Gauss-Legendre quadrature
    (``quadrature_points`` per side) of the exact sheet field. Accuracy: better than 0.1 % for
    the default quadrature (``tests/test_element_force.py`` pins 3 % against a brute-force
    quadrature and the face model against magpylib's field of a segmented arc).
    Idealisation, as for boxes: rigid uniform polarisation, relative permeability 1.

    Parameters
    ----------
    d : array_like
        Gap between the facing end faces [m].
    R1, R2 : float
        Inner and outer radius [m].
    beta : float
        Arc angle [rad].
    h : float
        Axial height [m].
    J : float
        Remanence [T].

    Returns
    -------
    ndarray
        Repelling force [N], shape of ``d``.
    """
    d_in = np.asarray(d, dtype=float)
    dd = np.atleast_1d(d_in).ravel()
    near = J * J / (4 * math.pi * MU0) * sheet_pair_force(dd, (R2 - R1) / 2, h / 2)
    n = dd.size
    A = _arc_faces(R1, R2, beta, h, J, dd, mirror=False)
    B = _arc_faces(R1, R2, beta, h, J, dd, mirror=True)
    pts, w, sig = quadrature(B, *quadrature_points)  # (2n, q, 3)
    far_A = Faces(
        A.center[n : n + 1],
        A.u[n : n + 1],
        A.v[n : n + 1],
        A.normal[n : n + 1],
        A.half_u[n : n + 1],
        A.half_v[n : n + 1],
        A.sigma[n : n + 1],
    )
    near_A = Faces(
        A.center[:1], A.u[:1], A.v[:1], A.normal[:1], A.half_u[:1], A.half_v[:1], A.sigma[:1]
    )
    # B near faces see A's far face; B far faces see both A faces (A does not move with d)
    q = pts.shape[1]
    By_near = sheet_field(pts[:n].reshape(-1, 3), far_A).reshape(n, q, 3)[..., 1]
    By_far = (
        sheet_field(pts[n:].reshape(-1, 3), far_A) + sheet_field(pts[n:].reshape(-1, 3), near_A)
    ).reshape(n, q, 3)[..., 1]
    rest = (sig[:n, None] * w[:n] * By_near).sum(-1) + (sig[n:, None] * w[n:] * By_far).sum(-1)
    return (near + rest / MU0).reshape(d_in.shape)


# --- the curve object ---------------------------------------------------------------------
@dataclass(frozen=True)
class ForceCurve:
    """Tabulated pair force ``F(d)`` with a smooth interpolant and its derivative.

    Call it for ``F`` [N]; :meth:`dF` gives ``dF/dd`` [N/m]. Gaps outside ``[0, d_max]`` are
    clipped to the table (the slice model never asks outside when ``d_max`` covers
    :attr:`ElementGeometry.gap_reach`).
    """

    d: np.ndarray
    """Gaps of the table [m], shape (n,), strictly increasing from 0."""
    F: np.ndarray
    """Repelling force at the gaps [N], shape (n,), non-increasing."""
    source: str
    """``"box"``, ``"arc"`` (physics) or ``"vendor"``."""
    inputs: dict = field(default_factory=dict)
    """Provenance: model, dimensions, remanence, CSV path, cache key."""
    scale: float = 1.0
    """Factor applied to the source data (``quoted_max_force_N / F(0)``) [-]."""
    _spline: Any = field(default=None, init=False, repr=False, compare=False)
    _dspline: Any = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        d = np.asarray(self.d, dtype=float)
        F = np.asarray(self.F, dtype=float)
        object.__setattr__(self, "d", d)
        object.__setattr__(self, "F", F)
        s = np.sqrt(d / d[-1])
        spline = PchipInterpolator(s, F) if self.source == "vendor" else CubicSpline(s, F)
        object.__setattr__(self, "_spline", spline)
        object.__setattr__(self, "_dspline", spline.derivative())

    @property
    def d_max(self) -> float:
        """Largest gap of the table [m]."""
        return float(self.d[-1])

    @property
    def F_contact(self) -> float:
        """Force at contact ``F(0)`` [N]."""
        return float(self.F[0])

    def _s(self, d) -> np.ndarray:
        d = np.clip(np.asarray(d, dtype=float), 0.0, self.d_max)
        return np.sqrt(d / self.d_max)

    def __call__(self, d) -> np.ndarray:
        """Force [N] at gaps ``d`` [m] (any shape)."""
        return self._spline(self._s(d))

    def dF(self, d) -> np.ndarray:
        """Derivative ``dF/dd`` [N/m] at gaps ``d`` [m] (any shape)."""
        s = np.maximum(self._s(d), 1e-9)
        return self._dspline(s) / (2 * s * self.d_max)

    def scaled(self, quoted_max_force: float) -> ForceCurve:
        """The same curve scaled so that ``F(0)`` equals ``quoted_max_force`` [N].

        Raises
        ------
        ConfigError
            If the quoted force is not a positive finite number.
        """
        q = float(quoted_max_force)
        if not (math.isfinite(q) and q > 0):
            raise ConfigError(
                "element.quoted_max_force_N", f"{q!r} is not positive", "value > 0 N", "argument"
            )
        factor = q / self.F_contact
        return ForceCurve(
            self.d,
            self.F * factor,
            self.source,
            {**self.inputs, "quoted_max_force_N": q},
            self.scale * factor,
        )

    def to_dict(self) -> dict[str, Any]:
        """Provenance and table, JSON-serialisable (mm and N)."""
        return {
            "source": self.source,
            "inputs": self.inputs,
            "scale": self.scale,
            "F_contact_N": self.F_contact,
            "d_max_mm": self.d_max * 1e3,
            "gap_mm": (self.d * 1e3).tolist(),
            "force_N": self.F.tolist(),
        }

    def plot(self, ax=None):
        """Force over gap; returns the figure."""
        from ..plotting import plot_force_curve

        return plot_force_curve(self, ax=ax)


# --- physics curves with the disk cache ---------------------------------------------------
def _grid(d_max: float) -> np.ndarray:
    s = np.linspace(0.0, 1.0, _N_GRID)
    return d_max * s * s


def _cached(kind: str, inputs: dict, compute, use_cache: bool, directory: Path | None):
    key = hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()[:20]
    inputs = {**inputs, "cache_key": key}
    path = (directory or cache_dir()) / f"force-{kind}-{key}.npz"
    if use_cache and path.is_file():
        try:
            with np.load(path) as z:
                return z["d"], z["F"], inputs
        except (OSError, ValueError, KeyError):
            pass  # a damaged cache file is recomputed and replaced
    d, F = compute()
    if use_cache:
        from .._io import atomic_write_bytes

        buf = io.BytesIO()
        np.savez(buf, d=d, F=F, inputs=json.dumps(inputs))
        try:
            atomic_write_bytes(path, buf.getvalue())
        except OSError:
            pass  # an unwritable cache only costs time
    return d, F, inputs


def physics_force_curve(
    geometry: ElementGeometry,
    *,
    d_max: float | None = None,
    use_cache: bool = True,
    directory: str | Path | None = None,
) -> ForceCurve:
    """Pair force of the geometry's magnets from physics, tabulated and cached on disk.

    Parameters
    ----------
    geometry : ElementGeometry
    d_max : float, optional
        Largest gap of the table [m]; default 1.05 times the largest gap the element reaches.
    use_cache : bool
        Read and write the disk cache (``$NSEA_CACHE_DIR`` or ``~/.cache/nsea-control``).
    directory : path, optional
        Cache folder overriding the default.

    Returns
    -------
    ForceCurve

    Examples
    --------
    >>> from nsea_control.params import ElementParams
    >>> from nsea_control.element.geometry import element_geometry
    >>> g = element_geometry(ElementParams(a_mm=12, b_mm=30, h_mm=12))
    >>> f = physics_force_curve(g, use_cache=False)
    >>> bool(abs(f(0.002) / box_pair_force(0.002, g.a, g.b, g.h, g.J) - 1) < 1e-6)
    True
    """
    g = geometry
    d_max = float(d_max if d_max is not None else _COVER * g.gap_reach)
    if g.shape == "box":
        inputs = {
            "model": "box-akoun-yonnet",
            "version": _MODEL_VERSION,
            "a_m": g.a,
            "b_m": g.b,
            "h_m": g.h,
            "J_T": g.J,
        }

        def compute():
            d = _grid(d_max)
            return d, box_pair_force(d, g.a, g.b, g.h, g.J)

    else:
        inputs = {
            "model": "arc-end-faces",
            "version": _MODEL_VERSION,
            "R1_m": g.R1,
            "R2_m": g.R2,
            "beta_rad": g.beta,
            "h_m": g.h,
            "J_T": g.J,
        }

        def compute():
            d = _grid(d_max)
            return d, arc_pair_force(d, g.R1, g.R2, g.beta, g.h, g.J)

    inputs.update({"d_max_m": d_max, "n_grid": _N_GRID})
    d, F, inputs = _cached(
        g.shape, inputs, compute, use_cache, Path(directory) if directory else None
    )
    return ForceCurve(d, F, g.shape, inputs)


# --- vendor tables ------------------------------------------------------------------------
def _data_lines(path: Path) -> list[int]:
    """Line numbers of the data rows (after the header) with read_numeric_csv's skip rules."""
    import csv

    lines: list[int] = []
    header_seen = False
    text = path.read_text(encoding="utf-8-sig")
    for lineno, fields in enumerate(csv.reader(text.splitlines()), start=1):
        if not fields or not "".join(fields).strip() or fields[0].lstrip().startswith("#"):
            continue
        if not header_seen:
            header_seen = True
            continue
        lines.append(lineno)
    return lines


def vendor_force_curve(path: str | Path) -> ForceCurve:
    """Pair force from a vendor table: CSV with header ``gap_mm,force_N``.

    The gaps must start at 0 (contact) and increase strictly; the forces must be positive and
    must not increase with the gap. Interpolation is monotone (PCHIP in ``sqrt(gap)``).

    Raises
    ------
    ConfigError
        Naming the file and line of a malformed row or of the first non-monotonic point.
    """
    path = Path(path)
    src = str(path)
    data, _ = read_numeric_csv(path, [("gap_mm",), ("force_N",)], min_rows=3)
    gap = data["gap_mm"] * 1e-3
    force = data["force_N"]
    lines = _data_lines(path)
    if gap[0] != 0.0:
        raise ConfigError(
            f"line {lines[0]}",
            f"first gap is {gap[0] * 1e3:g} mm, not 0 (the element reaches contact)",
            "a table starting at gap 0 mm",
            src,
        )
    bad = np.flatnonzero(np.diff(gap) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ConfigError(
            f"line {lines[i]}",
            f"gap not increasing ({gap[i - 1] * 1e3:g} mm then {gap[i] * 1e3:g} mm)",
            "strictly increasing gap_mm",
            src,
        )
    if force[0] <= 0 or np.any(force < 0):
        i = int(np.argmax(force < 0)) if np.any(force < 0) else 0
        raise ConfigError(
            f"line {lines[i]}",
            f"force {force[i]:g} N is not a repelling force",
            "force_N > 0 at contact and >= 0 elsewhere",
            src,
        )
    bad = np.flatnonzero(np.diff(force) > 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ConfigError(
            f"line {lines[i]}",
            f"force rises with the gap ({force[i - 1]:g} N then {force[i]:g} N)",
            "repelling force that does not increase with gap_mm",
            src,
        )
    return ForceCurve(gap, force, "vendor", {"model": "vendor-table", "csv": src})


def element_force_curve(
    geometry: ElementGeometry,
    *,
    force_source: str = "physics",
    vendor_csv: str | Path | None = None,
    quoted_max_force_N: float | None = None,
    use_cache: bool = True,
    directory: str | Path | None = None,
) -> ForceCurve:
    """The pair force an element uses: physics or vendor table, optionally scaled.

    Raises
    ------
    ConfigError
        If a vendor table does not cover the largest gap the element reaches.
    """
    if force_source == "vendor":
        if vendor_csv is None:
            raise ConfigError(
                "element.vendor_csv",
                "is required for force_source = 'vendor'",
                "path of a gap_mm,force_N CSV",
            )
        curve = vendor_force_curve(vendor_csv)
        if curve.d_max < geometry.gap_reach * (1 - 1e-9):
            raise ConfigError(
                "",
                f"table covers gaps up to {curve.d_max * 1e3:.4g} mm but the element reaches "
                f"{geometry.gap_reach * 1e3:.4g} mm (2 R2 sin(alpha_max))",
                f"a table up to >= {geometry.gap_reach * 1e3:.4g} mm",
                str(vendor_csv),
            )
    else:
        curve = physics_force_curve(geometry, use_cache=use_cache, directory=directory)
    if quoted_max_force_N is not None:
        curve = curve.scaled(quoted_max_force_N)
    return curve
