"""Torque-bandwidth map: the -3 dB bandwidth over preload x amplitude (SPEC section 8).

For each preload ``tau0`` and amplitude ``A`` the non-linear loop of the config (its gain-
scheduled controller, every limit the config has: current limits, the drive, sensors) tracks
``tau0 + A sin(2 pi f t)`` with the output fixed, at the frequencies of
``[experiments.tracking]``; the bandwidth is the first frequency where the fundamental of
``tau/tau_ref`` falls 3 dB below its lowest-frequency value. Beside it, the small-signal value
of the loop linearised at the preload. A cell whose ``tau0 +- A`` the spring cannot carry is not
run and says so; a run that diverged, left the spring's range or never fell 3 dB on the grid is
marked with its reason, never given a number.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..analysis.loop import bandwidth_rad_s
from ..build import profile_from_config
from ..config import as_config
from ..experiments import comparison_plants, linearised_closed_loop, sine_tracking
from ..metrics import bandwidth
from ..params import Config
from .registry import Study, StudyResult, Table

__all__ = ["STUDY", "TorqueBandwidthMap", "torque_bandwidth_map"]

N_PRELOADS = 10
N_AMPLITUDES = 6
RANGE_MARGIN = 0.02
"""Fraction of the torque range kept clear of its ends by ``tau0 +- A``."""
UNREACHABLE = "preload +- amplitude beyond the spring's torque range"


def preload_grid(profile, n: int) -> np.ndarray:
    """``n`` preloads evenly over the profile's torque range, its ends excluded [Nm]."""
    return np.linspace(profile.tau_min, profile.tau_max, n + 2)[1:-1]


