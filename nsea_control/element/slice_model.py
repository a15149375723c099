"""Slice model of the element (SPEC section 2, eqs 4-6): torque, stiffness, figures of merit.

Each magnet is cut into thin radial slices; the slice at radius ``r`` sees the gap (6)
``d(alpha, r) = 2 r sin((alpha_max - alpha)/2)`` (the chord between the two pole-face planes)
and carries its share ``w(r) dr`` of the pair force ``F(d)``, acting tangentially at lever arm
``r``. One side's torque (the ``N`` closing pairs) is ``tau(alpha) = N int r w(r) F(d) dr``:

- box (4): the pole face is a rectangle ``b x h``; its slices have equal area,
  ``w(r) = 1/(R2 - R1)``;
- arc (5): ``w(r) = c r/(R2^2 - R1^2)``. Derivation of ``c``: the slice of an arc magnet at
  radius ``r`` holds the fraction ``beta r dr / (beta (R2^2 - R1^2)/2) = 2 r dr/(R2^2 - R1^2)``
  of the magnet's cross-section (the area-fraction rule the box case uses, applied to the
  annular sector), and the fractions must sum to one over ``R1..R2``, so ``c = 2``. The printed
  ``c = 4`` would count every pair twice: it doubles the torque of a uniform gap. We use
  :data:`ARC_COEFFICIENT` ``= 2``; ``tests/test_element_slice.py`` pins it against the 3-D model
  (with 2 the two agree within the tolerance, with 4 they differ by about 2x).

The element is antagonistic: ``tau_net(alpha) = tau(alpha) - tau(-alpha)`` (odd, zero at rest)
and ``k(alpha) = dtau_net/dalpha`` (analytic, from ``dF/dd``). The pair force of ideal magnets
has a ``d ln d`` term at contact, so ``k`` is unbounded at ``alpha_max``: the peak stiffness is
reported as ``k_max = k(alpha_max - 0.5 deg)``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._version import __version__
from ..exceptions import DesignFieldError
from ..profile import HermiteProfile, Profile
from .force import ForceCurve
from .geometry import ElementGeometry

__all__ = [
    "ARC_COEFFICIENT",
    "K_MAX_MARGIN",
    "ElementMetrics",
    "ElementProfile",
    "contact_deflection",
    "element_metrics",
    "gap_offset_profiles",
    "slice_torque",
]

ARC_COEFFICIENT = 2.0
"""Coefficient ``c`` of eq 5 (area-fraction derivation; the paper prints 4)."""

K_MAX_MARGIN = math.radians(0.5)
"""Peak stiffness is evaluated this far before contact, ``alpha_max - 0.5 deg`` [rad]."""

_N_SLICES = 48
_TABLE_POINTS = 2001


@functools.lru_cache(maxsize=8)
def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] (computed once per ``n``: the quadrature's
    eigenvalue problem cost more than a whole slice-model evaluation of a few deflections)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x.flags.writeable = w.flags.writeable = False
    return x, w


def _slices(geometry: ElementGeometry, n: int, c: float) -> tuple[np.ndarray, np.ndarray]:
    """Radii [m] and weights ``N r w(r) dr`` [m] of Gauss-Legendre slices, shape (n,)."""
    g = geometry
    x, wq = _gauss(int(n))
    r = 0.5 * (g.R2 + g.R1) + 0.5 * (g.R2 - g.R1) * x
    dr = 0.5 * (g.R2 - g.R1) * wq
    if g.shape == "box":
        w = np.full(n, 1.0 / (g.R2 - g.R1))
    else:
        w = c * r / (g.R2**2 - g.R1**2)
    return r, g.N * r * w * dr


def slice_torque(
    alpha,
    geometry: ElementGeometry,
    force: ForceCurve,
    *,
    n_slices: int = _N_SLICES,
    arc_coefficient: float = ARC_COEFFICIENT,
) -> tuple[np.ndarray, np.ndarray]:
    """Net antagonistic torque and stiffness of the slice model (eqs 4-6).

    Parameters
    ----------
    alpha : array_like
        Deflections [rad], any shape.
    geometry : ElementGeometry
    force : ForceCurve
        Pair force ``F(d)``; must cover gaps up to ``geometry.gap_reach``.
    n_slices : int
        Gauss-Legendre slices over ``R1..R2``.
    arc_coefficient : float
        ``c`` of eq 5 (arc magnets only).

    Returns
    -------
    tau : ndarray
        Net torque ``tau(alpha) - tau(-alpha)`` [Nm], shape of ``alpha``.
    k : ndarray
        Stiffness ``dtau_net/dalpha`` [Nm/rad], shape of ``alpha``.
    """
    a = np.asarray(alpha, dtype=float)
    r, wr = _slices(geometry, n_slices, arc_coefficient)
    am = geometry.alpha_max
    half = 0.5 * (am - np.stack([a, -a])[..., None])  # (2, ..., n)
    d = 2 * r * np.sin(half)
    dd = -r * np.cos(half)  # d(d)/d(alpha) of each side's own argument
    F = force(d)
    dF = force.dF(d)
    side = F @ wr
    dside = (dF * dd) @ wr
    return side[0] - side[1], dside[0] + dside[1]


class ElementProfile(Profile):
    """Torque-deflection profile of a magnet element from the slice model (eqs 4-6).

    Valid on ``[-alpha_max, alpha_max]`` (contact at the ends). Usable wherever a profile is
    (``nsea gains``, the simulator): ``[profile] kind = "element"``. :meth:`torque_stiffness`,
    :meth:`curve` and :meth:`metrics` evaluate the slice model itself; the profile interface
    (``tau``, ``k``, ``alpha_of_tau``, ...) evaluates a cubic Hermite table of it (exact
    ``tau`` and ``k`` at ``table_points`` nodes clustered towards contact, built on first use),
    so that a simulator calling it every step pays microseconds, not the slice quadrature;
    deflections beyond the range (``extrapolate=True``) use the slice model.

    Parameters
    ----------
    geometry : ElementGeometry
    force : ForceCurve
    n_slices : int
        Radial slices of the quadrature.
    arc_coefficient : float
        ``c`` of eq 5.
    table_points : int
        Nodes of the evaluation table (< 2: evaluate the slice model on every call).

    Raises
    ------
    DesignFieldError
        When the element is not a spring: its stiffness is not positive everywhere on
        ``[-alpha_max, alpha_max]``, or its torque is not odd (key ``element``). Tiny magnets
        scaled to a quoted force do this: ``h_mm = 1e-6`` gives a force that vanishes within
        nanometres of contact, and a stiffness at rest that rounds to below zero.

    Examples
    --------
    >>> from nsea_control.params import ElementParams
    >>> params = ElementParams(a_mm=12, b_mm=30, h_mm=12, quoted_max_force_N=90)
    >>> p = element_profile(params, use_cache=False)
    >>> float(p.tau(0.0)), bool(p.k(0.0) > 0)
    (0.0, True)
    """

    k_peak_margin = K_MAX_MARGIN

    def __init__(
        self,
        geometry: ElementGeometry,
        force: ForceCurve,
        *,
        n_slices: int = _N_SLICES,
        arc_coefficient: float = ARC_COEFFICIENT,
        table_points: int = _TABLE_POINTS,
    ) -> None:
        self.geometry = geometry
        self.force = force
        self.n_slices = int(n_slices)
        self.arc_coefficient = float(arc_coefficient)
        self.table_points = int(table_points)
        self.alpha_max = geometry.alpha_max
        self.alpha_min = -geometry.alpha_max
        self._table = None
        self._check_spring()

    def _check_spring(self) -> None:
        """Refuse an element whose torque is not odd and increasing over its range."""
        u = np.linspace(-1.0, 1.0, max(self.table_points, 401))
        alpha = self.alpha_max * np.sin(0.5 * np.pi * u)  # symmetric, dense towards contact
        tau, k = self.torque_stiffness(alpha)
        if self.table_points >= 2:  # the table is built from these nodes: keep them
            from scipy.interpolate import CubicHermiteSpline

            nodes = alpha.copy()
            nodes[0], nodes[-1] = self.alpha_min, self.alpha_max
            if self.table_points == alpha.size:
                spline = CubicHermiteSpline(nodes, tau, k)
                self._table = (spline, spline.derivative())
        scale = float(np.max(np.abs(tau))) if tau.size else 0.0
        if not (np.all(np.isfinite(tau)) and np.all(np.isfinite(k))):
            raise DesignFieldError(
                "element", "torque or stiffness is not finite", "finite magnet forces"
            )
        allowed = (
            "an element whose stiffness k(alpha) > 0 on |alpha| <= alpha_max (torque odd and "
            "increasing); check h_mm, a_mm, b_mm and the force data"
        )
        bad = np.flatnonzero(k <= 0)
        if bad.size or scale <= 0:
            j = int(bad[np.argmin(np.abs(alpha[bad]))]) if bad.size else alpha.size // 2
            raise DesignFieldError(
                "element",
                f"is not a spring: stiffness {float(k[j]):.3g} Nm/rad at alpha = "
                f"{math.degrees(float(alpha[j])):.3g} deg (peak torque {scale:.3g} Nm)",
                allowed,
            )
        odd = float(np.max(np.abs(tau + tau[::-1])))
        if odd > 1e-9 * scale:
            raise DesignFieldError(
                "element",
                f"torque is not odd: tau(alpha) + tau(-alpha) reaches {odd:.3g} Nm",
                allowed,
            )

    def describe(self) -> dict[str, Any]:
        return {
            "kind": "element",
            "geometry": self.geometry.to_dict(),
            "force": {"source": self.force.source, "scale": self.force.scale, **self.force.inputs},
            "arc_coefficient": self.arc_coefficient,
        }

    def torque_stiffness(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """``(tau [Nm], k [Nm/rad])`` in one pass (half the work of two calls)."""
        return slice_torque(
            alpha,
            self.geometry,
            self.force,
            n_slices=self.n_slices,
            arc_coefficient=self.arc_coefficient,
        )

    def _spline(self):
        """Cubic Hermite table of (tau, k), nodes clustered towards contact (built once)."""
        if self._table is None:
            from scipy.interpolate import CubicHermiteSpline

            u = np.linspace(-1.0, 1.0, self.table_points)
            nodes = self.alpha_max * np.sin(0.5 * np.pi * u)
            nodes[0], nodes[-1] = self.alpha_min, self.alpha_max
            tau, k = self.torque_stiffness(nodes)
            spline = CubicHermiteSpline(nodes, tau, k)
            self._table = (spline, spline.derivative())
        return self._table

    def _evaluate(self, alpha: np.ndarray, which: int) -> np.ndarray:
        a = np.asarray(alpha, dtype=float)
        if self.table_points < 2:
            return self.torque_stiffness(a)[which]
        out = self._spline()[which](a)
        outside = np.abs(a) > self.alpha_max
        if np.any(outside):  # extrapolation: the slice model itself (gaps clipped to contact)
            out = np.array(out, dtype=float)
            out[outside] = self.torque_stiffness(a[outside])[which]
        return out

    def _tau(self, alpha: np.ndarray) -> np.ndarray:
        return self._evaluate(alpha, 0)

    def _k(self, alpha: np.ndarray) -> np.ndarray:
        return self._evaluate(alpha, 1)

    def curve(self, n: int = 401) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        alpha = np.linspace(self.alpha_min, self.alpha_max, n)
        tau, k = self.torque_stiffness(alpha)
        return alpha, tau, k

    def metrics(self) -> ElementMetrics:
        """Figures of merit of this element (:func:`element_metrics`)."""
        return element_metrics(self)


def element_profile(element, *, use_cache: bool = True, cache_dir=None) -> ElementProfile:
    """Slice-model profile of an ``[element]`` section (geometry defaults, force source, scale).

    Parameters
    ----------
    element : ElementParams
    use_cache : bool
        Use the disk cache of physics force curves.
    cache_dir : path, optional
        Cache folder (default ``$NSEA_CACHE_DIR`` or ``~/.cache/nsea-control``).

    Returns
    -------
    ElementProfile
    """
    from .force import element_force_curve
    from .geometry import element_geometry

    g = element_geometry(element)
    force = element_force_curve(
        g,
        force_source=element.force_source,
        vendor_csv=element.vendor_csv,
        quoted_max_force_N=element.quoted_max_force_N,
        use_cache=use_cache,
        directory=cache_dir,
    )
    return ElementProfile(g, force)


def contact_deflection(geometry: ElementGeometry, gap_offset: float) -> float:
    """Deflection [rad] at which a pair closes with every gap ``gap_offset`` [m] larger:
    ``alpha_max`` for an offset >= 0 (the faces no longer touch), else where the innermost
    edge ``R1`` closes, ``alpha_max - 2 asin(-gap_offset / (2 R1))``."""
    if gap_offset >= 0.0:
        return geometry.alpha_max
    return geometry.alpha_max - 2.0 * math.asin(min(1.0, -gap_offset / (2.0 * geometry.R1)))


def gap_offset_profiles(
    profile: ElementProfile, gap_offsets, scales=None, *, n_nodes: int = 401
) -> list[HermiteProfile]:
    """The element with every pair's gap offset, one cubic Hermite table per offset.

    The slice model (eqs 4-6) with ``d(alpha, r) = 2 r sin((alpha_max - alpha)/2) + g`` on
    both sides (magnets placed ``g`` further apart, or closer for ``g < 0``: a position error
    of the magnets). The range shrinks to :func:`contact_deflection` for ``g < 0``; gaps beyond
    the force table's reach are held at its last value (the far side's small force).

    Parameters
    ----------
    profile : ElementProfile
        The nominal element (geometry, pair force, slices).
    gap_offsets : array_like, shape (n,)
        Gap offsets [m].
    scales : array_like, shape (n,), optional
        Factors on each table's torque and stiffness (remanence, profile scale); default 1.
    n_nodes : int
        Nodes per table, clustered towards contact like the element's own table.

    Returns
    -------
    list of HermiteProfile
        Exact slice-model torque and stiffness at the nodes.

    Examples
    --------
    >>> from nsea_control.params import ElementParams
    >>> p = element_profile(ElementParams(a_mm=12, b_mm=30, h_mm=12, quoted_max_force_N=90),
    ...                     use_cache=False)
    >>> wide, same = gap_offset_profiles(p, [0.5e-3, 0.0])
    >>> bool(wide.k(0.0) < p.k(0.0)), abs(float(same.k(0.0) / p.k(0.0)) - 1) < 1e-9
    (True, True)
    """
    g = profile.geometry
    offsets = np.atleast_1d(np.asarray(gap_offsets, dtype=float))
    scales = np.ones(offsets.size) if scales is None else np.broadcast_to(scales, offsets.shape)
    r, wr = _slices(g, profile.n_slices, profile.arc_coefficient)
    u = np.sin(0.5 * np.pi * np.linspace(-1.0, 1.0, n_nodes))
    out = []
    for off, scale in zip(offsets.tolist(), np.asarray(scales, dtype=float).tolist(), strict=True):
        a_end = contact_deflection(g, off)
        alpha = a_end * u
        alpha[0], alpha[-1] = -a_end, a_end
        half = 0.5 * (g.alpha_max - np.stack([alpha, -alpha])[..., None])  # (2, m, S)
        d = 2 * r * np.sin(half) + off
        side = profile.force(d) @ wr
        dside = (profile.force.dF(d) * (-r * np.cos(half))) @ wr
        source = f"element with gap offset {1e3 * off:.6g} mm"
        out.append(HermiteProfile(alpha, scale * (side[0] - side[1]),
                                  scale * (dside[0] + dside[1]), source=source))  # fmt: skip
    return out


@dataclass(frozen=True)
class ElementMetrics:
    """Torque, stiffness and figures of merit of a magnet element (the paper's table)."""

    geometry: dict
    """Geometry in config units (mm, deg) with derived values."""
    force: dict
    """Force source, scale and provenance."""
    alpha: np.ndarray = field(repr=False)
    """Deflections of the curves [rad], shape (n,)."""
    tau: np.ndarray = field(repr=False)
    """Net torque [Nm], shape (n,)."""
    k: np.ndarray = field(repr=False)
    """Stiffness [Nm/rad], shape (n,)."""
    peak_torque: float
    """Torque at contact ``tau(alpha_max)`` [Nm]."""
    k0: float
    """Base stiffness ``k(0)`` [Nm/rad]."""
    k_max: float
    """Peak stiffness, reported at ``alpha_max - 0.5 deg`` (k is unbounded at contact) [Nm/rad]."""
    stiffness_ratio: float
    """``k_max / k0`` [-]."""
    alpha_max_deg: float
    """Deflection range [deg]."""
    n_magnets: int
    """Magnets in the element [-]."""
    magnet_volume: float
    """Volume of ONE magnet [m^3]."""
    magnet_mass: float
    """Mass of all magnets [kg]."""
    element_volume: float
    """``pi R2^2 h`` [m^3]."""
    torque_density: float
    """Peak torque per element volume [Nm/m^3]."""
    stiffness_density: float
    """``k0`` per element volume [Nm/(rad m^3)]."""
    version: str = __version__
    """Toolbox version."""

    def summary(self) -> dict[str, Any]:
        """Flat summary in the units of ``nsea element``'s ``summary.json``."""
        return {
            "peak_torque_Nm": self.peak_torque,
            "k0_Nm_per_rad": self.k0,
            "k_max_Nm_per_rad": self.k_max,
            "stiffness_ratio": self.stiffness_ratio,
            "alpha_max_deg": self.alpha_max_deg,
            "n_magnets": self.n_magnets,
            "magnet_volume_mm3": self.magnet_volume * 1e9,
            "magnet_mass_kg": self.magnet_mass,
            "element_volume_mm3": self.element_volume * 1e9,
            "torque_density_Nm_per_mm3": self.torque_density * 1e-9,
            "stiffness_density_Nm_per_rad_mm3": self.stiffness_density * 1e-9,
        }

    def to_dict(self) -> dict[str, Any]:
        """Everything, JSON-serialisable (curves as lists)."""
        return {
            **self.summary(),
            "geometry": self.geometry,
            "force": self.force,
            "alpha_rad": self.alpha.tolist(),
            "tau_Nm": self.tau.tolist(),
            "k_Nm_per_rad": self.k.tolist(),
            "version": self.version,
        }

    def plot(self, ax=None):
        """Torque and stiffness over deflection; returns the figure."""
        from ..plotting import plot_element

        return plot_element(self, ax=ax)


def element_metrics(profile: ElementProfile, *, n: int = 401) -> ElementMetrics:
    """Curves and figures of merit of an element profile.

    Parameters
    ----------
    profile : ElementProfile
    n : int
        Deflections of the curves over ``[-alpha_max, alpha_max]``.

    Returns
    -------
    ElementMetrics
    """
    g = profile.geometry
    alpha, tau, k = profile.curve(n)
    am = g.alpha_max
    ends, kk = profile.torque_stiffness(np.array([am, 0.0, am - K_MAX_MARGIN]))
    peak, k0, k_max = float(ends[0]), float(kk[1]), float(kk[2])
    return ElementMetrics(
        geometry=g.to_dict(),
        force={"source": profile.force.source, "scale": profile.force.scale},
        alpha=alpha,
        tau=tau,
        k=k,
        peak_torque=peak,
        k0=k0,
        k_max=k_max,
        stiffness_ratio=k_max / k0,
        alpha_max_deg=math.degrees(am),
        n_magnets=g.n_magnets,
        magnet_volume=g.magnet_volume,
        magnet_mass=g.magnet_mass,
        element_volume=g.element_volume,
        torque_density=peak / g.element_volume,
        stiffness_density=k0 / g.element_volume,
    )
