"""Torque-deflection profiles of the elastic element.

A profile maps the deflection ``alpha`` [rad] to the element torque ``tau(alpha)`` [Nm] and the
stiffness ``k(alpha) = dtau/dalpha`` [Nm/rad], and back (``alpha_of_tau``, ``k_of_tau``). It is
valid on ``[alpha_min, alpha_max]`` only: a deflection or torque outside that range raises
:class:`~nsea_control.exceptions.ProfileRangeError` unless the call passes ``extrapolate=True``
(an explicit request to evaluate the formula beyond the range). ``in_range`` gives the mask.

Implementations: :class:`SinhProfile` (the paper's simulation model), :class:`PolynomialProfile`
(odd polynomial, e.g. fitted to measurements), :class:`TableProfile` (measured or computed
(alpha, tau) points, monotone cubic interpolation), :class:`HermiteProfile` (a cubic Hermite
table of torques and stiffnesses: what a generated controller evaluates). Magnet-element
profiles live in :mod:`nsea_control.element`; building the profile a config asks for is
:func:`nsea_control.build.profile_from_config` (this module knows no config).

Every profile is a spring: its stiffness is positive over its whole range (so its torque
increases); a profile that is not raises :class:`~nsea_control.exceptions.DesignFieldError`
naming the field.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .csvdata import read_numeric_csv
from .exceptions import ConfigError, DesignFieldError, ProfileRangeError

__all__ = [
    "HermiteProfile",
    "MeasuredFit",
    "PolynomialProfile",
    "Profile",
    "ScaledProfile",
    "SinhProfile",
    "TableProfile",
    "fit_measured_profile",
    "scaled_profile",
]

_RANGE_TOL = 1e-12


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ConfigError(name, f"expected a number, got {value!r}", "value > 0", "argument")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(
            name, f"{value!r} is not a positive finite number", "value > 0", "argument"
        )
    return value


def _float_array(name: str, values, source: str = "argument") -> np.ndarray:
    """``values`` as a 1-D float array; a string (even ``"0.1"``) is refused, not iterated."""
    if isinstance(values, str | bytes):
        raise ConfigError(
            name, f"expected an array of numbers, got the string {values!r}", "numbers", source
        )
    try:
        return np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ConfigError(
            name, f"expected an array of numbers, got {values!r:.60}", "numbers", source
        ) from None


class Profile(ABC):
    """Interface of a monotonic torque-deflection profile.

    Subclasses implement ``_tau`` and ``_k`` on arrays and set ``alpha_min``/``alpha_max``;
    the inverse is generic (safeguarded Newton from a tabulated first guess) unless overridden.
    """

    alpha_min: float
    """Smallest valid deflection [rad]."""
    alpha_max: float
    """Largest valid deflection [rad]."""
    k_peak_margin: float = 0.0
    """Deflection [rad] short of the range ends up to which stiffness figures are reported: 0 for
    smooth profiles; 0.5 deg for magnet elements, whose stiffness is unbounded at contact."""

    @abstractmethod
    def _tau(self, alpha: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def _k(self, alpha: np.ndarray) -> np.ndarray: ...

    def describe(self) -> dict[str, Any]:
        """Kind and parameters of the profile, JSON-serialisable."""
        return {"kind": type(self).__name__}

    # --- range -----------------------------------------------------------------------------
    @property
    def tau_min(self) -> float:
        """Torque at ``alpha_min`` [Nm]."""
        return float(self._tau(np.array(self.alpha_min)))

    @property
    def tau_max(self) -> float:
        """Torque at ``alpha_max`` [Nm]."""
        return float(self._tau(np.array(self.alpha_max)))

    def in_range(self, alpha: np.ndarray | float) -> np.ndarray:
        """``True`` where ``alpha`` [rad] lies in the valid range, same shape as ``alpha``."""
        a = np.asarray(alpha, dtype=float)
        return (a >= self.alpha_min - _RANGE_TOL) & (a <= self.alpha_max + _RANGE_TOL)

    def _check_alpha(self, alpha: np.ndarray, extrapolate: bool) -> None:
        if extrapolate:
            return
        bad = ~self.in_range(alpha)
        if np.any(bad):
            worst = float(np.asarray(alpha)[bad].flat[0])
            raise ProfileRangeError(
                f"deflection {worst:.6g} rad ({math.degrees(worst):.4g} deg) is outside the "
                f"profile's range (allowed: {self.alpha_min:.6g} to {self.alpha_max:.6g} rad, "
                f"{math.degrees(self.alpha_min):.4g} to {math.degrees(self.alpha_max):.4g} deg)"
            )

    def _check_tau(self, tau: np.ndarray, extrapolate: bool) -> None:
        if extrapolate:
            return
        lo, hi = self.tau_min, self.tau_max
        tol = _RANGE_TOL * max(abs(lo), abs(hi), 1.0)
        bad = (tau < lo - tol) | (tau > hi + tol) | np.isnan(tau)
        if np.any(bad):
            worst = float(np.asarray(tau)[bad].flat[0])
            raise ProfileRangeError(
                f"torque {worst:.6g} Nm is outside the profile's range "
                f"(allowed: {lo:.6g} to {hi:.6g} Nm)"
            )

    # --- public evaluation ---------------------------------------------------------------
    def tau(self, alpha: np.ndarray | float, *, extrapolate: bool = False) -> np.ndarray:
        """Element torque [Nm] at deflection ``alpha`` [rad] (any shape)."""
        a = np.asarray(alpha, dtype=float)
        self._check_alpha(a, extrapolate)
        return self._tau(a)

    def k(self, alpha: np.ndarray | float, *, extrapolate: bool = False) -> np.ndarray:
        """Stiffness ``dtau/dalpha`` [Nm/rad] at deflection ``alpha`` [rad] (any shape)."""
        a = np.asarray(alpha, dtype=float)
        self._check_alpha(a, extrapolate)
        return self._k(a)

    def alpha_of_tau(self, tau: np.ndarray | float, *, extrapolate: bool = False) -> np.ndarray:
        """Deflection [rad] at which the element carries torque ``tau`` [Nm] (any shape)."""
        t = np.asarray(tau, dtype=float)
        self._check_tau(t, extrapolate)
        return self._alpha_of_tau(t)

    def k_of_tau(self, tau: np.ndarray | float, *, extrapolate: bool = False) -> np.ndarray:
        """Stiffness [Nm/rad] of the element when it carries torque ``tau`` [Nm]."""
        return self._k(self.alpha_of_tau(tau, extrapolate=extrapolate))

    def curve(self, n: int = 401) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(alpha, tau, k)`` on ``n`` evenly spaced deflections over the valid range."""
        alpha = np.linspace(self.alpha_min, self.alpha_max, n)
        return alpha, self._tau(alpha), self._k(alpha)

    # --- generic inverse -------------------------------------------------------------------
    def _alpha_of_tau(self, tau: np.ndarray) -> np.ndarray:
        lo, hi = self.alpha_min, self.alpha_max
        span = hi - lo
        grid = np.linspace(lo - span, hi + span, 1537)
        tgrid = self._tau(grid)
        alpha = np.interp(tau, tgrid, grid)
        for _ in range(50):
            step = (self._tau(alpha) - tau) / self._k(alpha)
            alpha = alpha - step
            if np.all(np.abs(step) <= 1e-15 * (1.0 + np.abs(alpha))):
                break
        return alpha


