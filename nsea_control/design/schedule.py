"""Gain schedule ``N2 = M2(k)``: cheap laws for an embedded controller, with their errors.

Forms (``params`` names in brackets):

- ``"power"``: ``N2 = c0 + c1 k^p`` [c0, c1, p] (fractional power)
- ``"rational"``: ``N2 = (a0 + a1 k) / (1 + b1 k)`` [a0, a1, b1]
- ``"rational2"``: ``N2 = (a0 + a1 k + a2 k^2) / (1 + b1 k + b2 k^2)`` [a0, a1, a2, b1, b2]
- ``"exact"``: the closed-form LQR law (:mod:`nsea_control.design.lqr`) [N1, c, beta, q2_over_R]:
  ``N2 = (sqrt(c^2 + 2 beta k N1 + (beta k)^2 q2/R) - c) / (beta k)``
- ``"lut"``: linear interpolation in a uniform table over ``[k_min, k_max]``, clamped at the ends
  [k_first, dk, n]

Fits minimise the worst relative error (least squares on the relative residual, refined by
L^p norms up to p = 16, a close approach to minimax). Every law reports its worst relative error
against the exact law on a dense grid (2001 log-spaced points) and on the sweep's own points.
Formulas extrapolate outside the range; the table clamps, as the exported C code does.

:func:`fit_gain` offers the same forms (but ``"exact"``) and the same error report for any
scheduled gain, e.g. the discrete ``N1d(k)`` and ``N2d(k)`` of
:mod:`nsea_control.design.discrete`, checked against a reference that evaluates the gain
densely.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from .._machine import available_memory_bytes
from .._version import __version__
from ..exceptions import ConfigError, DesignError
from ..params import Config, require_config
from ..plant import linear_coefficients
from .lqr import LQRSweep, _validated_grid, lqr_gains
from .options import FORMS, GAIN_FORMS

__all__ = [
    "FORMS",
    "GAIN_FORMS",
    "GainFit",
    "ScheduleDesign",
    "ScheduleFit",
    "exact_N2",
    "fit_gain",
    "fit_schedule",
    "profile_coverage",
    "schedule_design",
]

_N_DENSE = 2001


def exact_N2(sweep: LQRSweep, k: np.ndarray | float) -> np.ndarray:
    """The exact LQR law N2(k) for the sweep's actuator and weights [unit s/Nm], shape of ``k``.

    Parameters
    ----------
    sweep : LQRSweep
        Gives the actuator, the control input and the LQR weights (not its grid).
    k : float or ndarray
        Stiffness [Nm/rad], > 0, any shape.

    Returns
    -------
    ndarray
        ``N2`` of the closed-form LQR at every ``k`` (eq 8), same shape as ``k``.
    """
    a, c, b = linear_coefficients(sweep.actuator, np.asarray(k, dtype=float), input=sweep.input)
    return lqr_gains(a, c, b, sweep.lqr.Q_matrix, sweep.lqr.R)[1]


def _power(p: np.ndarray, k: np.ndarray) -> np.ndarray:
    return p[0] + p[1] * k ** p[2]


def _rational(p: np.ndarray, k: np.ndarray) -> np.ndarray:
    return (p[0] + p[1] * k) / (1.0 + p[2] * k)


def _rational2(p: np.ndarray, k: np.ndarray) -> np.ndarray:
    return (p[0] + p[1] * k + p[2] * k * k) / (1.0 + p[3] * k + p[4] * k * k)


def _exact(p: np.ndarray, k: np.ndarray) -> np.ndarray:
    N1, c, beta, q2r = p
    bk = beta * k
    y = 2.0 * bk * N1 + bk * bk * q2r
    return y / (np.sqrt(c * c + y) + c) / bk


_MODELS = {
    "power": (_power, ("c0", "c1", "p")),
    "rational": (_rational, ("a0", "a1", "b1")),
    "rational2": (_rational2, ("a0", "a1", "a2", "b1", "b2")),
    "exact": (_exact, ("N1", "c", "beta", "q2_over_R")),
}


def _lut_eval(k: np.ndarray, k_first: float, dk: float, table: np.ndarray) -> np.ndarray:
    x = np.clip((np.asarray(k, dtype=float) - k_first) / dk, 0.0, table.size - 1)
    i = np.minimum(x.astype(np.intp), table.size - 2)
    frac = x - i
    return table[i] + frac * (table[i + 1] - table[i])


def _table_value(lut_k: np.ndarray, values: np.ndarray, k) -> np.ndarray:
    """A uniform lookup table at ``k`` (linear interpolation, clamped at the ends)."""
    dk = (lut_k[-1] - lut_k[0]) / (lut_k.size - 1)
    return _lut_eval(np.asarray(k, dtype=float), float(lut_k[0]), dk, values)


def _law_value(form: str, params: dict[str, float], lut_k, values, k) -> np.ndarray:
    """A fitted law (:data:`_MODELS`) or, for ``form == "lut"``, its table, at ``k``."""
    if form == "lut":
        return _table_value(lut_k, values, k)
    func, names = _MODELS[form]
    return func(np.array([params[n] for n in names]), np.asarray(k, dtype=float))


@dataclass(frozen=True)
class ScheduleFit:
    """An N2(k) law with its accuracy over the design range.

    Call it: ``fit(k)`` returns N2 [unit s/Nm] at stiffness ``k`` [Nm/rad].
    """

    form: str
    """Form of the law, one of :data:`FORMS`."""
    params: dict[str, float]
    """Named parameters of the law (see the module docstring)."""
    k_min: float
    """Lower end of the design range [Nm/rad]."""
    k_max: float
    """Upper end of the design range [Nm/rad]."""
    max_rel_error: float
    """Worst ``|N2_law/N2_exact - 1|`` over the range [-]."""
    k_worst: float
    """Stiffness where the worst error occurs [Nm/rad]."""
    N1: float
    """Torque gain of the schedule [unit/Nm] (constant over k)."""
    N_FF: float
    """Feed-forward gain, eq 9 [unit/Nm]."""
    lut_k: np.ndarray = field(repr=False)
    """Uniform lookup-table stiffnesses [Nm/rad], shape (lut_points,)."""
    lut_N2: np.ndarray = field(repr=False)
    """Lookup-table N2 values (exact law) [unit s/Nm], shape (lut_points,)."""
    version: str = __version__
    """nsea-control version that made the fit."""

    def __call__(self, k: np.ndarray | float) -> np.ndarray:
        """N2 [unit s/Nm] at stiffness ``k`` [Nm/rad], any shape."""
        return _law_value(self.form, self.params, self.lut_k, self.lut_N2, k)

    def lut(self, k: np.ndarray | float) -> np.ndarray:
        """N2 from the lookup table (linear interpolation, clamped at the ends), shape of ``k``."""
        return _table_value(self.lut_k, self.lut_N2, k)

    def to_dict(self) -> dict[str, Any]:
        """``{"form", "params", "max_rel_error", "k_worst", "k_min", "k_max"}``."""
        return {
            "form": self.form,
            "params": dict(self.params),
            "max_rel_error": self.max_rel_error,
            "k_worst": self.k_worst,
            "k_min": self.k_min,
            "k_max": self.k_max,
        }


def _initial_guess(form: str, k: np.ndarray, N2: np.ndarray) -> np.ndarray:
    if form == "power":
        p, logc = np.polyfit(np.log(k), np.log(N2), 1)
        return np.array([0.0, np.exp(logc), p])
    # N2 (1 + b1 k + ...) = a0 + a1 k + ...: linear in the parameters, weighted by 1/N2
    deg = 1 if form == "rational" else 2
    cols = [k**j for j in range(deg + 1)] + [-(k**j) * N2 for j in range(1, deg + 1)]
    M = np.stack(cols, axis=1) / N2[:, None]
    return np.linalg.lstsq(M, np.ones_like(k), rcond=None)[0]


def _fit_params(form: str, k: np.ndarray, N2: np.ndarray) -> np.ndarray:
    func, _ = _MODELS[form]
    x = _initial_guess(form, k, N2)

    def residual(p: np.ndarray, power: float) -> np.ndarray:
        r = func(p, k) / N2 - 1.0
        return r if power == 2 else np.abs(r) ** (power / 2)

    for power in (2, 4, 8, 16):
        with np.errstate(all="ignore"):
            res = least_squares(residual, x, args=(power,), x_scale="jac", method="lm")
        if np.all(np.isfinite(res.x)):
            x = res.x
    return x


def fit_schedule(sweep: LQRSweep, form: str = "power", *, lut_points: int = 64) -> ScheduleFit:
    """Fit an N2(k) law to a sweep's design range and report its worst relative error.

    Parameters
    ----------
    sweep : LQRSweep
        Gains over the stiffness range ``[sweep.k[0], sweep.k[-1]]``.
    form : {"power", "rational", "rational2", "exact", "lut"}
        Law to fit (see the module docstring).
    lut_points : int
        Entries of the uniform lookup table (``lut`` form, and exported with every fit), >= 2.

    Returns
    -------
    ScheduleFit

    Raises
    ------
    ConfigError
        For an unknown form or ``lut_points < 2``.
    DesignError
        If the sweep spans no range (a single stiffness) or the fit fails.

    Examples
    --------
    >>> from nsea_control import Config, lqr_sweep
    >>> fit = fit_schedule(lqr_sweep(Config()), "power")
    >>> fit.max_rel_error < 0.01
    True
    """
    if form not in FORMS:
        raise ConfigError("form", f"unknown schedule form {form!r}", ", ".join(FORMS), "argument")
    if int(lut_points) != lut_points or lut_points < 2:
        raise ConfigError("lut_points", f"{lut_points!r} is too small", "integer >= 2", "argument")
    k_min, k_max = float(sweep.k[0]), float(sweep.k[-1])
    if not k_max > k_min:
        raise DesignError(
            f"schedule fit needs a stiffness range, got k_min = k_max = {k_min:g} Nm/rad"
        )
    k_dense = np.unique(np.concatenate([np.geomspace(k_min, k_max, _N_DENSE), sweep.k]))
    N2_dense = exact_N2(sweep, k_dense)
    lut_k = np.linspace(k_min, k_max, int(lut_points))
    lut_N2 = exact_N2(sweep, lut_k)
    N1 = float(sweep.N1[0])
    if form == "lut":
        params = {
            "k_first": k_min,
            "dk": (k_max - k_min) / (lut_points - 1),
            "n": float(lut_points),
        }
        approx = _lut_eval(k_dense, k_min, params["dk"], lut_N2)
    else:
        func, names = _MODELS[form]
        if form == "exact":
            _, c, b = linear_coefficients(sweep.actuator, 1.0, input=sweep.input)
            x = np.array([N1, c, float(b), sweep.lqr.Q_matrix[1, 1] / sweep.lqr.R])
        else:
            x = _fit_params(form, k_dense, N2_dense)
        params = {n: float(v) for n, v in zip(names, x, strict=True)}
        approx = func(x, k_dense)
    rel = np.abs(approx / N2_dense - 1.0)
    if not np.all(np.isfinite(rel)):
        raise DesignError(f"schedule fit {form!r} failed: non-finite values over the range")
    worst = int(np.argmax(rel))
    return ScheduleFit(
        form=form,
        params=params,
        k_min=k_min,
        k_max=k_max,
        max_rel_error=float(rel[worst]),
        k_worst=float(k_dense[worst]),
        N1=N1,
        N_FF=sweep.N_FF,
        lut_k=lut_k,
        lut_N2=lut_N2,
    )


def profile_coverage(profile, k_min: float, k_max: float) -> dict[str, Any]:
    """How a stiffness range maps onto an element profile's torque range.

    Parameters
    ----------
    profile : Profile
        Element profile.
    k_min, k_max : float
        Design range of the schedule [Nm/rad].

    Returns
    -------
    dict
        ``profile_k_min``/``profile_k_max``: stiffness range of the profile [Nm/rad] (up to
        ``profile.k_peak_margin`` short of the range ends: a magnet element's stiffness is
        unbounded at contact, so its peak is reported at ``alpha_max - 0.5 deg``);
        ``tau_range_Nm``: its torque range; ``tau_at_k_min_Nm``/``tau_at_k_max_Nm``: smallest
        torque magnitude [Nm] at which the profile reaches ``k_min``/``k_max`` (``None`` if it
        never does); ``covers_profile``: whether ``[k_min, k_max]`` spans every stiffness the
        profile reaches (else the scheduled law extrapolates beyond the design range).
    """
    _, tau, _ = profile.curve(4001)
    margin = profile.k_peak_margin
    alpha_k = np.linspace(profile.alpha_min + margin, profile.alpha_max - margin, 4001)
    k, tau_k = profile.k(alpha_k), profile.tau(alpha_k)

    def torque_reaching(level: float) -> float | None:
        reached = np.flatnonzero(k >= level)
        if reached.size == 0:
            return None
        return float(np.min(np.abs(tau_k[reached])))

    return {
        "profile": profile.describe(),
        "profile_k_min": float(k.min()),
        "profile_k_max": float(k.max()),
        "tau_range_Nm": [float(tau[0]), float(tau[-1])],
        "tau_at_k_min_Nm": torque_reaching(k_min),
        "tau_at_k_max_Nm": torque_reaching(k_max),
        "covers_profile": bool(k.min() >= k_min and k.max() <= k_max),
    }


@dataclass(frozen=True)
class ScheduleDesign:
    """A config's whole gain-schedule design: the sweep, the exported law and every law's error."""

    sweep: LQRSweep
    """LQR gains over the stiffness grid."""
    fit: ScheduleFit
    """The exported N2(k) law (``[schedule] fit`` unless overridden)."""
    fits: dict[str, ScheduleFit]
    """Every law of :data:`FORMS`, for comparison."""
    coverage: dict[str, Any] | None
    """:func:`profile_coverage` of the element profile, ``None`` when no profile was given
    (:func:`nsea_control.build.schedule_design` always gives the config's)."""

    @property
    def input_unit(self) -> str:
        """Unit of the control input: ``"A"`` (current) or ``"Nm"`` (motor torque)."""
        return "A" if self.sweep.input == "current" else "Nm"

    def to_dict(self) -> dict[str, Any]:
        """The ``summary.json`` keys of ``nsea gains``: ``N1``, ``N_FF``, ``k_min``, ``k_max``,
        ``n_points``, ``engine``, ``input``, ``fit`` = {``form``, ``params``, ``max_rel_error``},
        ``fit_errors`` (every law) and ``profile_coverage``."""
        s, f = self.sweep, self.fit
        return {
            "N1": float(s.N1[0]),
            "N_FF": s.N_FF,
            "k_min": float(s.k[0]),
            "k_max": float(s.k[-1]),
            "n_points": int(s.k.size),
            "engine": s.engine,
            "input": s.input,
            "fit": {"form": f.form, "params": f.params, "max_rel_error": f.max_rel_error},
            "fit_errors": {name: g.max_rel_error for name, g in self.fits.items()},
            "profile_coverage": self.coverage,
        }

    def plot(self, ax=None):
        """N1 and N2 over k, the exported law dashed (:func:`nsea_control.plotting.plot_gains`)."""
        return self.sweep.plot(ax=ax, fit=self.fit)


_BYTES_PER_POINT = 200.0  # the sweep's arrays, the fits' evaluations and a CSV row
_SECONDS_PER_POINT = {"closed-form": 5e-6, "python-control": 1e-3}  # sweep + tables written


def _check_grid_budget(config, engine: str) -> None:
    """Refuse a grid that needs more memory or time than the machine and the budget allow."""
    sched = config.schedule
    n = len(sched.k_values) if sched.k_values is not None else sched.n_points
    seconds = n * _SECONDS_PER_POINT.get(engine, 1e-3)
    avail = available_memory_bytes()
    limit_s = config.simulation.time_budget_s
    if n * _BYTES_PER_POINT > 0.5 * avail:
        raise ConfigError("schedule.n_points", f"{n:g} grid points need about "
                          f"{n * _BYTES_PER_POINT / 1e9:.3g} GB",
                          f"<= {0.5 * avail / 1e9:.3g} GB (half the memory available)",
                          config.origin("schedule.n_points"))  # fmt: skip
    if seconds > limit_s:
        raise ConfigError("schedule.n_points", f"{n:g} grid points with the {engine} engine "
                          f"need about {seconds:.3g} s",
                          f"estimated time <= simulation.time_budget_s = {limit_s:g} s",
                          config.origin("schedule.n_points"))  # fmt: skip


def schedule_design(
    config: Config, *, engine: str | None = None, form: str | None = None, profile=None
) -> ScheduleDesign:
    """Design a config's gain schedule: LQR sweep, every N2(k) law, coverage of a profile.

    The Config-level entry point, which also builds the config's profile for the coverage, is
    :func:`nsea_control.build.schedule_design` (``nsea_control.schedule_design``).

    Parameters
    ----------
    config : Config
    engine : {"closed-form", "python-control"}, optional
        Default ``[lqr] engine``.
    form : str, optional
        Exported law, one of :data:`FORMS`; default ``[schedule] fit``.
    profile : Profile, optional
        Element profile whose coverage to report; without one ``coverage`` is ``None``.

    Returns
    -------
    ScheduleDesign

    Examples
    --------
    >>> from nsea_control import Config
    >>> design = schedule_design(Config())
    >>> design.fit.form, design.to_dict()["fit"]["max_rel_error"] < 0.01, design.coverage
    ('power', True, None)
    """
    from .lqr import lqr_sweep

    config = require_config(config)
    _check_grid_budget(config, engine or config.lqr.engine)
    sweep = lqr_sweep(config, engine=engine)
    lut_points = config.schedule.lut_points
    fits = {f: fit_schedule(sweep, f, lut_points=lut_points) for f in FORMS}
    chosen = form or config.schedule.fit
    if chosen not in fits:
        raise ConfigError("form", f"unknown schedule form {chosen!r}", ", ".join(FORMS), "argument")
    k_lo, k_hi = float(sweep.k[0]), float(sweep.k[-1])
    coverage = None if profile is None else profile_coverage(profile, k_lo, k_hi)
    return ScheduleDesign(sweep=sweep, fit=fits[chosen], fits=fits, coverage=coverage)


# ---------------------------------------------------------------------------------------------
# generic gain laws: the same forms and error report for any scheduled gain (N1d, N2d, ...)

_NUMERATOR = {"power": (0, 1), "rational": (0, 1), "rational2": (0, 1, 2)}


@dataclass(frozen=True)
class GainFit:
    """A law ``g(k)`` for one scheduled gain, with its accuracy over the design range.

    The generic counterpart of :class:`ScheduleFit` (same forms and parameter names, see the
    module docstring). Call it: ``fit(k)`` returns the gain at stiffness ``k`` [Nm/rad].
    """

    name: str
    """Which gain the law is for (``"N1d"``, ``"N2d"``, ...)."""
    form: str
    """Form of the law, one of :data:`GAIN_FORMS`."""
    params: dict[str, float]
    """Named parameters of the law (see the module docstring)."""
    k_min: float
    """Lower end of the design range [Nm/rad]."""
    k_max: float
    """Upper end of the design range [Nm/rad]."""
    max_rel_error: float
    """Worst ``|g_law/g - 1|`` over the checked stiffnesses [-]."""
    k_worst: float
    """Stiffness where the worst error occurs [Nm/rad]."""
    checked: str
    """Where the error was checked: ``"dense"`` (2001 log-spaced points and the given ones,
    the gain evaluated there by the reference) or ``"points"`` (the given points only)."""
    n_checked: int
    """Number of stiffnesses the error was checked at [-]."""
    lut_k: np.ndarray = field(repr=False)
    """Uniform lookup-table stiffnesses [Nm/rad], shape (lut_points,)."""
    lut_values: np.ndarray = field(repr=False)
    """Lookup-table values of the gain, shape (lut_points,): the reference there, or linear
    interpolation of the given points without one."""
    version: str = __version__
    """nsea-control version that made the fit."""

    def __call__(self, k: np.ndarray | float) -> np.ndarray:
        """The gain at stiffness ``k`` [Nm/rad], any shape."""
        return _law_value(self.form, self.params, self.lut_k, self.lut_values, k)

    def lut(self, k: np.ndarray | float) -> np.ndarray:
        """The gain from the lookup table (linear interpolation, clamped), shape of ``k``."""
        return _table_value(self.lut_k, self.lut_values, k)

    def to_dict(self) -> dict[str, Any]:
        """``{"name", "form", "params", "max_rel_error", "k_worst", "k_min", "k_max",
        "checked", "n_checked"}``."""
        return {
            "name": self.name,
            "form": self.form,
            "params": dict(self.params),
            "max_rel_error": self.max_rel_error,
            "k_worst": self.k_worst,
            "k_min": self.k_min,
            "k_max": self.k_max,
            "checked": self.checked,
            "n_checked": self.n_checked,
        }


def _validated_gain_args(k, values, form, lut_points) -> tuple[np.ndarray, np.ndarray]:
    if form not in GAIN_FORMS:
        raise ConfigError("form", f"unknown gain form {form!r}", ", ".join(GAIN_FORMS), "argument")
    if isinstance(lut_points, bool) or int(lut_points) != lut_points or lut_points < 2:
        raise ConfigError("lut_points", f"{lut_points!r} is too small", "integer >= 2", "argument")
    k = _validated_grid(k)
    if k.size < 2:
        raise DesignError(f"a gain law needs a stiffness range, got the single k = {k[0]:g} Nm/rad")
    values = np.asarray(values, dtype=float)
    if values.shape != k.shape:
        raise ConfigError(
            "values",
            f"shape {values.shape} differs from k's {k.shape}",
            "one value per k",
            "argument",
        )
    if not np.all(np.isfinite(values)) or not (np.all(values > 0) or np.all(values < 0)):
        raise ConfigError(
            "values",
            "must be finite and of one sign (the fits minimise the relative error)",
            "all > 0 or all < 0",
            "argument",
        )
    return k, values


def _fit_signed(form: str, k: np.ndarray, values: np.ndarray) -> np.ndarray:
    """:func:`_fit_params` for a one-signed gain: fit ``|g|``, then flip the numerator (every
    law is linear in its numerator parameters, and the relative residual is sign-blind)."""
    sign = float(np.sign(values[0]))
    x = _fit_params(form, k, sign * values)
    x[list(_NUMERATOR[form])] *= sign
    return x


def _reference_values(k, values, lut_k, reference) -> tuple[np.ndarray, ...]:
    """The dense check grid (2001 log-spaced points and ``k``), the reference gain on it and on
    the table; ``values`` must equal ``reference(k)``."""
    k_chk = np.unique(np.concatenate([np.geomspace(k[0], k[-1], _N_DENSE), k]))
    g_chk = np.asarray(reference(k_chk), dtype=float)
    lut_values = np.asarray(reference(lut_k), dtype=float)
    at_k = g_chk[np.searchsorted(k_chk, k)]
    if not np.allclose(at_k, values, rtol=1e-9, atol=0.0):
        j = int(np.argmax(np.abs(at_k / values - 1.0)))
        raise ConfigError(
            "values",
            f"differ from reference(k) at k = {k[j]:g} ({values[j]:g} vs {at_k[j]:g})",
            "values = reference(k)",
            "argument",
        )
    return k_chk, g_chk, lut_values


def fit_gain(
    k,
    values,
    form: str = "power",
    *,
    lut_points: int = 64,
    reference=None,
    name: str = "gain",
) -> GainFit:
    """Fit a law ``g(k)`` to a scheduled gain and report its worst relative error honestly.

    Parameters
    ----------
    k : array_like, shape (n_points,)
        Stiffness grid [Nm/rad], strictly increasing, at least 2 points.
    values : array_like, shape (n_points,)
        The gain at ``k``; finite, one sign.
    form : {"power", "rational", "rational2", "lut"}
        Law to fit (module docstring).
    lut_points : int
        Entries of the uniform lookup table, >= 2.
    reference : callable, optional
        ``reference(k) -> gain`` evaluating the exact gain anywhere in range (e.g. the design
        engine). With it the law is fitted to, and checked on, 2001 log-spaced points plus
        ``k`` (as :func:`fit_schedule` does with the exact N2 law) and the table holds exact
        values; ``values`` must then equal ``reference(k)``. Without it the fit and the error
        use the given points only (``checked = "points"``), which can understate the error
        between them.
    name : str
        Label of the gain (``"N1d"``, ``"N2d"``, ...), kept in the result.

    Returns
    -------
    GainFit

    Raises
    ------
    ConfigError
        For a bad form, table size, grid or values, or values that disagree with the reference.
    DesignError
        If the fit fails (non-finite over the range).

    Examples
    --------
    >>> k = np.linspace(30.0, 300.0, 50)
    >>> fit = fit_gain(k, 2.0 * k**-0.5, "power", reference=lambda kk: 2.0 * kk**-0.5)
    >>> fit.max_rel_error < 1e-9, fit.checked
    (True, 'dense')
    """
    k, values = _validated_gain_args(k, values, form, lut_points)
    k_min, k_max = float(k[0]), float(k[-1])
    lut_k = np.linspace(k_min, k_max, int(lut_points))
    if reference is None:
        k_chk, g_chk, lut_values = k, values, np.interp(lut_k, k, values)
    else:
        k_chk, g_chk, lut_values = _reference_values(k, values, lut_k, reference)
    if form == "lut":
        dk = (k_max - k_min) / (lut_points - 1)
        params = {"k_first": k_min, "dk": dk, "n": float(lut_points)}
        approx = _lut_eval(k_chk, k_min, dk, lut_values)
    else:
        func, names = _MODELS[form]
        x = _fit_signed(form, k_chk, g_chk)
        params = {n: float(v) for n, v in zip(names, x, strict=True)}
        approx = func(x, k_chk)
    rel = np.abs(approx / g_chk - 1.0)
    if not np.all(np.isfinite(rel)):
        raise DesignError(f"gain fit {form!r} of {name} failed: non-finite values over the range")
    worst = int(np.argmax(rel))
    return GainFit(
        name=name,
        form=form,
        params=params,
        k_min=k_min,
        k_max=k_max,
        max_rel_error=float(rel[worst]),
        k_worst=float(k_chk[worst]),
        checked="points" if reference is None else "dense",
        n_checked=int(k_chk.size),
        lut_k=lut_k,
        lut_values=lut_values,
    )
