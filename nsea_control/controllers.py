"""Torque controllers of the actuator: gain-scheduled and fixed-gain LQR laws (SPEC section 4).

Every controller computes the motor current [A] from the measured deflection::

    i = N_FF tau_ref - N1 tau_hat - N2(k_hat) tau_hat_dot,
    tau_hat = tau(alpha), k_hat = k(alpha), tau_hat_dot = k(alpha) alpha_dot

with ``alpha = theta/n - q`` and ``alpha_dot = omega/n - q_dot``; ``tau`` and ``k`` are the
controller's model of the element (its ``profile``, normally the plant's own). The scheduled
controller evaluates ``N2`` from the exact LQR law, a fitted law or the lookup table of
:mod:`nsea_control.design.schedule`; a fixed-gain controller uses the LQR gains designed at one
stiffness (``"low"`` at ``k_low``, ``"high"`` at ``k_high``). ``N_FF`` is eq 9.

A controller is continuous (evaluated at every integration stage) or sampled: at ``rate_hz`` it
reads the deflection, differentiates the torque estimate with a first-order filtered difference
(cut-off ``derivative_filter_hz``), and holds its current (zero-order hold). Both clip the current
at ``+-current_limit_A``. The simulator (:mod:`nsea_control.simulate`) runs the laws over a batch.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from .build import profile_from_config
from .design.lqr import LQRSweep, lqr_sweep
from .design.schedule import ScheduleFit, fit_schedule
from .exceptions import ConfigError
from .params import ActuatorParams, Config
from .plant import linear_coefficients
from .profile import PolynomialProfile, Profile

__all__ = [
    "CONTROLLER_NAMES",
    "TorqueController",
    "controllers_from_config",
    "fixed_gain_controller",
    "linear_profile",
    "scheduled_controller",
]

CONTROLLER_NAMES = ("gs", "low", "high")
"""Names of the controllers the studies compare: gain-scheduled, fixed at k_low, fixed at k_high."""


def linear_profile(k: float, alpha_max: float) -> PolynomialProfile:
    """Linear spring ``tau = k alpha`` on ``|alpha| <= alpha_max`` (a linear SEA).

    Parameters
    ----------
    k : float
        Stiffness [Nm/rad], > 0.
    alpha_max : float
        End of the valid range [rad].

    Examples
    --------
    >>> float(linear_profile(30.0, 0.5).tau(0.1))
    3.0
    """
    return PolynomialProfile([float(k)], alpha_max)


@dataclass(frozen=True)
class TorqueController:
    """An LQR torque controller with feed-forward, continuous or sampled.

    Build one with :func:`scheduled_controller` or :func:`fixed_gain_controller`.
    """

    name: str
    """Label of the controller (``"gs"``, ``"low"``, ``"high"`` or a user name)."""
    N1: float
    """Gain on the torque estimate [A/Nm]."""
    N_FF: float
    """Feed-forward gain on the torque reference (eq 9) [A/Nm]."""
    law: str
    """N2 law: ``"exact"``, ``"fit"``, ``"lut"`` (scheduled on ``k_hat``) or ``"fixed"``."""
    profile: Profile
    """The controller's element model: ``tau_hat = tau(alpha)``, ``k_hat = k(alpha)``."""
    schedule: ScheduleFit | None = None
    """N2(k) law of a scheduled controller (``None`` for a fixed one)."""
    N2_fixed: float | None = None
    """Gain on the torque rate of a fixed controller [A s/Nm]."""
    k_design: float | None = None
    """Design stiffness of a fixed controller [Nm/rad]."""
    sampled: bool = False
    """Sampled at ``rate_hz`` with zero-order hold (``False``: continuous)."""
    rate_hz: float = 200.0
    """Controller rate when sampled [Hz]."""
    derivative_filter_hz: float = 50.0
    """Cut-off of the first-order filter on the torque-rate estimate when sampled [Hz]."""
    current_limit_A: float = math.inf
    """Saturation of the motor current [A] (``inf``: none)."""

    def __post_init__(self) -> None:
        if self.law not in ("exact", "fit", "lut", "fixed"):
            raise ConfigError(
                "law", f"unknown N2 law {self.law!r}", "exact, fit, lut, fixed", "argument"
            )
        if (self.law == "fixed") != (self.N2_fixed is not None):
            raise ConfigError(
                "N2_fixed", "is required for law 'fixed' only", "a gain [A s/Nm]", "argument"
            )
        if self.law != "fixed" and self.schedule is None:
            raise ConfigError(
                "schedule", f"is required for law {self.law!r}", "a ScheduleFit", "argument"
            )
        for key in ("rate_hz", "derivative_filter_hz", "current_limit_A"):
            value = getattr(self, key)
            if not value > 0 or math.isnan(value):
                raise ConfigError(key, f"{value!r} must be positive", "value > 0", "argument")

    @property
    def scheduled(self) -> bool:
        """``True`` when N2 follows the stiffness estimate."""
        return self.law != "fixed"

    def N2(self, k: np.ndarray | float) -> np.ndarray:
        """Torque-rate gain [A s/Nm] at stiffness estimate ``k`` [Nm/rad], shape of ``k``."""
        k = np.asarray(k, dtype=float)
        if self.law == "fixed":
            return np.full_like(k, self.N2_fixed)
        if self.law == "lut":
            return self.schedule.lut(k)
        return self.schedule(k)

    def current(self, tau_ref: np.ndarray, alpha: np.ndarray, alpha_dot: np.ndarray) -> np.ndarray:
        """The continuous law: motor current [A] from reference [Nm] and deflection [rad, rad/s].

        Arrays broadcast together; the profile is evaluated with ``extrapolate=True``.

        Examples
        --------
        >>> from nsea_control import Config
        >>> ctrl = scheduled_controller(Config())
        >>> tau0 = 5.0
        >>> alpha0 = ctrl.profile.alpha_of_tau(tau0)
        >>> i = ctrl.current(tau0, alpha0, 0.0)   # equilibrium: g_m n i = tau
        >>> round(float(i * 5.25e-2 * 43), 9)
        5.0
        """
        tau_hat = self.profile.tau(alpha, extrapolate=True)
        k_hat = self.profile.k(alpha, extrapolate=True)
        i = self.N_FF * np.asarray(tau_ref) - self.N1 * tau_hat - self.N2(k_hat) * k_hat * alpha_dot
        return np.clip(i, -self.current_limit_A, self.current_limit_A)

    def with_options(self, **changes: Any) -> TorqueController:
        """A copy with fields replaced (``sampled=True``, ``rate_hz=...``, ``profile=...``)."""
        return dataclasses.replace(self, **changes)

    def describe(self) -> dict[str, Any]:
        """Flat JSON-serialisable description."""
        return {
            "name": self.name,
            "law": self.law,
            "N1": self.N1,
            "N_FF": self.N_FF,
            "N2_fixed": self.N2_fixed,
            "k_design": self.k_design,
            "schedule_form": None if self.schedule is None else self.schedule.form,
            "sampled": self.sampled,
            "rate_hz": self.rate_hz,
            "derivative_filter_hz": self.derivative_filter_hz,
            "current_limit_A": self.current_limit_A,
            "profile": self.profile.describe(),
        }


