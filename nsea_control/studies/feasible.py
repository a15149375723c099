"""Feasible torque amplitude vs frequency per preload (SPEC section 8).

With the output fixed, a spring torque ``tau0 + A sin(w t)`` at a preload of stiffness ``k``
needs the motor angle ``theta = n alpha`` (``alpha = tau/k`` in small signal), so the current
(eq 7, ideal gear) and the winding voltage are

    i / tau = (1/n + n (j w R_m - w^2 I_m) / k) / g_m
    v / tau = (R_w + j w L) i / tau + j w k_e n / k          (k_e = g_m)

and the largest amplitude is the smallest of ``i_max / |i/tau|`` (the current limits of the
controller, the drive and the thermal peak), ``V_bus / |v/tau|`` (back-EMF and winding) and the
torque the spring has left on either side of the preload. Below the locked-output resonance
``w_r = sqrt(k / (I_m n^2))`` the motor's inertia works with the spring (``1/n - w^2 I_m n/k``
shrinks), so the current bound rises above the static ``g_m n i_max`` towards the resonance; the
Compliant Joint Toolbox's line (the static limit capped by the inertia-only asymptote,
:func:`cjt_line`) misses that rise. A config without motor data leaves the voltage bound out and
says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..build import profile_from_config
from ..config import as_config
from ..params import Config
from .registry import Study, StudyResult, Table
from .torque_bandwidth import preload_grid

__all__ = ["STUDY", "FeasibleAmplitude", "cjt_line", "current_per_torque", "feasible_amplitude",
           "given_sections"]  # fmt: skip

N_PRELOADS = 4
N_FREQS = 200


def given_sections(config: Config) -> set[str]:
    """Sections the config file (and its ``--set`` overrides) gives explicitly."""
    import tomllib

    out = {item.partition("=")[0].split(".")[0].strip() for item in config.overrides}
    if config.file:
        try:
            with open(config.file, "rb") as fh:
                out |= set(tomllib.load(fh))
        except OSError:
            pass
    return out


def current_per_torque(w, k, config: Config) -> np.ndarray:
    """``i/tau`` [A/Nm] of a sinusoidal spring torque at ``w`` [rad/s], stiffness ``k``
    [Nm/rad], output fixed (complex)."""
    a = config.actuator
    w = np.asarray(w, dtype=float)
    return (1.0 / a.n + a.n * (1j * w * a.R_m - w**2 * a.I_m) / k) / a.g_m


def voltage_per_torque(w, k, config: Config) -> np.ndarray:
    """``v/tau`` [V/Nm] (winding resistance and inductance, back-EMF ``k_e = g_m``)."""
    a, m = config.actuator, config.motor
    w = np.asarray(w, dtype=float)
    return (m.R_w + 1j * w * m.L) * current_per_torque(w, k, config) + 1j * w * a.g_m * a.n / k


def cjt_line(w, k, i_max: float, config: Config) -> np.ndarray:
    """The Compliant Joint Toolbox-style feasibility line: the static torque ``g_m n i_max``
    capped by the inertia-only asymptote ``g_m i_max k / (n I_m w^2)`` [Nm]."""
    a = config.actuator
    w = np.asarray(w, dtype=float)
    with np.errstate(divide="ignore"):
        inertia = a.g_m * i_max * k / (a.n * a.I_m * w**2)
    return np.minimum(a.g_m * a.n * i_max, inertia)


@dataclass(frozen=True)
class FeasibleAmplitude(StudyResult):
    """The bounds per preload and frequency [Nm], shape (n_preloads, n_freqs)."""

    preloads_Nm: np.ndarray
    stiffness_Nm_per_rad: np.ndarray
    freqs_hz: np.ndarray
    resonance_hz: np.ndarray
    """Locked-output resonance ``sqrt(k/(I_m n^2))/(2 pi)`` per preload [Hz]."""
    current_bound: np.ndarray | None
    voltage_bound: np.ndarray | None
    range_bound: np.ndarray
    """Torque left in the spring's range, per preload [Nm] (shape (n_preloads,))."""
    feasible: np.ndarray
    cjt: np.ndarray | None
    i_max_A: float
    left: dict[str, str]
    config: Config = field(repr=False)

    def left_out(self) -> dict[str, str]:
        return dict(self.left)

    def _at(self, f_hz: float) -> np.ndarray:
        return np.array([np.interp(np.log(f_hz), np.log(self.freqs_hz), row)
                         for row in self.feasible])  # fmt: skip

    def headline(self) -> str:
        f = [1.0, 10.0]
        vals = "; ".join(
            f"at {fh:g} Hz {self._at(fh).min():.3g} to {self._at(fh).max():.3g} Nm" for fh in f
        )
        extra = f" (left out: {', '.join(self.left)})" if self.left else ""
        return (
            f"feasible torque amplitude {vals} over preloads {self.preloads_Nm[0]:.3g} to "
            f"{self.preloads_Nm[-1]:.3g} Nm; locked-output resonance "
            f"{self.resonance_hz.min():.3g} to {self.resonance_hz.max():.3g} Hz{extra}"
        )

    def tables(self) -> list[Table]:
        marks = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0]
        headers = ("preload [Nm]", "k [Nm/rad]", "resonance [Hz]",
                   *(f"A at {m:g} Hz [Nm]" for m in marks))  # fmt: skip
        cols = np.stack([self._at(m) for m in marks], axis=1)
        rows = tuple((float(t), float(k), float(r), *(float(v) for v in c)) for t, k, r, c in
                     zip(self.preloads_Nm, self.stiffness_Nm_per_rad, self.resonance_hz, cols,
                         strict=True))  # fmt: skip
        cond = (
            f"output fixed, small-signal stiffness at the preload, current limit {self.i_max_A:g} A"
            if math.isfinite(self.i_max_A)
            else "no current limit"
        )
        return [Table("feasible_amplitude", f"feasible torque amplitude ({cond})", headers, rows)]

    def figures(self) -> list[Any]:
        from ..plotting.datasheet import plot_feasible

        return [plot_feasible(self)]

    def summary(self) -> dict[str, Any]:
        def rows(a):
            return None if a is None else [[float(v) for v in r] for r in a]

        return {"preloads_Nm": self.preloads_Nm.tolist(),
                "stiffness_Nm_per_rad": self.stiffness_Nm_per_rad.tolist(),
                "freqs_hz": self.freqs_hz.tolist(), "resonance_hz": self.resonance_hz.tolist(),
                "feasible_Nm": rows(self.feasible), "current_bound_Nm": rows(self.current_bound),
                "voltage_bound_Nm": rows(self.voltage_bound),
                "range_bound_Nm": self.range_bound.tolist(), "i_max_A": _num(self.i_max_A),
                "left_out": self.left, "headline": self.headline()}  # fmt: skip