class SinhProfile(Profile):
    """Progressive profile ``tau = k0 lam sinh(alpha/lam)`` of the paper's simulations.

    Parameters
    ----------
    k0 : float
        Base stiffness ``k(0)`` [Nm/rad].
    lam : float
        Progression length [rad]: the stiffness grows as ``cosh(alpha/lam)``.
    alpha_max : float
        End of the valid range [rad], symmetric about 0.

    Examples
    --------
    >>> p = SinhProfile(k0=30.0, lam=0.0413, alpha_max=np.radians(10))
    >>> float(p.k(0.0))
    30.0
    >>> round(float(p.k_of_tau(12.0)), 1)
    292.1
    """

    def __init__(self, k0: float, lam: float, alpha_max: float) -> None:
        self.k0 = _positive("k0", k0)
        self.lam = _positive("lam", lam)
        self.alpha_max = _positive("alpha_max", alpha_max)
        self.alpha_min = -self.alpha_max

    def describe(self) -> dict[str, Any]:
        return {"kind": "sinh", "k0": self.k0, "lam": self.lam, "alpha_max": self.alpha_max}

    def _tau(self, alpha: np.ndarray) -> np.ndarray:
        return self.k0 * self.lam * np.sinh(alpha / self.lam)

    def _k(self, alpha: np.ndarray) -> np.ndarray:
        return self.k0 * np.cosh(alpha / self.lam)

    def _alpha_of_tau(self, tau: np.ndarray) -> np.ndarray:
        return self.lam * np.arcsinh(tau / (self.k0 * self.lam))

    def k_of_tau(self, tau: np.ndarray | float, *, extrapolate: bool = False) -> np.ndarray:
        t = np.asarray(tau, dtype=float)
        self._check_tau(t, extrapolate)
        return self.k0 * np.sqrt(1.0 + (t / (self.k0 * self.lam)) ** 2)