def _sampling(config: Config, sampled: bool | None) -> dict[str, Any]:
    c = config.controller
    return {
        "sampled": c.sampled if sampled is None else bool(sampled),
        "rate_hz": c.rate_hz,
        "derivative_filter_hz": c.derivative_filter_hz,
        "current_limit_A": c.current_limit_A,
    }


def scheduled_controller(
    config: Config,
    *,
    law: str | None = None,
    sweep: LQRSweep | None = None,
    profile: Profile | None = None,
    sampled: bool | None = None,
    name: str = "gs",
) -> TorqueController:
    """The gain-scheduled LQR controller of a config.

    Parameters
    ----------
    config : Config
        Actuator, LQR weights, schedule grid, ``[controller]`` options.
    law : {"exact", "fit", "lut"}, optional
        N2(k) law; default ``config.controller.schedule``. ``"fit"`` uses ``config.schedule.fit``.
    sweep : LQRSweep, optional
        Gain sweep to schedule on; default ``lqr_sweep(config)``.
    profile : Profile, optional
        The controller's element model; default ``profile_from_config(config)``.
    sampled : bool, optional
        Override ``config.controller.sampled``.
    name : str
        Label.

    Returns
    -------
    TorqueController

    Examples
    --------
    >>> from nsea_control import Config
    >>> ctrl = scheduled_controller(Config())
    >>> ctrl.law, round(float(ctrl.N2(30.0)), 4), round(float(ctrl.N2(300.0)), 4)
    ('exact', 0.1367, 0.0565)
    """
    law = law or config.controller.schedule
    if law not in ("exact", "fit", "lut"):
        raise ConfigError("law", f"unknown schedule law {law!r}", "exact, fit, lut", "argument")
    sweep = sweep if sweep is not None else lqr_sweep(config)
    form = {"exact": "exact", "lut": "lut"}.get(law, config.schedule.fit)
    fit = fit_schedule(sweep, form, lut_points=config.schedule.lut_points)
    return TorqueController(
        name=name,
        N1=float(sweep.N1[0]),
        N_FF=float(sweep.N_FF),
        law=law,
        profile=profile if profile is not None else profile_from_config(config),
        schedule=fit,
        **_sampling(config, sampled),
    )


