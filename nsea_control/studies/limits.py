"""Limits of the actuator: torque ratings, torque-speed envelope, spring energy and stiffness.

- Rated (continuous) and peak output torque from the two-node thermal model
  (:func:`~nsea_control.analysis.thermal.torque_ratings`, gear efficiency included);
- torque-speed envelope at ``V_bus`` in steady state: ``V_bus = R_w i + k_e n w`` at output speed
  ``w``, current at most the peak (or rated) current, output torque ``n eta (g_m i - R_m n w)``;
- stored spring energy ``E(alpha) = integral_0^alpha tau d alpha`` and the stiffness, both against
  the spring torque.

The first two need the motor's data (``[motor]``, ``[thermal]`` in the config); a config without
them leaves those entries out and says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import cumulative_trapezoid

from ..analysis.thermal import torque_ratings
from ..build import profile_from_config
from ..config import as_config
from ..params import Config
from .feasible import given_sections
from .registry import Study, StudyResult, Table

__all__ = ["STUDY", "ActuatorLimits", "actuator_limits", "torque_speed_envelope"]


def torque_speed_envelope(config: Config, i_max: float, speeds) -> np.ndarray:
    """Largest output torque [Nm] at output speeds ``speeds`` [rad/s] in steady state with the
    current at most ``i_max`` [A] and the winding voltage at most ``V_bus`` (0 beyond no-load)."""
    a, m = config.actuator, config.motor
    eta = config.gearbox.efficiency
    wm = a.n * np.asarray(speeds, dtype=float)
    i = np.minimum(i_max, (m.V_bus - a.g_m * wm) / m.R_w)
    return np.clip(a.n * eta * (a.g_m * i - a.R_m * wm), 0.0, None)


@dataclass(frozen=True)
class ActuatorLimits(StudyResult):
    """The limits and the curves behind them."""

    ratings: Any | None
    """:class:`~nsea_control.analysis.thermal.TorqueRatings` (``None``: left out)."""
    speeds_rad_s: np.ndarray | None
    peak_envelope_Nm: np.ndarray | None
    rated_envelope_Nm: np.ndarray | None
    no_load_speed_rad_s: float | None
    tau_Nm: np.ndarray
    energy_J: np.ndarray
    stiffness_Nm_per_rad: np.ndarray
    left: dict[str, str]
    config: Config = field(repr=False)

    def left_out(self) -> dict[str, str]:
        return dict(self.left)

    def headline(self) -> str:
        parts = []
        if self.ratings is not None:
            parts.append(f"rated {self.ratings.rated_torque_Nm:.3g} Nm, peak "
                         f"{self.ratings.peak_torque_Nm:.3g} Nm output torque")  # fmt: skip
        if self.no_load_speed_rad_s is not None:
            parts.append(f"no-load output speed {self.no_load_speed_rad_s:.3g} rad/s")
        parts.append(f"spring stores {self.energy_J.max():.3g} J at full deflection, stiffness "
                     f"{self.stiffness_Nm_per_rad.min():.3g} to "
                     f"{self.stiffness_Nm_per_rad.max():.3g} Nm/rad")  # fmt: skip
        if self.left:
            parts.append("left out: " + ", ".join(self.left))
        return "; ".join(parts)

    def tables(self) -> list[Table]:
        rows: list[tuple[Any, ...]] = []
        r = self.ratings
        if r is not None:
            th = self.config.thermal
            cond = f"T_ambient {th.T_ambient_C:g} C, winding at most {th.T_max_C:g} C"
            rows += [("rated output torque", r.rated_torque_Nm, "Nm", cond),
                     ("continuous current", r.continuous_current_A, "A", cond),
                     ("peak output torque", r.peak_torque_Nm, "Nm",
                      f"peak current {r.peak_current_A:g} A"),
                     ("gear efficiency", r.efficiency, "-", "")]  # fmt: skip
        if self.no_load_speed_rad_s is not None:
            rows.append(("no-load output speed", self.no_load_speed_rad_s, "rad/s",
                         f"V_bus {self.config.motor.V_bus:g} V"))  # fmt: skip
        rows += [("spring energy at the range ends", float(self.energy_J.max()), "J", ""),
                 ("stiffness at zero torque", float(np.interp(0.0, self.tau_Nm,
                                                              self.stiffness_Nm_per_rad)),
                  "Nm/rad", ""),
                 ("peak stiffness", float(self.stiffness_Nm_per_rad.max()), "Nm/rad",
                  "within the reporting margin of the range ends")]  # fmt: skip
        rows += [(k, "left out", "", v) for k, v in self.left.items()]
        return [Table("limits", "limits of the actuator", ("quantity", "value", "unit",
                                                          "conditions"), tuple(rows))]  # fmt: skip

    def figures(self) -> list[Any]:
        from ..plotting.datasheet import plot_limits

        return [plot_limits(self)]

    def summary(self) -> dict[str, Any]:
        r = self.ratings
        return {
            "rated_torque_Nm": None if r is None else r.rated_torque_Nm,
            "peak_torque_Nm": None if r is None else r.peak_torque_Nm,
            "continuous_current_A": None if r is None else r.continuous_current_A,
            "no_load_output_speed_rad_s": self.no_load_speed_rad_s,
            "max_spring_energy_J": float(self.energy_J.max()),
            "min_stiffness_Nm_per_rad": float(self.stiffness_Nm_per_rad.min()),
            "max_stiffness_Nm_per_rad": float(self.stiffness_Nm_per_rad.max()),
            "left_out": self.left, "headline": self.headline(),
        }  # fmt: skip


def actuator_limits(config: Config | str) -> ActuatorLimits:
    """The limits of a config's actuator (see the module docstring)."""
    config = as_config(config)
    profile = profile_from_config(config)
    margin = profile.k_peak_margin
    alpha = np.linspace(profile.alpha_min + margin, profile.alpha_max - margin, 2001)
    tau, k = profile.tau(alpha), profile.k(alpha)
    a0 = float(profile.alpha_of_tau(0.0)) if profile.tau_min < 0 < profile.tau_max else alpha[0]
    e = cumulative_trapezoid(tau, alpha, initial=0.0)
    energy = e - np.interp(a0, alpha, e)
    given = given_sections(config)
    left: dict[str, str] = {}
    ratings = speeds = peak = rated = no_load = None
    if {"motor", "thermal"} <= given:
        ratings = torque_ratings(config)
    else:
        missing = ", ".join(f"[{s}]" for s in ("motor", "thermal") if s not in given)
        left["torque ratings"] = f"no {missing} section: the defaults are example values"
    if "motor" in given:
        a = config.actuator
        no_load = config.motor.V_bus / (a.g_m * a.n)
        speeds = np.linspace(0.0, no_load, 201)
        i_peak = min(config.drive.current_limit_A, config.controller.current_limit_A)
        if ratings is not None:
            i_peak = min(i_peak, ratings.peak_current_A)
            rated = torque_speed_envelope(config, ratings.continuous_current_A, speeds)
        if not math.isfinite(i_peak):
            i_peak = config.motor.V_bus / config.motor.R_w
        peak = torque_speed_envelope(config, i_peak, speeds)
    else:
        left["torque-speed envelope"] = "no [motor] section (R_w, V_bus)"
    return ActuatorLimits(ratings, speeds, peak, rated, no_load, tau, energy, k, left, config)


STUDY = Study(
    "limits", "Limits: torque ratings, torque-speed envelope, spring",
    lambda config, progress=True: actuator_limits(config),
    "Rated and peak output torque (two-node thermal model), the steady-state torque-speed "
    "envelope at V_bus, the spring's stored energy and stiffness against torque.",
)  # fmt: skip