class PolynomialProfile(Profile):
    """Odd polynomial profile ``tau = sum_j c[j] alpha^(2j+1)``.

    Parameters
    ----------
    coeffs : sequence of float
        Coefficients of ``alpha^1, alpha^3, alpha^5, ...`` [Nm/rad^(2j+1)].
    alpha_max : float
        End of the valid range [rad], symmetric about 0.

    Raises
    ------
    DesignFieldError
        If the stiffness is not positive over the whole range (the profile must be monotonic).

    Examples
    --------
    >>> p = PolynomialProfile([30.0, 5000.0], alpha_max=0.2)
    >>> float(p.tau(0.1))
    8.0
    """

    def __init__(self, coeffs, alpha_max: float) -> None:
        c = _float_array("coeffs", coeffs)
        if c.size == 0 or not np.all(np.isfinite(c)):
            raise ConfigError(
                "coeffs", "needs at least one finite coefficient", "finite numbers", "argument"
            )
        self.coeffs = c
        self.alpha_max = _positive("alpha_max", alpha_max)
        self.alpha_min = -self.alpha_max
        self._powers = 2 * np.arange(c.size) + 1
        a = np.linspace(0.0, self.alpha_max, 2001)
        k = self._k(a)
        if np.any(k <= 0):
            j = int(np.argmax(k <= 0))
            bad = float(a[j])
            raise DesignFieldError(
                "coeffs",
                f"polynomial is not monotonic: stiffness {float(k[j]):.4g} Nm/rad at alpha = "
                f"{bad:.4g} rad ({math.degrees(bad):.4g} deg)",
                "stiffness > 0 on |alpha| <= alpha_max",
                "argument",
            )

    def describe(self) -> dict[str, Any]:
        return {"kind": "polynomial", "coeffs": self.coeffs.tolist(), "alpha_max": self.alpha_max}

    def _tau(self, alpha: np.ndarray) -> np.ndarray:
        a = np.asarray(alpha, dtype=float)
        return np.polynomial.polynomial.polyval(a * a, self.coeffs) * a

    def _k(self, alpha: np.ndarray) -> np.ndarray:
        a = np.asarray(alpha, dtype=float)
        return np.polynomial.polynomial.polyval(a * a, self.coeffs * self._powers)


