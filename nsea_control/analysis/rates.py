"""The physical side: how fast the actuator can change its own stiffness.

Along any motion ``k_dot = (dk/dalpha) alpha_dot`` with ``alpha_dot = omega/n - q_dot``, so

    ``|k_dot| <= |dk/dalpha|(k) * (omega_max/n + q_dot_max)``

where ``|dk/dalpha|(k)`` is the largest slope of the profile's stiffness at the deflections
where it equals ``k``. Its maximum over ``[k_min, k_max]`` times the deflection-rate bound is the
fastest stiffness change ``nu_max`` [Nm/(rad s)] to compare with SPEC's ``nu*``; the whole
function gives the actuator's own rate shape (:meth:`PhysicalRate.shape`), whose certified scale
is a deflection rate [rad/s].

``dk/dalpha`` is the derivative of the profile's ``k`` (``numpy.gradient``, second order) at
``n_alpha`` deflections over the profile's range (``k_peak_margin`` short of contact); between
two samples the slope is taken as the larger of the two, on every stiffness bin the segment
spans.

Speed bounds: the config has no supply voltage yet (issue 9 adds ``V_bus`` and ``k_e = g_m``), so
they are arguments. :data:`EXAMPLE_SUPPLY_V` / ``g_m`` is the default motor speed: an example
value, the no-load speed ``V / k_e`` (``k_e = g_m`` in SI) of the paper's motor on an assumed
24 V supply (457 rad/s, 4370 rpm). It is not read from a datasheet: replace it by the no-load
speed of the motor at hand at its supply voltage. The default output speed is the config's
transparency sweep amplitude, the fastest output motion its studies impose: an example too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..exceptions import ConfigError
from .certificate import RateShape
from .options import EXAMPLE_SUPPLY_V

__all__ = [
    "EXAMPLE_SUPPLY_V",
    "PhysicalRate",
    "default_speed_bounds",
    "physical_rate",
]

_N_BINS = 4096


@dataclass(frozen=True)
class PhysicalRate:
    """The fastest stiffness change the actuator can make over ``[k_min, k_max]``."""

    k_min: float
    """Lower end of the certified stiffness interval [Nm/rad]."""
    k_max: float
    """Upper end [Nm/rad]."""
    max_motor_speed_rad_s: float
    """Motor speed bound [rad/s] (no-load speed)."""
    gear_ratio: float
    """Gear ratio ``n`` [-]."""
    max_output_speed_rad_s: float
    """Output speed bound [rad/s]."""
    max_dk_dalpha: float
    """Largest ``|dk/dalpha|`` where ``k`` lies in the interval [Nm/rad^2]."""
    alpha_at_max: float
    """Deflection where it occurs [rad]."""
    profile_k_max: float
    """Largest stiffness the profile reaches [Nm/rad] (``k_peak_margin`` short of contact)."""
    tau_leaving_range: float | None
    """Smallest ``|tau|`` [Nm] at which ``k`` exceeds ``k_max`` (``None``: never)."""
    sources: dict[str, str]
    """Where each speed bound comes from."""
    bins: np.ndarray = field(repr=False)
    """Largest ``|dk/dalpha|`` per uniform stiffness bin over the interval, shape (4096,)."""

    @property
    def max_deflection_rate(self) -> float:
        """``omega_max/n + q_dot_max`` [rad/s]."""
        return self.max_motor_speed_rad_s / self.gear_ratio + self.max_output_speed_rad_s

    @property
    def nu_max(self) -> float:
        """Fastest stiffness change ``max |dk/dalpha| * max |alpha_dot|`` [Nm/(rad s)]."""
        return self.max_dk_dalpha * self.max_deflection_rate

    def stiffness_slope(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Largest ``|dk/dalpha|`` [Nm/rad^2] at the stiffnesses of each cell ``[lo, hi]``
        (shape (c,)), from the bins the cell overlaps (a range-maximum table)."""
        lo, hi = np.atleast_1d(lo).astype(float), np.atleast_1d(hi).astype(float)
        width = (self.k_max - self.k_min) / self.bins.size
        i0 = np.clip(np.floor((lo - self.k_min) / width).astype(int), 0, self.bins.size - 1)
        i1 = np.clip(np.ceil((hi - self.k_min) / width).astype(int) - 1, i0, self.bins.size - 1)
        return _range_max(self.bins, i0, i1)

    def shape(self) -> RateShape:
        """The actuator's own rate bound ``|k_dot| <= s |dk/dalpha|(k)``, ``s`` in rad/s."""
        return RateShape("deflection rate", "rad/s", self.stiffness_slope)

    def to_dict(self) -> dict[str, Any]:
        """Scalars with the derived ``max_deflection_rate_rad_s`` and ``nu_max``."""
        return {
            "k_min": self.k_min,
            "k_max": self.k_max,
            "max_motor_speed_rad_s": self.max_motor_speed_rad_s,
            "gear_ratio": self.gear_ratio,
            "max_output_speed_rad_s": self.max_output_speed_rad_s,
            "max_deflection_rate_rad_s": self.max_deflection_rate,
            "max_dk_dalpha_Nm_per_rad2": self.max_dk_dalpha,
            "alpha_at_max_rad": self.alpha_at_max,
            "nu_max_Nm_per_rad_s": self.nu_max,
            "profile_k_max": self.profile_k_max,
            "tau_leaving_range_Nm": self.tau_leaving_range,
            "sources": dict(self.sources),
        }