def _num(v: float) -> float | None:
    return v if math.isfinite(v) else None


def feasible_amplitude(
    config: Config | str, *, preloads_Nm=None, freqs_hz=None
) -> FeasibleAmplitude:
    """The feasible torque amplitude per preload and frequency (see the module docstring)."""
    config = as_config(config)
    profile = profile_from_config(config)
    lo, hi = profile.tau_min, profile.tau_max
    pre = preload_grid(profile, N_PRELOADS) if preloads_Nm is None else preloads_Nm
    pre = np.asarray(pre, dtype=float).ravel()
    f = np.geomspace(0.1, 200.0, N_FREQS) if freqs_hz is None else np.asarray(freqs_hz, float)
    w = 2 * np.pi * f
    k = np.asarray(profile.k_of_tau(pre), dtype=float)
    a = config.actuator
    res = np.sqrt(k / (a.I_m * a.n**2)) / (2 * np.pi)
    given = given_sections(config)
    i_max = min(config.controller.current_limit_A, config.drive.current_limit_A)
    left: dict[str, str] = {}
    if "thermal" in given and math.isfinite(config.thermal.peak_current_A):
        i_max = min(i_max, config.thermal.peak_current_A)
    rng = np.minimum(hi - pre, pre - lo)
    bounds = [np.broadcast_to(rng[:, None], (pre.size, f.size))]
    cur = cjt = None
    if math.isfinite(i_max):
        cur = i_max / np.abs(current_per_torque(w[None, :], k[:, None], config))
        cjt = cjt_line(w[None, :], k[:, None], i_max, config)
        bounds.append(cur)
    else:
        left["current bound"] = "no current limit in [controller] or [drive]"
    volt = None
    if "motor" in given:
        volt = config.motor.V_bus / np.abs(voltage_per_torque(w[None, :], k[:, None], config))
        bounds.append(volt)
    else:
        left["voltage bound"] = ("no [motor] section (R_w, L, V_bus): the defaults are example "
                                 "values, not this motor's")  # fmt: skip
    feasible = np.minimum.reduce([np.asarray(b, dtype=float) for b in bounds])
    return FeasibleAmplitude(pre, k, f, res, cur, volt, rng, feasible, cjt, float(i_max), left,
                             config)  # fmt: skip


STUDY = Study(
    "feasible", "Feasible torque amplitude vs frequency",
    lambda config, progress=True: feasible_amplitude(config),
    "Largest sinusoidal spring torque per preload and frequency, output fixed: the smallest of "
    "the current-limit, voltage/back-EMF and spring-range bounds, valid on both sides of the "
    "locked-output resonance.",
)  # fmt: skip