class TableProfile(Profile):
    """Profile interpolated from (alpha, tau) points with a monotone cubic (PCHIP).

    The stiffness is the derivative of the interpolant. A table that starts at ``(0, 0)`` and
    covers only ``alpha >= 0`` is mirrored to an odd profile.

    Parameters
    ----------
    alpha : array_like, shape (n,)
        Deflections [rad], strictly increasing, within +-pi rad.
    tau : array_like, shape (n,)
        Torques [Nm], strictly increasing.
    source : str
        Where the points came from, for errors (a CSV path, or ``"argument"``).
    lines : sequence of int, optional
        File line of each point: errors then name ``line N`` (else ``point N``, 1-based).
    alpha_unit : {"rad", "deg"}
        Unit the points were given in, for errors (the values are always radians).

    Examples
    --------
    >>> p = TableProfile([0.0, 0.05, 0.1], [0.0, 2.0, 6.0])
    >>> p.alpha_min, float(p.tau(-0.05))
    (-0.1, -2.0)
    """

    def __init__(
        self,
        alpha,
        tau,
        *,
        source: str = "argument",
        lines=None,
        alpha_unit: str = "rad",
    ) -> None:
        a = _float_array("alpha", alpha, source)
        t = _float_array("tau", tau, source)
        if a.size != t.size or a.size < 2:
            raise ConfigError(
                "alpha, tau",
                f"need equal lengths >= 2, got {a.size} and {t.size}",
                ">= 2 points",
                source,
            )
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
            i = int(np.flatnonzero(~(np.isfinite(a) & np.isfinite(t)))[0])
            raise ConfigError(
                self._where(i, lines), "not a finite number", "finite alpha and tau", source
            )
        deg = alpha_unit == "deg"
        unit, scale, limit = ("deg", 180 / math.pi, "180") if deg else ("rad", 1.0, "3.14159")
        far = np.flatnonzero(np.abs(a) > math.pi * (1 + 1e-12))
        if far.size:
            i = int(far[0])
            hint = "" if deg else " (degrees written under an alpha_rad header?)"
            raise ConfigError(
                self._where(i, lines),
                f"deflection {a[i] * scale:g} {unit} is beyond +-{limit} {unit}{hint}",
                f"|alpha_{unit}| <= {limit}"
                + ("" if deg else "; for degrees use the header alpha_deg"),
                source,
            )
        for name, v, s, u in (("alpha", a, scale, f" {unit}"), ("tau", t, 1.0, " Nm")):
            bad = np.flatnonzero(np.diff(v) <= 0)
            if bad.size:
                i = int(bad[0])
                raise ConfigError(
                    self._where(i + 1, lines),
                    f"{name} not strictly increasing ({v[i] * s:g}{u} then {v[i + 1] * s:g}{u})",
                    f"strictly increasing {name}",
                    source,
                )
        if a[0] == 0.0 and t[0] == 0.0:
            a = np.concatenate([-a[:0:-1], a])
            t = np.concatenate([-t[:0:-1], t])
        self.alpha_points = a
        self.tau_points = t
        self.alpha_min = float(a[0])
        self.alpha_max = float(a[-1])
        from scipy.interpolate import PchipInterpolator  # 0.2 s to import: where used

        self._interp = PchipInterpolator(a, t, extrapolate=True)
        self._deriv = self._interp.derivative()
        self._inverse = PchipInterpolator(t, a, extrapolate=True)
        self.source = source

    @staticmethod
    def _where(i: int, lines) -> str:
        return f"line {lines[i]}" if lines is not None else f"point {i + 1}"

    @classmethod
    def from_csv(cls, path: str | Path) -> TableProfile:
        """Read a table with header ``alpha_rad,tau_Nm`` or ``alpha_deg,tau_Nm``.

        Raises
        ------
        ConfigError
            Naming the file and line of a malformed row, a non-monotonic point or a deflection
            beyond +-pi rad (180 deg), with the value in the file's own unit.
        """
        data, names, lines = read_numeric_csv(
            path, [("alpha_rad", "alpha_deg"), ("tau_Nm",)], with_lines=True
        )
        alpha = data[names[0]]
        deg = names[0] == "alpha_deg"
        if deg:
            alpha = np.radians(alpha)
        return cls(
            alpha,
            data["tau_Nm"],
            source=str(path),
            lines=lines,
            alpha_unit="deg" if deg else "rad",
        )

    def describe(self) -> dict[str, Any]:
        return {"kind": "table", "source": self.source, "n_points": int(self.alpha_points.size)}

    def _tau(self, alpha: np.ndarray) -> np.ndarray:
        return self._interp(alpha)

    def _k(self, alpha: np.ndarray) -> np.ndarray:
        return self._deriv(alpha)

    def _alpha_of_tau(self, tau: np.ndarray) -> np.ndarray:
        alpha = self._inverse(tau)
        for _ in range(3):
            alpha = alpha - (self._interp(alpha) - tau) / self._deriv(alpha)
        return alpha