def fixed_gain_controller(
    config: Config,
    k: float,
    *,
    name: str | None = None,
    profile: Profile | None = None,
    sampled: bool | None = None,
) -> TorqueController:
    """A fixed-gain LQR controller designed at stiffness ``k`` (eq 8 at ``k``).

    Parameters
    ----------
    config : Config
    k : float
        Design stiffness [Nm/rad], > 0.
    name : str, optional
        Label; default ``"k<value>"``.
    profile : Profile, optional
        The controller's element model (estimates); default ``profile_from_config(config)``.
    sampled : bool, optional
        Override ``config.controller.sampled``.

    Examples
    --------
    >>> from nsea_control import Config
    >>> round(fixed_gain_controller(Config(), 300.0).N2_fixed, 4)
    0.0565
    """
    sweep = lqr_sweep(config, k=[float(k)])
    return TorqueController(
        name=name or f"k{k:g}",
        N1=float(sweep.N1[0]),
        N_FF=float(sweep.N_FF),
        law="fixed",
        profile=profile if profile is not None else profile_from_config(config),
        N2_fixed=float(sweep.N2[0]),
        k_design=float(k),
        **_sampling(config, sampled),
    )


def controllers_from_config(
    config: Config,
    names: Sequence[str] | None = None,
    *,
    profile: Profile | None = None,
    sampled: bool | None = None,
) -> dict[str, TorqueController]:
    """The named comparison controllers (``gs``, ``low``, ``high``) of a config.

    Parameters
    ----------
    config : Config
    names : sequence of str, optional
        Subset of :data:`CONTROLLER_NAMES`; default ``config.step.controllers``.
    profile : Profile, optional
        Element model shared by all; default ``profile_from_config(config)``.
    sampled : bool, optional
        Override ``config.controller.sampled``.

    Returns
    -------
    dict of str to TorqueController
    """
    names = list(config.step.controllers if names is None else names)
    bad = [n for n in names if n not in CONTROLLER_NAMES]
    if bad or not names:
        raise ConfigError(
            "controllers",
            f"unknown controller {bad[0]!r}" if bad else "is empty",
            ", ".join(CONTROLLER_NAMES),
            "argument",
        )
    profile = profile if profile is not None else profile_from_config(config)
    out: dict[str, TorqueController] = {}
    for name in names:
        if name == "gs":
            out[name] = scheduled_controller(config, profile=profile, sampled=sampled)
        else:
            k = config.controller.k_low if name == "low" else config.controller.k_high
            out[name] = fixed_gain_controller(
                config, k, name=name, profile=profile, sampled=sampled
            )
    return out


def linearised_loop_stable(
    actuator: ActuatorParams, plant: Profile, controller: TorqueController, tau_op: float
) -> bool:
    """Whether the loop linearised at the operating torque ``tau_op`` [Nm] is stable.

    Continuous controller: ``s^2 + (c + b N2 rho) s + (a + b N1 rho)`` with eq 8's ``a, b, c`` at
    the plant's stiffness ``k = k(alpha_op)`` and ``rho = k_hat/k`` (the controller's stiffness
    model over the plant's). Sampled controller: the ZOH-discretised plant with the sampled law
    (backward-difference torque rate through the first-order filter, held current), stable when
    the spectral radius of the 4-state closed-loop map is below 1. The current limit is ignored
    (saturation alone does not destabilise a stable loop).

    Examples
    --------
    >>> from nsea_control import Config
    >>> cfg = Config()
    >>> gs = scheduled_controller(cfg)
    >>> linearised_loop_stable(cfg.actuator, gs.profile, gs, 5.0)
    True
    >>> slow = gs.with_options(sampled=True, rate_hz=20.0)
    >>> linearised_loop_stable(cfg.actuator, gs.profile, slow, 5.0)
    False
    """
    alpha = float(plant.alpha_of_tau(tau_op))
    k = float(plant.k(alpha))
    k_hat = float(controller.profile.k(alpha, extrapolate=True))
    rho = k_hat / k
    N1, N2 = controller.N1 * rho, float(controller.N2(k_hat)) * rho
    a, c, b = (float(v) for v in linear_coefficients(actuator, k, input="current"))
    if not controller.sampled:
        return bool(c + b * N2 > 0 and a + b * N1 > 0)
    Ts = 1.0 / controller.rate_hz
    A = np.array([[0.0, 1.0], [-a, -c]])
    B = np.array([[0.0], [b]])
    Ad = scipy.linalg.expm(A * Ts)
    Bd = np.linalg.solve(A, (Ad - np.eye(2)) @ B) if abs(a) > 0 else B * Ts
    f = math.exp(-2 * math.pi * controller.derivative_filter_hz * Ts)
    # z = [tau, tau_dot, tau_prev, d_prev]; d = f d_prev + (1 - f)(tau - tau_prev)/Ts
    d_row = np.array([(1 - f) / Ts, 0.0, -(1 - f) / Ts, f])
    i_row = -N1 * np.array([1.0, 0.0, 0.0, 0.0]) - N2 * d_row
    M = np.zeros((4, 4))
    M[:2, :2] = Ad
    M[:2, :] += Bd @ i_row[None, :]
    M[2, 0] = 1.0
    M[3, :] = d_row
    return bool(np.max(np.abs(np.linalg.eigvals(M))) < 1.0)
