"""Torque-deflection profiles of the elastic element.

A profile maps the deflection ``alpha`` [rad] to the element torque ``tau(alpha)`` [Nm] and the
stiffness ``k(alpha) = dtau/dalpha`` [Nm/rad], and back (``alpha_of_tau``, ``k_of_tau``). It is
valid on ``[alpha_min, alpha_max]`` only: a deflection or torque outside that range raises
:class:`~nsea_control.exceptions.ProfileRangeError` unless the call passes ``extrapolate=True``
(an explicit request to evaluate the formula beyond the range). ``in_range`` gives the mask.

Implementations: :class:`SinhProfile` (the paper's simulation model), :class:`PolynomialProfile`
(odd polynomial, e.g. fitted to measurements), :class:`TableProfile` (measured or computed
(alpha, tau) points, monotone cubic interpolation). Magnet-element profiles live in
:mod:`nsea_control.element`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import PchipInterpolator

from .csvdata import read_numeric_csv
from .exceptions import ConfigError, DesignError, ProfileRangeError

__all__ = [
    "MeasuredFit",
    "PolynomialProfile",
    "Profile",
    "SinhProfile",
    "TableProfile",
    "fit_measured_profile",
    "profile_from_config",
]

_RANGE_TOL = 1e-12


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(
            name, f"{value!r} is not a positive finite number", "value > 0", "argument"
        )
    return value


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
    DesignError
        If the stiffness is not positive over the whole range (the profile must be monotonic).

    Examples
    --------
    >>> p = PolynomialProfile([30.0, 5000.0], alpha_max=0.2)
    >>> float(p.tau(0.1))
    8.0
    """

    def __init__(self, coeffs, alpha_max: float) -> None:
        c = np.asarray(coeffs, dtype=float).ravel()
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
            raise DesignError(
                f"profile.coeffs: polynomial is not monotonic: stiffness {float(k[j]):.4g} "
                f"Nm/rad at alpha = {bad:.4g} rad (allowed: stiffness > 0 on |alpha| <= alpha_max)"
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
        Deflections [rad], strictly increasing.
    tau : array_like, shape (n,)
        Torques [Nm], strictly increasing.

    Examples
    --------
    >>> p = TableProfile([0.0, 0.05, 0.1], [0.0, 2.0, 6.0])
    >>> p.alpha_min, float(p.tau(-0.05))
    (-0.1, -2.0)
    """

    def __init__(self, alpha, tau, *, source: str = "argument") -> None:
        a = np.asarray(alpha, dtype=float).ravel()
        t = np.asarray(tau, dtype=float).ravel()
        if a.size != t.size or a.size < 2:
            raise ConfigError(
                "alpha, tau",
                f"need equal lengths >= 2, got {a.size} and {t.size}",
                ">= 2 points",
                source,
            )
        for name, v in (("alpha", a), ("tau", t)):
            bad = np.flatnonzero(np.diff(v) <= 0)
            if bad.size:
                i = int(bad[0])
                raise ConfigError(
                    f"point {i + 2}",
                    f"{name} not strictly increasing ({v[i]:g} then {v[i + 1]:g})",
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
        self._interp = PchipInterpolator(a, t, extrapolate=True)
        self._deriv = self._interp.derivative()
        self._inverse = PchipInterpolator(t, a, extrapolate=True)
        self.source = source

    @classmethod
    def from_csv(cls, path: str | Path) -> TableProfile:
        """Read a table with header ``alpha_rad,tau_Nm`` or ``alpha_deg,tau_Nm``.

        Raises
        ------
        ConfigError
            Naming the file and line of a malformed row or a non-monotonic point.
        """
        data, names = read_numeric_csv(path, [("alpha_rad", "alpha_deg"), ("tau_Nm",)])
        alpha = data[names[0]]
        if names[0] == "alpha_deg":
            alpha = np.radians(alpha)
        return cls(alpha, data["tau_Nm"], source=str(path))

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


def profile_from_config(config) -> Profile:
    """Build the profile a config asks for (``[profile] kind``).

    Parameters
    ----------
    config : Config
        Loaded config; ``kind = "element"`` needs its ``[element]`` section.

    Returns
    -------
    Profile
    """
    p = config.profile
    if p.kind == "sinh":
        return SinhProfile(p.k0, p.lam, p.alpha_max)
    if p.kind == "polynomial":
        return PolynomialProfile(p.coeffs, p.alpha_max)
    if p.kind == "table":
        return TableProfile.from_csv(p.csv)
    if config.element is None:
        raise ConfigError(
            "profile.kind",
            "'element' needs an [element] section",
            "[element] present",
            config.source,
        )
    from .element import element_profile

    return element_profile(config.element)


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
    """Range of the fitted profile ``[-alpha_max, alpha_max]`` [rad] (largest measured |alpha|)."""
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
        For mismatched or too few points, or an even or non-positive degree.

    Examples
    --------
    >>> a = np.radians(np.arange(0, 11))
    >>> fit = fit_measured_profile(a, 30 * a + 4000 * a**3)
    >>> [round(c, 6) for c in fit.coeffs], fit.residual_max < 1e-9
    ([30.0, 4000.0, 0.0], True)
    """
    from scipy.optimize import lsq_linear

    a = np.asarray(alpha, dtype=float).ravel()
    t = np.asarray(tau, dtype=float).ravel()
    if a.size != t.size:
        raise ConfigError(
            "alpha, tau", f"lengths differ ({a.size} and {t.size})", "equal lengths", "argument"
        )
    if degree < 1 or degree % 2 == 0:
        raise ConfigError("degree", f"{degree} is not a positive odd number", "1, 3, 5, ...")
    n_coef = (degree + 1) // 2
    if a.size < n_coef or not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
        raise ConfigError(
            "alpha, tau",
            f"need >= {n_coef} finite points for degree {degree}, got {a.size}",
            f">= {n_coef} finite points",
            "argument",
        )
    alpha_max = float(np.max(np.abs(a)))
    if alpha_max <= 0:
        raise ConfigError("alpha", "all deflections are zero", "some alpha != 0", "argument")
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