class HermiteProfile(Profile):
    """Cubic Hermite table: torques and stiffnesses at nodes, a cubic in between.

    The form a generated C controller evaluates (:mod:`nsea_control.codegen`): no library call,
    exact torque and stiffness at the nodes; beyond the end nodes the end cubics continue.

    Parameters
    ----------
    alpha : array_like, shape (m,)
        Nodes [rad], strictly increasing, m >= 2.
    tau : array_like, shape (m,)
        Torque at the nodes [Nm].
    k : array_like, shape (m,)
        Stiffness at the nodes [Nm/rad], positive.
    source : str
        What the table was made from (for :meth:`describe`).

    Examples
    --------
    >>> base = SinhProfile(30.0, 0.0413, 0.17)
    >>> p = HermiteProfile.tabulated(base, 257)
    >>> p.alpha_points.size, abs(float(p.tau(0.1)) - float(base.tau(0.1))) < 1e-6
    (257, True)
    """

    def __init__(self, alpha, tau, k, *, source: str = "argument") -> None:
        a, t, s = (_float_array(name, v) for name, v in (("alpha", alpha), ("tau", tau), ("k", k)))
        if not (a.size == t.size == s.size and a.size >= 2):
            raise ConfigError("alpha, tau, k", f"need equal lengths >= 2, got {a.size}, {t.size}, "
                              f"{s.size}", ">= 2 nodes", source)  # fmt: skip
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(t)) and np.all(np.isfinite(s))):
            raise ConfigError("alpha, tau, k", "not all finite", "finite nodes", source)
        if np.any(np.diff(a) <= 0):
            raise ConfigError("alpha", "nodes not strictly increasing", "increasing", source)
        if np.any(s <= 0):
            raise DesignFieldError("k", "stiffness not positive at every node", "k > 0", source)
        self.alpha_points, self.tau_points, self.k_points = a, t, s
        self.alpha_min, self.alpha_max = float(a[0]), float(a[-1])
        self.source = source
        from scipy.interpolate import CubicHermiteSpline  # 0.2 s to import: where used

        self._spline_tau = CubicHermiteSpline(a, t, s, extrapolate=True)
        self._spline_k = self._spline_tau.derivative()

    @classmethod
    def tabulated(cls, base: Profile, n_points: int) -> HermiteProfile:
        """``base`` on ``n_points`` evenly spaced nodes over its range (exact torque and
        stiffness at the nodes)."""
        if isinstance(n_points, bool) or not isinstance(n_points, int) or n_points < 2:
            raise ConfigError("table_points", f"{n_points!r} is not an integer >= 2",
                              "integer >= 2", "argument")  # fmt: skip
        alpha = np.linspace(base.alpha_min, base.alpha_max, n_points)
        described = base.describe().get("kind", type(base).__name__)
        source = f"{described} on {n_points} nodes"
        out = cls(alpha, base._tau(alpha), base._k(alpha), source=source)
        out.k_peak_margin = base.k_peak_margin
        return out

    def describe(self) -> dict[str, Any]:
        return {"kind": "hermite", "source": self.source, "n_points": int(self.alpha_points.size)}

    def _tau(self, alpha: np.ndarray) -> np.ndarray:
        return self._spline_tau(alpha)

    def _k(self, alpha: np.ndarray) -> np.ndarray:
        return self._spline_k(alpha)


