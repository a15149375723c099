"""Geometry of the magnet element (SPEC section 2, eqs 1-3) with fit and overlap checks.

Layout. Each half (inner hub A, outer hub B) carries ``N`` segments; the ``2N`` segments are
interleaved, each spans the angle ``beta`` between its two pole-face planes (radial planes), and
the ``2N`` gaps between neighbouring segments span ``alpha_max`` at rest, so (1)
``beta_max = pi/N - alpha_max`` and (2) ``N beta = pi - N alpha_max``. Half B rotated by
``alpha`` closes ``N`` gaps to ``alpha_max - alpha`` and opens the other ``N``.

- Box magnets: every segment holds two boxes, each with its pole face (``b`` radial x ``h``
  axial) on one radial edge of the segment, extending ``a`` into the segment and polarised
  perpendicular to that face, pointing towards the gap (all gap faces are north poles, so every
  face pair repels). The two boxes of a segment clear each other at the inner radius iff
  (3) ``a <= (R2 - b) tan(beta/2)``; the face area ``a b`` is largest at ``b = R2/2``.
- Arc magnets: one arc segment (radii ``R1..R2``, angle ``beta``, height ``h``) per segment,
  circumferentially polarised, alternating direction between the halves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import DesignFieldError

__all__ = [
    "GRADES",
    "NDFEB_DENSITY",
    "ElementGeometry",
    "best_box_length",
    "beta_max",
    "beta_total",
    "box_max_thickness",
    "element_geometry",
]

GRADES: dict[str, float] = {
    "N35": 1.21,
    "N38": 1.25,
    "N40": 1.28,
    "N42": 1.31,
    "N45": 1.35,
    "N48": 1.39,
    "N50": 1.42,
    "N52": 1.45,
}
"""Typical remanence ``B_r`` [T] of sintered NdFeB grades (mid-range of the grade's band)."""

NDFEB_DENSITY = 7500.0
"""Density of sintered NdFeB [kg/m^3]."""


def beta_max(N, alpha_max):
    """Largest angle per magnet segment, eq 1: ``pi/N - alpha_max`` [rad].

    Parameters
    ----------
    N : int or array_like
        Segments per half [-].
    alpha_max : float or array_like
        Deflection at which a pair touches [rad].

    Examples
    --------
    >>> round(math.degrees(beta_max(3, math.radians(10))), 6)
    50.0
    """
    return np.pi / np.asarray(N, dtype=float) - np.asarray(alpha_max, dtype=float)


def beta_total(N, alpha_max):
    """Total angle used by the magnets of one half, eq 2: ``pi - N alpha_max`` [rad]."""
    return np.pi - np.asarray(N, dtype=float) * np.asarray(alpha_max, dtype=float)


def box_max_thickness(R2, b, beta):
    """Largest box thickness that fits a segment of angle ``beta``, eq 3 [m].

    ``a = (R2 - b) tan(beta/2)``: the two boxes of a segment then touch at the inner radius.

    Examples
    --------
    >>> round(float(box_max_thickness(0.060, 0.030, math.radians(50))) * 1e3, 3)
    13.989
    """
    return (np.asarray(R2, dtype=float) - b) * np.tan(np.asarray(beta, dtype=float) / 2)


def best_box_length(R2):
    """Radial box length ``b`` that maximises the face area ``a b`` under eq 3: ``R2/2`` [m]."""
    return np.asarray(R2, dtype=float) / 2


_TOL = 1e-9


@dataclass(frozen=True)
class ElementGeometry:
    """A checked magnet element geometry, SI units.

    Construction raises :class:`~nsea_control.exceptions.DesignFieldError` (a ``DesignError``
    and a ``ConfigError``) naming the field and the limit broken
    when the magnets do not fit (``alpha_max >= pi/N``, ``R1 >= R2``, box thicker than eq 3
    allows, arc angle above ``beta_max``).
    """

    shape: str
    """``"box"`` or ``"arc"``."""
    N: int
    """Segments per half [-]."""
    alpha_max: float
    """Deflection at which a pair touches [rad]."""
    R1: float
    """Inner magnet radius [m]."""
    R2: float
    """Outer magnet radius [m]."""
    h: float
    """Axial magnet height [m]."""
    J: float
    """Remanence (polarisation) of the magnets [T]."""
    a: float = math.nan
    """Box thickness along the magnetisation [m] (NaN for arc)."""
    grade: str = ""
    """Grade name the remanence came from (informative)."""
    density: float = NDFEB_DENSITY
    """Magnet density [kg/m^3]."""

    def __post_init__(self) -> None:
        if self.shape not in ("box", "arc"):
            raise DesignFieldError("element.shape", f"unknown shape {self.shape!r}", "box, arc")
        for name in ("R1", "R2", "h", "J", "alpha_max", "density"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise DesignFieldError(f"element.{name}", f"{v!r} must be positive", "value > 0")
        if self.N < 1:
            raise DesignFieldError("element.N", f"{self.N} must be >= 1", "N >= 1")
        if self.alpha_max >= math.pi / self.N - _TOL:
            raise DesignFieldError(
                "element.alpha_max_deg",
                f"{math.degrees(self.alpha_max):.6g} deg leaves no room for magnets with "
                f"N = {self.N}",
                f"alpha_max < pi/N = {180.0 / self.N:.6g} deg",
            )
        if self.R1 >= self.R2:
            raise DesignFieldError(
                "element.R1_mm",
                f"inner radius {self.R1 * 1e3:.6g} mm is not below R2 = {self.R2 * 1e3:.6g} mm",
                "0 < R1 < R2",
            )
        if self.shape == "box":
            if not (math.isfinite(self.a) and self.a > 0):
                raise DesignFieldError(
                    "element.a_mm", f"box thickness {self.a!r} must be positive", "a > 0"
                )
            a_fit = float(box_max_thickness(self.R2, self.b, self.beta))
            if self.a > a_fit * (1 + 1e-9):
                raise DesignFieldError(
                    "element.a_mm",
                    f"the two boxes of a segment overlap: a = {self.a * 1e3:.6g} mm > "
                    f"(R2 - b) tan(beta/2) = {a_fit * 1e3:.6g} mm",
                    f"a <= {a_fit * 1e3:.6g} mm, eq 3",
                )

    # --- derived -------------------------------------------------------------------------
    @property
    def b(self) -> float:
        """Radial length of a box / radial width of an arc ``R2 - R1`` [m]."""
        return self.R2 - self.R1

    @property
    def beta(self) -> float:
        """Angle of one segment, eq 1 [rad]."""
        return float(beta_max(self.N, self.alpha_max))

    @property
    def beta_total(self) -> float:
        """Total magnet angle of one half, eq 2 [rad]."""
        return float(beta_total(self.N, self.alpha_max))

    @property
    def a_max(self) -> float:
        """Largest box thickness that fits, eq 3 [m] (box only)."""
        return float(box_max_thickness(self.R2, self.b, self.beta))

    @property
    def n_magnets(self) -> int:
        """Magnets in the whole element: ``4N`` boxes or ``2N`` arcs [-]."""
        return 4 * self.N if self.shape == "box" else 2 * self.N

    @property
    def magnet_volume(self) -> float:
        """Volume of ONE magnet [m^3]: ``a b h`` or ``beta/2 (R2^2 - R1^2) h``."""
        if self.shape == "box":
            return self.a * self.b * self.h
        return self.beta / 2 * (self.R2**2 - self.R1**2) * self.h

    @property
    def magnet_mass(self) -> float:
        """Mass of all magnets of the element [kg]."""
        return self.n_magnets * self.magnet_volume * self.density

    @property
    def element_volume(self) -> float:
        """Element volume ``pi R2^2 h`` [m^3] (the figures of merit divide by it)."""
        return math.pi * self.R2**2 * self.h

    @property
    def gap_reach(self) -> float:
        """Largest gap the element reaches, ``2 R2 sin(alpha_max)`` (opening side) [m]."""
        return 2 * self.R2 * math.sin(self.alpha_max)

    def to_dict(self) -> dict[str, Any]:
        """Geometry in config units (mm, deg) plus derived values, JSON-serialisable."""
        out: dict[str, Any] = {
            "shape": self.shape,
            "N": self.N,
            "alpha_max_deg": math.degrees(self.alpha_max),
            "beta_deg": math.degrees(self.beta),
            "R1_mm": self.R1 * 1e3,
            "R2_mm": self.R2 * 1e3,
            "b_mm": self.b * 1e3,
            "h_mm": self.h * 1e3,
            "J_T": self.J,
            "grade": self.grade,
        }
        if self.shape == "box":
            out["a_mm"] = self.a * 1e3
            out["a_max_mm"] = self.a_max * 1e3
        return out


def element_geometry(params) -> ElementGeometry:
    """Geometry of an ``[element]`` section, with its defaults applied.

    Defaults: box ``b = R2/2`` (or ``R2 - R1`` when ``R1`` is given), ``a`` the largest that
    fits (eq 3); arc ``R1 = R2 - b`` when ``b`` is given, else ``R2/2`` (``a_mm`` is rejected).
    ``beta_deg`` when given must equal ``beta_max`` (eq 1).

    Parameters
    ----------
    params : ElementParams

    Returns
    -------
    ElementGeometry

    Raises
    ------
    DesignFieldError
        When the magnets do not fit or overlap, naming the field and the limit.

    Examples
    --------
    >>> from nsea_control.params import ElementParams
    >>> g = element_geometry(ElementParams(a_mm=12, b_mm=30, h_mm=12))
    >>> round(math.degrees(g.beta), 3), round(g.R1 * 1e3, 3)
    (50.0, 30.0)
    """
    p = params
    R2 = p.R2_mm * 1e-3
    alpha_max = math.radians(p.alpha_max_deg)
    if p.shape == "box":
        if p.b_mm is not None:
            b = p.b_mm * 1e-3
            if p.R1_mm is not None and abs(p.R1_mm * 1e-3 - (R2 - b)) > 1e-9:
                raise DesignFieldError(
                    "element.R1_mm",
                    f"{p.R1_mm:g} mm contradicts R2 - b = {(R2 - b) * 1e3:g} mm",
                    "omit R1_mm for box magnets, or R1 = R2 - b",
                )
        elif p.R1_mm is not None:
            b = R2 - p.R1_mm * 1e-3
        else:
            b = float(best_box_length(R2))
        if b >= R2:
            raise DesignFieldError(
                "element.b_mm",
                f"radial length {b * 1e3:g} mm reaches the axis",
                f"b < R2 = {R2 * 1e3:g} mm",
            )
        R1 = R2 - b
    else:
        if p.a_mm is not None:
            raise DesignFieldError(
                "element.a_mm",
                f"{p.a_mm:g} mm is a box thickness; arc magnets span beta",
                "omit a_mm for shape = 'arc'",
            )
        if p.R1_mm is not None:
            R1 = p.R1_mm * 1e-3
        elif p.b_mm is not None:
            R1 = R2 - p.b_mm * 1e-3
        else:
            R1 = R2 / 2
    if p.beta_deg is not None:
        bmax = 180.0 / p.N - p.alpha_max_deg
        if abs(p.beta_deg - bmax) > 1e-6:
            raise DesignFieldError(
                "element.beta_deg",
                f"{p.beta_deg:g} deg does not match pi/N - alpha_max = {bmax:g} deg",
                f"beta = {bmax:g} deg, or omit beta_deg; set alpha_max_deg = 180/N - beta_deg "
                "to design from beta",
            )
    if alpha_max >= math.pi / p.N:
        raise DesignFieldError(
            "element.alpha_max_deg",
            f"{p.alpha_max_deg:g} deg leaves no room for magnets with N = {p.N}",
            f"alpha_max < pi/N = {180.0 / p.N:.6g} deg",
        )
    beta = math.pi / p.N - alpha_max
    a = math.nan
    if p.shape == "box":
        a = p.a_mm * 1e-3 if p.a_mm is not None else float(box_max_thickness(R2, R2 - R1, beta))
    density = getattr(p, "density_kg_m3", NDFEB_DENSITY)
    return ElementGeometry(
        shape=p.shape,
        N=p.N,
        alpha_max=alpha_max,
        R1=R1,
        R2=R2,
        h=p.h_mm * 1e-3,
        J=GRADES[p.grade],
        a=a,
        grade=p.grade,
        density=density,
    )
