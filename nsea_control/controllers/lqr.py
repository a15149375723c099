"""LQR torque controllers: gain-scheduled on the stiffness estimate, or with fixed gains.

Both compute the motor current [A] from the torque front-end (:mod:`.estimator`)::

    i = N_FF tau_ref - N1(k_hat) tau_hat - N2(k_hat) tau_hat_dot

:class:`GainScheduledLQR` evaluates ``N2`` (and, for a sampled-data design, ``N1``) from a
schedule law of :mod:`nsea_control.design.schedule` (``law``: its exact formula, its fit, or its
lookup table); :class:`FixedGainLQR` uses the gains designed at one stiffness. ``N_FF`` is eq 9.

A sampled-data design's ``N1d`` varies with ``k``, and so does its feed-forward
``N_FFd = N1d + 1/(g_m n)`` (eq 9 with the discrete gain). With ``N_FF_offset`` set (the
``1/(g_m n)`` of eq 9) the law schedules the feed-forward with ``N1``::

    i = N_FF_offset tau_ref + N1(k_hat) (tau_ref - tau_hat) - N2(k_hat) tau_hat_dot

which holds ``tau_hat = tau_ref`` at rest whatever the stiffness estimate and the fit error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._jit import njit_inline
from ..design.schedule import GainFit, ScheduleFit
from ..exceptions import ConfigError
from ..model.blob import Blob
from ..profile import Profile
from .base import Controller
from .laws import GAIN_F, gain_eval, pack_gain
from .layout import CF_LAW, KIND_LQR

__all__ = [
    "LAWS",
    "LQR_END",
    "LQR_FF_SCHEDULED",
    "LQR_N1_FORM",
    "FixedGainLQR",
    "GainScheduledLQR",
    "lqr_current",
]

LAWS = ("exact", "fit", "lut")
"""N2(k) laws of the scheduled controller: the exact LQR law, the fitted law, the table."""

_N_FF = CF_LAW
_N1 = CF_LAW + 1
_N2 = CF_LAW + 1 + GAIN_F
_FF_SCHEDULED = CF_LAW + 1 + 2 * GAIN_F  # 1.0: feed-forward N1(k) + N_FF_offset (eq 9)
LQR_END = CF_LAW + 2 + 2 * GAIN_F
"""First slot after the LQR block (laws built on it continue there)."""
LQR_N1_FORM = _N1
"""Slot of the N1 law's form (``GAIN_CONST``: the continuous design's constant N1)."""
LQR_FF_SCHEDULED = _FF_SCHEDULED
"""Slot of the scheduled feed-forward's switch (0.0: the constant N_FF)."""


@njit_inline
def lqr_current(c, blob, r, tau_hat, k_hat, tau_hat_dot):
    """``N_FF r - N1(k_hat) tau_hat - N2(k_hat) tau_hat_dot`` [A], or with the scheduled
    feed-forward ``N_FF_offset r + N1(k_hat) (r - tau_hat) - N2(k_hat) tau_hat_dot``."""
    N1 = gain_eval(c[_N1], c[_N1 + 1], c[_N1 + 2], c[_N1 + 3], c[_N1 + 4], c[_N1 + 5], blob,
                   k_hat)  # fmt: skip
    N2 = gain_eval(c[_N2], c[_N2 + 1], c[_N2 + 2], c[_N2 + 3], c[_N2 + 4], c[_N2 + 5], blob,
                   k_hat)  # fmt: skip
    if c[_FF_SCHEDULED] > 0.0:
        return c[_N_FF] * r + N1 * (r - tau_hat) - N2 * tau_hat_dot
    return c[_N_FF] * r - N1 * tau_hat - N2 * tau_hat_dot


def _pack_lqr(cf, blob: Blob, N_FF: float, N1, N2, *, lut: bool = False,
              N_FF_offset: float | None = None) -> None:  # fmt: skip
    if N_FF_offset is None:
        cf[_N_FF] = N_FF
    else:
        cf[_N_FF], cf[_FF_SCHEDULED] = N_FF_offset, 1.0
    pack_gain(cf, _N1, blob, N1, lut=lut)
    pack_gain(cf, _N2, blob, N2, lut=lut)


