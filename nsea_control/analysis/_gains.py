"""Scheduled gains ``N(k)`` of a controller as the certificate sees them: value, slope, bounds.

A gain is a constant, one of the schedule laws of :mod:`nsea_control.design.schedule` (the exact
LQR law, the power, rational and rational2 fits) or a uniform lookup table, evaluated as the
controller evaluates it (:meth:`~nsea_control.controllers.GainScheduledLQR.N1_at`, ``N2``). The
certificate needs ``N(k)``, ``dN/dk`` and, for the continuous loops, bounds of ``|dN/dk|`` and of
``|d(k N)/dk|`` over a stiffness cell (``k N2(k)`` is the gain on the deflection rate).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["GainLaw", "N2Law", "gain_law", "n1_law", "n2_law"]

Curve = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class GainLaw:
    """A gain law ``N(k)`` [unit/Nm or unit s/Nm] with ``dN/dk`` and cell bounds of ``|dN/dk|``
    and ``|d(k N)/dk|`` (exact where the law's form allows it, else ``None``)."""

    form: str
    """``"exact"``, ``"power"``, ``"rational"``, ``"rational2"``, ``"lut"`` or ``"fixed"``."""
    value: Curve
    """``N(k)``, shape of ``k``."""
    slope: Curve
    """``dN/dk`` [per Nm/rad] (right-sided at table knots), shape of ``k``."""
    knots: np.ndarray | None = None
    """Table stiffnesses where the slope jumps (``lut``), shape (p,)."""

    @property
    def constant(self) -> bool:
        """``True`` for a fixed gain."""
        return self.form == "fixed"

    def g_slope(self, k: np.ndarray) -> np.ndarray:
        """``d(k N)/dk = N + k dN/dk``, shape of ``k``."""
        return self.value(k) + k * self.slope(k)

    def _cell_max(self, f: Curve, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """``max |f|`` over each cell from its ends and both sides of the table knots inside
        (exact when ``|f|`` takes its extremes there)."""
        bound = np.maximum(np.abs(f(lo)), np.abs(f(hi)))
        if self.knots is None:
            return bound
        cell = np.searchsorted(hi, self.knots, side="left")
        inside = (cell < lo.size) & (self.knots > lo[np.minimum(cell, lo.size - 1)])
        for side in (-1.0, 1.0):
            kk = self.knots[inside] + side * 1e-9 * (1.0 + np.abs(self.knots[inside]))
            np.maximum.at(bound, cell[inside], np.abs(f(kk)))
        return bound

    def g_slope_bound(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray | None:
        """``max |d(k N)/dk|`` over each cell ``[lo, hi]`` (shape (c,)), or ``None`` when the
        form gives no proof. Exact: ``d(k N)/dk`` is monotone for the exact law (its derivative
        has the constant sign of ``q2/R c^2 - N1^2``), the power law and a fixed gain; linear on
        each piece of the table, so its extremes sit at the cell ends and the knots inside."""
        if self.form in ("rational", "rational2"):
            return None
        return self._cell_max(self.g_slope, lo, hi)

    def slope_bound(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray | None:
        """``max |dN/dk|`` over each cell (shape (c,)), or ``None`` without a proof: zero for a
        fixed gain, monotone for the power law, constant on each piece of the table."""
        if self.form == "fixed":
            return np.zeros_like(lo)
        if self.form not in ("power", "lut"):
            return None
        return self._cell_max(self.slope, lo, hi)


N2Law = GainLaw
"""The name of :class:`GainLaw` for a torque-rate gain (kept for callers of the N2 law)."""


def _fixed(value: float) -> GainLaw:
    value = float(value)
    return GainLaw("fixed", lambda k: np.full_like(k, value), np.zeros_like)


def _exact_law(p: dict[str, float]) -> tuple[Curve, Curve]:
    N1, c, beta, q = p["N1"], p["c"], p["beta"], p["q2_over_R"]

    def value(k):
        bk = beta * k
        y = 2.0 * bk * N1 + bk * bk * q
        return y / (np.sqrt(c * c + y) + c) / bk

    def slope(k):
        g_prime = (N1 + beta * q * k) / np.sqrt(c * c + 2 * beta * N1 * k + (beta * k) ** 2 * q)
        return (g_prime - value(k)) / k

    return value, slope


def _power_law(p: dict[str, float]) -> tuple[Curve, Curve]:
    def value(k):
        return p["c0"] + p["c1"] * k ** p["p"]

    def slope(k):
        return p["c1"] * p["p"] * k ** (p["p"] - 1.0)

    return value, slope


def _rational_law(p: dict[str, float], degree: int) -> tuple[Curve, Curve]:
    a = [p["a0"], p["a1"]] + ([p["a2"]] if degree == 2 else [])
    b = [1.0, p["b1"]] + ([p["b2"]] if degree == 2 else [])

    def parts(k):
        num = sum(c * k**j for j, c in enumerate(a))
        den = sum(c * k**j for j, c in enumerate(b))
        dnum = sum(j * c * k ** (j - 1) for j, c in enumerate(a) if j)
        dden = sum(j * c * k ** (j - 1) for j, c in enumerate(b) if j)
        return num, den, dnum, dden

    def value(k):
        num, den, _, _ = parts(k)
        return num / den

    def slope(k):
        num, den, dnum, dden = parts(k)
        return (dnum * den - num * dden) / (den * den)

    return value, slope


def _lut_law(lut_k: np.ndarray, values: np.ndarray) -> GainLaw:
    lut_k, values = np.asarray(lut_k, dtype=float), np.asarray(values, dtype=float)
    steps = np.diff(values) / np.diff(lut_k)

    def value(k):
        return np.interp(k, lut_k, values)

    def slope(k):
        i = np.clip(np.searchsorted(lut_k, k, side="right") - 1, 0, steps.size - 1)
        inside = (k >= lut_k[0]) & (k <= lut_k[-1])
        return np.where(inside, steps[i], 0.0)

    return GainLaw("lut", value, slope, knots=lut_k[1:-1].copy())


def gain_law(gain, *, lut: bool = False) -> GainLaw:
    """The law of one gain as a controller evaluates it.

    Parameters
    ----------
    gain : float, ScheduleFit or GainFit
        A constant, or a schedule (N2's :class:`~nsea_control.design.schedule.ScheduleFit`, any
        gain's :class:`~nsea_control.design.schedule.GainFit`).
    lut : bool
        Evaluate the schedule's lookup table instead of its formula (the controller's
        ``law == "lut"``).

    Returns
    -------
    GainLaw
    """
    from ..design.schedule import GainFit, ScheduleFit

    if not isinstance(gain, ScheduleFit | GainFit):
        return _fixed(gain)
    if lut or gain.form == "lut":
        table = gain.lut_N2 if isinstance(gain, ScheduleFit) else gain.lut_values
        return _lut_law(gain.lut_k, table)
    p = gain.params
    if gain.form == "exact":
        value, slope = _exact_law(p)
    elif gain.form == "power":
        value, slope = _power_law(p)
    else:
        value, slope = _rational_law(p, 2 if gain.form == "rational2" else 1)
    return GainLaw(gain.form, value, slope)


def n2_law(controller) -> GainLaw:
    """The N2 law of an LQR controller (scheduled or fixed, continuous or sampled) with its slope.

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import scheduled_controller
    >>> ctrl = scheduled_controller(Config())
    >>> law = n2_law(ctrl)
    >>> k = np.array([30.0, 300.0])
    >>> law.form, bool(np.allclose(law.value(k), ctrl.N2(k)))
    ('exact', True)
    """
    from ..controllers import FixedGainLQR

    controller = controller.continuous
    if isinstance(controller, FixedGainLQR):
        return _fixed(controller.N2_fixed)
    return gain_law(controller.schedule, lut=controller.law == "lut")


def n1_law(controller) -> GainLaw:
    """The N1 law of an LQR controller: a constant (continuous design, fixed gains) or the
    ``N1d(k)`` schedule of a sampled-data design, as :meth:`N1_at` evaluates it.

    Examples
    --------
    >>> from nsea_control.build import discrete_scheduled_controller
    >>> ctrl = discrete_scheduled_controller("paper_sim", law="lut")
    >>> law = n1_law(ctrl)
    >>> k = np.array([30.0, 300.0])
    >>> law.form, bool(np.allclose(law.value(k), ctrl.N1_at(k)))
    ('lut', True)
    """
    controller = controller.continuous
    return gain_law(controller.N1, lut=getattr(controller, "law", "") == "lut")