def default_grid(config: Config, n_preloads: int = N_PRELOADS,
                 n_amplitudes: int = N_AMPLITUDES) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Preloads over the profile's torque range (ends excluded) and amplitudes from 2 % to 50 %
    of its half-span, geometric [Nm]."""
    p = profile_from_config(config)
    lo, hi = p.tau_min, p.tau_max
    preloads = preload_grid(p, n_preloads)
    amplitudes = np.geomspace(0.02, 0.5, n_amplitudes) * 0.5 * (hi - lo)
    return preloads, amplitudes


MIN_FREQ_HZ = 1.0


def default_freqs(config: Config) -> np.ndarray:
    """``[experiments.tracking] n_freqs`` frequencies up to its ``f_max_hz``, from its
    ``f_min_hz`` or :data:`MIN_FREQ_HZ` whichever is higher [Hz] (the runs below 1 Hz cost the
    most and a torque loop's gain is flat there)."""
    tp = config.tracking
    return np.geomspace(max(tp.f_min_hz, MIN_FREQ_HZ), tp.f_max_hz, tp.n_freqs)


@dataclass(frozen=True)
class TorqueBandwidthMap(StudyResult):
    """The map and its conditions."""

    preloads_Nm: np.ndarray
    amplitudes_Nm: np.ndarray
    freqs_hz: np.ndarray
    bandwidth_hz: np.ndarray
    """-3 dB bandwidth [Hz], shape (n_preloads, n_amplitudes); NaN where ``reason`` says why."""
    reason: np.ndarray
    """Per cell: ``""`` (a bandwidth), or why there is none; dtype object."""
    linearised_hz: np.ndarray
    """Small-signal bandwidth at each preload [Hz], shape (n_preloads,)."""
    conditions: str
    saturated: np.ndarray
    """Per cell: the current limit acted during the run (the bandwidth is the limited loop's)."""
    config: Config = field(repr=False)

    def headline(self) -> str:
        ok = np.isfinite(self.bandwidth_hz)
        if not ok.any():
            return f"torque bandwidth: no cell of the map has one ({self.conditions})"
        b = np.where(ok, self.bandwidth_hz, np.nan)
        i, j = np.unravel_index(np.nanargmin(b), ok.shape)
        k, m = np.unravel_index(np.nanargmax(b), ok.shape)
        pre, amp = self.preloads_Nm, self.amplitudes_Nm
        return (
            f"torque bandwidth {b[i, j]:.3g} to {b[k, m]:.3g} Hz (lowest at {pre[i]:.3g} Nm "
            f"+- {amp[j]:.3g} Nm, highest at {pre[k]:.3g} +- {amp[m]:.3g} Nm); "
            f"{int((~ok).sum())} of {ok.size} cells without one; {self.conditions}"
        )

    def tables(self) -> list[Table]:
        headers = ("preload [Nm]", "small-signal [Hz]",
                   *(f"A = {a:.3g} Nm [Hz]" for a in self.amplitudes_Nm))  # fmt: skip
        rows = []
        for i, t0 in enumerate(self.preloads_Nm):
            pairs = zip(self.bandwidth_hz[i], self.reason[i], strict=True)
            cells = [float(b) if np.isfinite(b) else (r or "-") for b, r in pairs]
            rows.append((float(t0), _num(self.linearised_hz[i]), *cells))
        return [Table("torque_bandwidth", f"-3 dB torque bandwidth ({self.conditions})", headers,
                      tuple(rows))]  # fmt: skip

    def figures(self) -> list[Any]:
        from ..plotting.datasheet import plot_bandwidth_lines, plot_bandwidth_map

        return [plot_bandwidth_map(self), plot_bandwidth_lines(self)]

    def summary(self) -> dict[str, Any]:
        return {
            "preloads_Nm": self.preloads_Nm.tolist(), "amplitudes_Nm": self.amplitudes_Nm.tolist(),
            "freqs_hz": self.freqs_hz.tolist(),
            "bandwidth_hz": [[_num(b) for b in row] for row in self.bandwidth_hz],
            "reason": [list(r) for r in self.reason],
            "current_limited": self.saturated.tolist(),
            "linearised_bandwidth_hz": [_num(b) for b in self.linearised_hz],
            "conditions": self.conditions, "headline": self.headline(),
        }  # fmt: skip


def _num(v) -> float | None:
    v = float(v)
    return v if np.isfinite(v) else None


def _conditions(config: Config) -> str:
    c = config.controller
    limit = min(c.current_limit_A, config.drive.current_limit_A)
    rate = f"sampled at {c.rate_hz:g} Hz" if c.sampled else "continuous"
    lim = f"current limit {limit:g} A" if np.isfinite(limit) else "no current limit"
    parts = ["output fixed", "non-linear loop", f"controller {rate}", lim]
    if config.drive.on:
        d = config.drive
        parts.append(f"current loop at {d.rate_hz:g} Hz, V_bus {config.motor.V_bus:g} V")
    return ", ".join(parts)


FREQ_GROUP_RATIO = 1.5
"""Largest ratio of frequencies run in one batch: with a sampled controller or a current loop
every scenario of a batch runs as long as its slowest one, so the map is run in bands."""


def _tracking_gain(config, plant, levels, amps, freqs, progress):
    """``|tau/tau_ref|``, flags and saturation per (level, frequency), the frequencies run in
    bands of :data:`FREQ_GROUP_RATIO` (each band one batch)."""
    n_groups = 1
    if config.drive.on or config.controller.sampled:  # a batch runs as long as its slowest
        n_groups = max(1, int(np.ceil(np.log(freqs[-1] / freqs[0]) / np.log(FREQ_GROUP_RATIO))))
    edges = np.geomspace(freqs[0], freqs[-1] * (1 + 1e-9), n_groups + 1)
    band = np.clip(np.searchsorted(edges, freqs, side="right") - 1, 0, n_groups - 1)
    gain = np.empty((levels.size, freqs.size))
    flags = np.zeros(gain.shape, dtype=bool)
    sat = np.zeros(gain.shape, dtype=bool)
    for g in np.unique(band):
        sel = band == g
        sim, response = sine_tracking(config, [plant], levels, amps, freqs[sel], progress=progress)
        shape = (levels.size, int(sel.sum()))
        gain[:, sel] = np.abs(response[0])
        flags[:, sel] = (sim.hit_range_limit | sim.nonfinite).reshape(shape)
        sat[:, sel] = sim.saturated.reshape(shape)
    return gain, flags, sat


def torque_bandwidth_map(
    config: Config | str,
    *,
    preloads_Nm=None,
    amplitudes_Nm=None,
    freqs_hz=None,
    progress: bool = True,
) -> TorqueBandwidthMap:
    """The -3 dB torque bandwidth over preload x amplitude (see the module docstring).

    Parameters
    ----------
    config : Config
    preloads_Nm, amplitudes_Nm : array_like, optional
        Default :func:`default_grid` (10 x 6).
    freqs_hz : array_like, optional
        Default :func:`default_freqs`.
    progress : bool

    Returns
    -------
    TorqueBandwidthMap
    """
    config = as_config(config)
    pre0, amp0 = default_grid(config)
    preloads = np.asarray(pre0 if preloads_Nm is None else preloads_Nm, dtype=float).ravel()
    amps = np.asarray(amp0 if amplitudes_Nm is None else amplitudes_Nm, dtype=float).ravel()
    freqs = np.asarray(default_freqs(config) if freqs_hz is None else freqs_hz, dtype=float)
    profile = profile_from_config(config)
    plant = comparison_plants(config, profile)[0]
    lo, hi = profile.tau_min, profile.tau_max
    margin = RANGE_MARGIN * (hi - lo)
    P, A = np.meshgrid(preloads, amps, indexing="ij")
    reach = (P - A >= lo + margin) & (P + A <= hi - margin)
    bw = np.full(P.shape, np.nan)
    reason = np.full(P.shape, "", dtype=object)
    reason[~reach] = UNREACHABLE
    saturated = np.zeros(P.shape, dtype=bool)
    if reach.any():
        gain, flags, sat = _tracking_gain(config, plant, P[reach], A[reach], freqs, progress)
        flagged = flags.any(axis=-1)
        saturated[reach] = sat.any(axis=-1)
        b = np.asarray(bandwidth(freqs, gain), dtype=float)
        why = np.where(
            flagged,
            "diverged or left the spring's range",
            np.where(np.isnan(b), f"above {freqs[-1]:g} Hz (the grid's end)", ""),
        )
        b = np.where(flagged, np.nan, b)
        bw[reach], reason[reach] = b, why
    lin = np.array([bandwidth_rad_s(linearised_closed_loop(config, plant, float(t0)))
                    / (2 * np.pi) for t0 in preloads])  # fmt: skip
    return TorqueBandwidthMap(preloads, amps, freqs, bw, reason, lin, _conditions(config),
                              saturated, config)  # fmt: skip


STUDY = Study(
    "torque_bandwidth", "Torque bandwidth over preload and amplitude",
    lambda config, progress=True: torque_bandwidth_map(config, progress=progress),
    "-3 dB bandwidth of the non-linear loop (every limit of the config on, output fixed) over "
    "preload x amplitude, beside the small-signal value of the loop linearised at the preload.",
)  # fmt: skip