@dataclass(frozen=True, kw_only=True)
class GainScheduledLQR(Controller):
    """LQR gains scheduled on the stiffness estimate ``k_hat = k(alpha)``.

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import scheduled_controller
    >>> gs = scheduled_controller(Config())
    >>> gs.law, round(float(gs.N2(30.0)), 4), round(float(gs.N2(300.0)), 4)
    ('exact', 0.1367, 0.0565)
    """

    KIND: ClassVar[int] = KIND_LQR
    name: str = "gs"
    """Label."""
    profile: Profile
    """The controller's model of the spring."""
    N1: float | ScheduleFit | GainFit
    """Gain on the torque estimate [A/Nm]: a constant (continuous design) or a schedule
    (the ``N1d(k)`` law of a sampled-data design)."""
    N_FF: float
    """Feed-forward gain on the reference, eq 9 [A/Nm] (with ``N_FF_offset``: its value at
    the lowest design stiffness, for reference; the law uses :meth:`N_FF_at`)."""
    schedule: ScheduleFit | GainFit
    """The N2(k) law [A s/Nm]."""
    law: str = "exact"
    """How N2 (and a scheduled N1) is evaluated: ``"exact"`` or ``"fit"`` (the schedule's
    formula), ``"lut"`` (its lookup table)."""
    N_FF_offset: float | None = None
    """``1/(g_m n)`` of eq 9 [A/Nm] when the feed-forward is scheduled with N1,
    ``N_FF(k) = N1(k) + N_FF_offset`` (a sampled-data design); ``None``: the constant N_FF."""
    current_limit_A: float = np.inf
    """Saturation of the current command [A]."""

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ConfigError("law", f"unknown N2 law {self.law!r}", ", ".join(LAWS), "argument")
        super().__post_init__()

    def N2(self, k) -> np.ndarray:
        """Torque-rate gain [A s/Nm] at the stiffness estimate ``k`` [Nm/rad]."""
        return self.schedule.lut(k) if self.law == "lut" else self.schedule(k)

    def N1_at(self, k) -> np.ndarray:
        """Torque gain [A/Nm] at the stiffness estimate ``k`` [Nm/rad], as the law evaluates
        it (a constant, or the N1 schedule's formula or table), shape of ``k``."""
        if not isinstance(self.N1, ScheduleFit | GainFit):
            return np.full_like(np.asarray(k, dtype=float), self.N1)
        return self.N1.lut(k) if self.law == "lut" else self.N1(k)

    def N_FF_at(self, k) -> np.ndarray:
        """Feed-forward gain [A/Nm] at the stiffness estimate ``k`` [Nm/rad], shape of ``k``."""
        if self.N_FF_offset is None:
            return np.full_like(np.asarray(k, dtype=float), self.N_FF)
        return self.N1_at(k) + self.N_FF_offset

    def _pack_law(self, cf, blob: Blob) -> None:
        _pack_lqr(cf, blob, self.N_FF, self.N1, self.schedule, lut=self.law == "lut",
                  N_FF_offset=self.N_FF_offset)  # fmt: skip

    def _describe_law(self) -> dict[str, Any]:
        N1 = self.N1.to_dict() if isinstance(self.N1, ScheduleFit | GainFit) else self.N1
        out = {"N1": N1, "N_FF": self.N_FF, "law": self.law, "schedule_form": self.schedule.form}
        if self.N_FF_offset is not None:
            out["N_FF_offset"] = self.N_FF_offset
        return out


@dataclass(frozen=True, kw_only=True)
class FixedGainLQR(Controller):
    """LQR gains designed at one stiffness ``k_design``, used at every deflection.

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import fixed_gain_controller
    >>> round(fixed_gain_controller(Config(), 300.0).N2_fixed, 4)
    0.0565
    """

    KIND: ClassVar[int] = KIND_LQR
    name: str
    """Label."""
    profile: Profile
    """The controller's model of the spring (for the torque estimates)."""
    N1: float
    """Gain on the torque estimate [A/Nm]."""
    N2_fixed: float
    """Gain on the torque-rate estimate [A s/Nm]."""
    N_FF: float
    """Feed-forward gain, eq 9 [A/Nm]."""
    k_design: float
    """Design stiffness [Nm/rad]."""
    current_limit_A: float = np.inf
    """Saturation of the current command [A]."""

    def N2(self, k) -> np.ndarray:
        """The fixed torque-rate gain [A s/Nm], shape of ``k``."""
        return np.full_like(np.asarray(k, dtype=float), self.N2_fixed)

    def _pack_law(self, cf, blob: Blob) -> None:
        _pack_lqr(cf, blob, self.N_FF, self.N1, self.N2_fixed)

    def _describe_law(self) -> dict[str, Any]:
        return {"N1": self.N1, "N2_fixed": self.N2_fixed, "N_FF": self.N_FF,
                "k_design": self.k_design}  # fmt: skip