class ScaledProfile(Profile):
    """A profile's torque and stiffness times a factor: ``tau = s tau_base(alpha)``, same range.

    Parameters
    ----------
    base : Profile
    scale : float
        Factor ``s`` [-], > 0.

    Examples
    --------
    >>> p = ScaledProfile(TableProfile([0.0, 0.05, 0.1], [0.0, 2.0, 6.0]), 0.5)
    >>> float(p.tau(0.05)), float(p.alpha_of_tau(1.0))
    (1.0, 0.05)
    """

    def __init__(self, base: Profile, scale: float) -> None:
        self.base = base
        self.scale = _positive("scale", scale)
        self.alpha_min, self.alpha_max = base.alpha_min, base.alpha_max
        self.k_peak_margin = base.k_peak_margin

    def describe(self) -> dict[str, Any]:
        return {"kind": "scaled", "scale": self.scale, "base": self.base.describe()}

    def _tau(self, alpha: np.ndarray) -> np.ndarray:
        return self.scale * self.base._tau(alpha)

    def _k(self, alpha: np.ndarray) -> np.ndarray:
        return self.scale * self.base._k(alpha)

    def _alpha_of_tau(self, tau: np.ndarray) -> np.ndarray:
        return self.base._alpha_of_tau(tau / self.scale)


def scaled_profile(profile: Profile, scale: float) -> Profile:
    """``profile`` with its torque and stiffness times ``scale``, in its own family when it has
    one (sinh: ``k0``; polynomial: the coefficients), else a :class:`ScaledProfile`.

    Examples
    --------
    >>> scaled_profile(SinhProfile(30.0, 0.0413, 0.17), 0.5).describe()["k0"]
    15.0
    """
    if scale == 1.0:
        return profile
    if type(profile) is SinhProfile:
        return SinhProfile(profile.k0 * scale, profile.lam, profile.alpha_max)
    if type(profile) is PolynomialProfile:
        return PolynomialProfile(profile.coeffs * scale, profile.alpha_max)
    return ScaledProfile(profile, scale)


@dataclass(frozen=True)
class MeasuredFit:
    """Odd, monotonic polynomial fitted to measured (deflection, torque) points."""

    alpha: np.ndarray = field(repr=False)
    """Measured deflections [rad], shape (n,)."""
    tau: np.ndarray = field(repr=False)
    """Measured torques [Nm], shape (n,)."""
    coeffs: tuple
    """Coefficients of ``alpha^1, alpha^3, ...`` [Nm/rad^(2j+1)]."""
    alpha_max: float
    """Range of the fitted profile ``[-alpha_max, alpha_max]`` [rad] (the largest measured
    ``abs(alpha)``)."""
    residual_rms: float
    """Root-mean-square fit residual [Nm]."""
    residual_max: float
    """Largest absolute fit residual [Nm]."""
    constrained: bool
    """True when the unconstrained fit was not monotonic and non-negative coefficients were
    imposed (which makes the profile monotonic and progressive)."""

    @property
    def profile(self) -> PolynomialProfile:
        """The fitted profile, usable by the controller and the simulator."""
        return PolynomialProfile(self.coeffs, self.alpha_max)

    @property
    def residuals(self) -> np.ndarray:
        """Measured minus fitted torque [Nm], shape (n,)."""
        return self.tau - self.profile.tau(self.alpha)

    def to_dict(self) -> dict[str, Any]:
        return {
            "coeffs": list(self.coeffs),
            "alpha_max_deg": math.degrees(self.alpha_max),
            "residual_rms_Nm": self.residual_rms,
            "residual_max_Nm": self.residual_max,
            "constrained": self.constrained,
            "n_points": int(self.alpha.size),
        }

    def plot(self, model: Profile | None = None, ax=None):
        """Measured points, the fit and (optionally) a model's prediction; returns the figure."""
        from .plotting import plot_measured_fit

        return plot_measured_fit(self, model=model, ax=ax)


MAX_MEASURED_TORQUE = 1e6
"""Largest measured torque :func:`fit_measured_profile` takes [Nm] (the configs' torque bound)."""


