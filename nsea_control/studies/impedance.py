"""Output impedance and passivity per preload (SPEC section 8).

Transparency as an impedance: with ``tau_ref`` held at the preload, the output is moved with
velocity ``q'`` and the loop (linearised at the preload) answers with a spring torque. The
impedance is ``Z(jw) = -tau(jw) / q'(jw)`` [Nm s/rad], ``-tau`` being the torque the load must
apply to the actuator's output, so that the power the load puts in is ``Re Z |q'|^2 / 2``: the
actuator is passive at ``w`` when ``Re Z(jw) >= 0``. A lossless spring alone has ``Z = k/(j w)``
(``Re Z = 0``); the band where ``Re Z < 0`` is where the loop feeds energy to the load. Computed
for the continuous loop and for the sampled loop (zero-order hold at ``[controller] rate_hz``,
the sensors' reading delay), up to the Nyquist frequency.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from ..analysis.loop import closed_loop, frequency_response, sampled_closed_loop
from ..build import actuator_model, plant_profile, profile_from_config, scheduled_controller
from ..config import as_config
from ..model import ImposedMotion
from ..params import Config
from .registry import Study, StudyResult, Table
from .torque_bandwidth import preload_grid

__all__ = ["STUDY", "OutputImpedance", "active_bands", "output_impedance"]

N_PRELOADS = 4
N_FREQS = 300


def active_bands(freqs_hz: np.ndarray, re_z: np.ndarray) -> list[tuple[float, float]]:
    """Contiguous frequency bands [Hz] of the grid where ``re_z < 0`` (first, last grid point)."""
    neg = np.asarray(re_z) < 0
    out, start = [], None
    for j, n in enumerate(neg):
        if n and start is None:
            start = j
        if start is not None and (not n or j == neg.size - 1):
            end = j if n else j - 1
            out.append((float(freqs_hz[start]), float(freqs_hz[end])))
            start = None
    return out


@dataclass(frozen=True)
class OutputImpedance(StudyResult):
    """``Z(jw)`` per preload, continuous and sampled."""

    preloads_Nm: np.ndarray
    freqs_hz: np.ndarray
    Z_continuous: np.ndarray
    """Shape (n_preloads, n_freqs), complex [Nm s/rad]."""
    Z_sampled: np.ndarray
    """Same, the sampled loop (NaN above Nyquist)."""
    rate_hz: float
    config: Config = field(repr=False)

    def bands(self, which: str = "continuous") -> list[list[tuple[float, float]]]:
        """Per preload: the bands [Hz] where ``Re Z < 0``."""
        Z = self.Z_continuous if which == "continuous" else self.Z_sampled
        return [active_bands(self.freqs_hz[np.isfinite(z)], z[np.isfinite(z)].real) for z in Z]

    @staticmethod
    def _text(bands) -> str:
        return ", ".join(f"{a:.3g}-{b:.3g} Hz" for a, b in bands) or "passive on the grid"

    def headline(self) -> str:
        nc = sum(bool(b) for b in self.bands("continuous"))
        ns = sum(bool(b) for b in self.bands("sampled"))
        worst = self.bands("sampled")[int(np.argmax([len(b) for b in self.bands("sampled")]))]
        return (
            f"output impedance at constant tau_ref: Re Z < 0 (not passive) at {nc} of "
            f"{self.preloads_Nm.size} preloads continuous, {ns} sampled at "
            f"{self.rate_hz:g} Hz (e.g. {self._text(worst)})"
        )

    def tables(self) -> list[Table]:
        rows = tuple(
            (float(t), self._text(bc), self._text(bs),
             float(np.abs(self.Z_continuous[i][np.argmin(np.abs(self.freqs_hz - 1.0))])))
            for i, (t, bc, bs) in enumerate(zip(self.preloads_Nm, self.bands("continuous"),
                                                self.bands("sampled"), strict=True))
        )  # fmt: skip
        return [Table("impedance", "passivity of the output impedance Z = -tau/q' at constant "
                      f"tau_ref (sampled: {self.rate_hz:g} Hz, ZOH)",
                      ("preload [Nm]", "Re Z < 0, continuous", "Re Z < 0, sampled",
                       "|Z| at 1 Hz [Nm s/rad]"), rows)]  # fmt: skip

    def figures(self) -> list[Any]:
        from ..plotting.datasheet import plot_impedance

        return [plot_impedance(self)]

    def summary(self) -> dict[str, Any]:
        def cx(Z):
            return {"re": [[float(v) for v in r.real] for r in Z],
                    "im": [[float(v) for v in r.imag] for r in Z]}  # fmt: skip

        return {"preloads_Nm": self.preloads_Nm.tolist(), "freqs_hz": self.freqs_hz.tolist(),
                "rate_hz": self.rate_hz, "Z_continuous": cx(self.Z_continuous),
                "Z_sampled": cx(np.nan_to_num(self.Z_sampled, nan=0.0)),
                "active_bands_continuous_hz": self.bands("continuous"),
                "active_bands_sampled_hz": self.bands("sampled"),
                "headline": self.headline()}  # fmt: skip


def output_impedance(config: Config | str, *, preloads_Nm=None, freqs_hz=None) -> OutputImpedance:
    """``Z(jw) = -tau/q'`` of the gain-scheduled loop per preload (see the module docstring)."""
    config = as_config(config)
    profile = profile_from_config(config)
    pre = preload_grid(profile, N_PRELOADS) if preloads_Nm is None else preloads_Nm
    pre = np.asarray(pre, dtype=float).ravel()
    rate = config.controller.rate_hz
    f = (np.geomspace(0.1, 0.999 * rate / 2, N_FREQS) if freqs_hz is None
         else np.asarray(freqs_hz, dtype=float))  # fmt: skip
    w = 2 * np.pi * f
    model = actuator_model(config, spring=plant_profile(config, profile)).replace(
        output=ImposedMotion()
    )
    gs = scheduled_controller(config, profile=profile, sampled=False)
    gs_s = gs.sampled_at(rate, config.controller.derivative_filter_hz)
    Zc = np.empty((pre.size, f.size), dtype=complex)
    Zs = np.full((pre.size, f.size), np.nan, dtype=complex)
    nyq = f < rate / 2
    for i, t0 in enumerate(pre):
        Zc[i] = -frequency_response(closed_loop(model, gs, float(t0), inputs=("q_dot",)), w)
        sys = sampled_closed_loop(model, gs_s, float(t0), inputs=("q_dot",))
        Zs[i, nyq] = -ct.frequency_response(sys, w[nyq]).complex.ravel()
    return OutputImpedance(pre, f, Zc, Zs, rate, config)


STUDY = Study(
    "impedance", "Output impedance and passivity",
    lambda config, progress=True: output_impedance(config),
    "Z(jw) = -tau/q' of the loop linearised at each preload with tau_ref constant, continuous "
    "and sampled (ZOH, the sensors' delay); the band where Re Z < 0 is where it is not passive.",
)  # fmt: skip