def _range_max(values: np.ndarray, i0: np.ndarray, i1: np.ndarray) -> np.ndarray:
    """``max(values[i0:i1 + 1])`` per query (sparse table, O(log n) levels)."""
    levels = [values]
    while 2 ** len(levels) <= values.size:
        prev, step = levels[-1], 2 ** (len(levels) - 1)
        levels.append(np.maximum(prev[:-step], prev[step:]))
    span = i1 - i0 + 1
    j = np.floor(np.log2(span)).astype(int)
    out = np.empty(i0.size)
    for level in np.unique(j):
        sel = j == level
        tab = levels[level]
        out[sel] = np.maximum(tab[i0[sel]], tab[i1[sel] - 2**level + 1])
    return out


def _binned_slopes(k, dk, k_min, k_max) -> np.ndarray:
    """Largest ``|dk|`` of every sample segment on each stiffness bin it spans."""
    width = (k_max - k_min) / _N_BINS
    lo, hi = np.minimum(k[:-1], k[1:]), np.maximum(k[:-1], k[1:])
    slope = np.maximum(np.abs(dk[:-1]), np.abs(dk[1:]))
    keep = (hi >= k_min) & (lo <= k_max)
    b0 = np.clip(np.floor((lo[keep] - k_min) / width).astype(int), 0, _N_BINS - 1)
    b1 = np.clip(np.floor((hi[keep] - k_min) / width).astype(int), 0, _N_BINS - 1)
    counts = b1 - b0 + 1
    idx = np.repeat(b0, counts) + (
        np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    )
    bins = np.zeros(_N_BINS)
    np.maximum.at(bins, idx, np.repeat(slope[keep], counts))
    return bins


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value >= 0):
        raise ConfigError(name, f"{value!r} must be finite and >= 0", "value >= 0", "argument")
    return value


def physical_rate(
    profile,
    k_min: float,
    k_max: float,
    *,
    max_motor_speed_rad_s: float,
    gear_ratio: float,
    max_output_speed_rad_s: float,
    n_alpha: int = 20_001,
    sources: dict[str, str] | None = None,
) -> PhysicalRate:
    """The fastest stiffness change of an actuator over ``[k_min, k_max]``.

    Parameters
    ----------
    profile : Profile
        Element profile ``tau(alpha)``, ``k(alpha)``.
    k_min, k_max : float
        Stiffness interval [Nm/rad].
    max_motor_speed_rad_s : float
        Motor speed bound [rad/s], >= 0.
    gear_ratio : float
        ``n`` [-], > 0.
    max_output_speed_rad_s : float
        Output speed bound [rad/s], >= 0 (0: output fixed).
    n_alpha : int
        Deflection samples of the profile.
    sources : dict, optional
        Provenance of the two speed bounds (for reports).

    Returns
    -------
    PhysicalRate

    Examples
    --------
    >>> from nsea_control import SinhProfile
    >>> p = SinhProfile(30.0, 0.0413, np.radians(10))
    >>> r = physical_rate(p, 30.0, 300.0, max_motor_speed_rad_s=430.0, gear_ratio=43.0,
    ...                   max_output_speed_rad_s=0.0)
    >>> round(r.max_deflection_rate, 3), round(r.max_dk_dalpha / (300**2 - 30**2) ** 0.5 * 0.0413, 4)
    (10.0, 1.0)
    """  # noqa: E501
    omega, q_dot = (_positive("max_motor_speed_rad_s", max_motor_speed_rad_s),
                    _positive("max_output_speed_rad_s", max_output_speed_rad_s))  # fmt: skip
    if not gear_ratio > 0:
        raise ConfigError("gear_ratio", f"{gear_ratio!r} must be positive", "n > 0", "argument")
    margin = profile.k_peak_margin
    alpha = np.linspace(profile.alpha_min + margin, profile.alpha_max - margin, int(n_alpha))
    k = profile.k(alpha)
    dk = np.gradient(k, alpha, edge_order=2)
    inside = (k >= k_min) & (k <= k_max)
    j = int(np.argmax(np.where(inside, np.abs(dk), -np.inf))) if inside.any() else 0
    above = np.abs(profile.tau(alpha[k > k_max])) if np.any(k > k_max) else None
    bins = _binned_slopes(k, dk, k_min, k_max)
    return PhysicalRate(
        k_min=float(k_min), k_max=float(k_max), max_motor_speed_rad_s=omega,
        gear_ratio=float(gear_ratio), max_output_speed_rad_s=q_dot,
        max_dk_dalpha=float(bins.max()),
        alpha_at_max=float(alpha[j]), profile_k_max=float(k.max()),
        tau_leaving_range=None if above is None else float(above.min()),
        sources=dict(sources or {}), bins=bins,
    )  # fmt: skip


def default_speed_bounds(config) -> tuple[float, float, dict[str, str]]:
    """Example speed bounds of a config: ``(motor [rad/s], output [rad/s], sources)``."""
    g_m = config.actuator.g_m
    motor = EXAMPLE_SUPPLY_V / g_m
    output = float(config.transparency.velocity_amplitude_rad_s)
    sources = {
        "max_motor_speed_rad_s": f"example value: {EXAMPLE_SUPPLY_V:g} V / g_m = {motor:.4g} "
        "rad/s, the no-load speed of a 24 V supply on this torque constant (the config has no "
        "V_bus yet)",
        "max_output_speed_rad_s": f"example value: {output:g} rad/s, the transparency sweep "
        "amplitude of the config (the fastest output motion its studies impose)",
    }
    return motor, output, sources