def fit_measured_profile(alpha, tau, *, degree: int = 5) -> MeasuredFit:
    """Fit an odd, monotonic polynomial to a static characterisation (paper Sec. VI).

    ``tau = c1 alpha + c3 alpha^3 + ... + c_degree alpha^degree`` by least squares. When the
    least-squares polynomial is not monotonic over the measured range, the fit is repeated with
    non-negative coefficients (monotonic and progressive by construction).

    Parameters
    ----------
    alpha : array_like, shape (n,)
        Measured deflections [rad] (one-sided or both signs).
    tau : array_like, shape (n,)
        Measured torques [Nm].
    degree : int
        Highest (odd) power.

    Returns
    -------
    MeasuredFit

    Raises
    ------
    ConfigError
        For mismatched lengths, non-finite values, a deflection of 180 deg or more, a torque
        above :data:`MAX_MEASURED_TORQUE`, a torque against the deflection's sign (the data's
        slope through the origin not positive), an even or non-positive degree, or fewer
        distinct non-zero ``|alpha|`` than the degree has coefficients (the fit would be
        underdetermined: four rows at one angle gave coefficients of 1e12).

    Examples
    --------
    >>> a = np.radians(np.arange(0, 11))
    >>> fit = fit_measured_profile(a, 30 * a + 4000 * a**3)
    >>> [round(c, 6) for c in fit.coeffs], fit.residual_max < 1e-9
    ([30.0, 4000.0, 0.0], True)
    """
    from scipy.optimize import lsq_linear

    a = _float_array("alpha", alpha)
    t = _float_array("tau", tau)
    if a.size != t.size:
        raise ConfigError(
            "alpha, tau", f"lengths differ ({a.size} and {t.size})", "equal lengths", "argument"
        )
    if (
        isinstance(degree, bool)
        or not isinstance(degree, int | np.integer)
        or degree < 1
        or (degree % 2 == 0)
    ):
        raise ConfigError(
            "degree", f"{degree!r} is not a positive odd integer", "1, 3, 5, ...", "argument"
        )
    n_coef = (degree + 1) // 2
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
        raise ConfigError("alpha, tau", "has non-finite values", "finite numbers", "argument")
    if np.max(np.abs(a)) >= np.pi:
        raise ConfigError("alpha", f"reaches {np.degrees(np.max(np.abs(a))):.4g} deg",
                          "|deflection| < 180 deg", "argument")  # fmt: skip
    if np.max(np.abs(t)) > MAX_MEASURED_TORQUE:
        raise ConfigError("tau", f"reaches {np.max(np.abs(t)):.4g} Nm",
                          f"|tau| <= {MAX_MEASURED_TORQUE:g} Nm", "argument")  # fmt: skip
    if np.dot(a, t) <= 0.0:
        raise ConfigError("tau", "falls as the deflection grows (or is zero)",
                          "a torque with the sign of its deflection: flip one column's sign",
                          "argument")  # fmt: skip
    # an odd polynomial sees alpha and -alpha as one constraint: count distinct |alpha| > 0
    distinct = np.unique(np.round(np.abs(a[a != 0]) / max(np.abs(a).max(), 1e-300), 9)).size
    if distinct < n_coef:
        raise ConfigError(
            "alpha",
            f"{distinct} distinct non-zero |deflection|"
            + ("s" if distinct != 1 else "")
            + f" in {a.size} points; degree {degree} has {n_coef} coefficients and needs "
            f"at least {n_coef}",
            f">= {n_coef} distinct |alpha| > 0, or a lower degree",
            "argument",
        )
    alpha_max = float(np.max(np.abs(a)))
    powers = 2 * np.arange(n_coef) + 1
    scale = alpha_max**powers  # fit in alpha/alpha_max for conditioning
    X = (a[:, None] / alpha_max) ** powers
    c_scaled = np.linalg.lstsq(X, t, rcond=None)[0]
    grid = np.linspace(0.0, 1.0, 2001)
    k_scaled = (grid[:, None] ** (powers - 1) * powers) @ c_scaled
    constrained = bool(np.any(k_scaled <= 0))
    if constrained:
        c_scaled = lsq_linear(X, t, bounds=(0.0, np.inf)).x
    coeffs = c_scaled / scale
    res = t - X @ c_scaled
    return MeasuredFit(
        alpha=a,
        tau=t,
        coeffs=tuple(float(c) for c in coeffs),
        alpha_max=alpha_max,
        residual_rms=float(np.sqrt(np.mean(res * res))),
        residual_max=float(np.max(np.abs(res))),
        constrained=constrained,
    )
