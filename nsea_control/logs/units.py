"""Units that do not fit: the obvious cases of a log written in ms, Nmm or degrees, told apart
from a good log by plain rules (each stated in :func:`check_units`)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..exceptions import ConfigError
from .filters import median

__all__ = ["MAX_DT_S", "NMM_WITHOUT_CONFIG_NM", "check_units"]

MAX_DT_S = 0.5
"""Largest median sample interval of a log in seconds [s]: a torque loop logged slower than
2 Hz shows nothing; a 1 kHz log written in milliseconds has a median interval of 1."""
NMM_WITHOUT_CONFIG_NM = 500.0
"""Without a config, a torque beyond this [Nm] is taken for one logged in Nmm: the actuators of
this toolbox hold tens of Nm (the paper's +-10 Nm), and a step of 0.5 Nm or more logged in Nmm
goes beyond it."""
_MISMATCH = (200.0, 5000.0)
"""Ratio of the spans of ``tau_Nm`` and ``tau_ref_Nm`` that says one of them is in Nmm."""
_MIN_SPAN_NM = 0.01
"""Smallest span of both torques for that ratio to mean anything [Nm] (a constant reference
with a little dither under a transparency test spans less)."""


def _largest(values: np.ndarray) -> int:
    return int(np.argmax(np.abs(values)))


def check_units(
    t: np.ndarray,
    tau_ref: np.ndarray,
    tau: np.ndarray,
    alpha: np.ndarray | None = None,
    *,
    torque_limit_Nm: float | None = None,
    line_of: Callable[[int], int] = lambda row: row + 2,
    source: str = "",
) -> None:
    """Refuse a log whose numbers do not fit the units of its header.

    Rules, in this order:

    - time: a median sample interval above :data:`MAX_DT_S` looks like milliseconds (when it
      fits once divided by 1000; else it is too long in any unit);
    - torque: with ``torque_limit_Nm`` (the actuator's torque range, from the config), a
      ``tau_ref_Nm`` or ``tau_Nm`` beyond twice that range is impossible: Nmm when it fits the
      range once divided by 1000, else out of range; without it, beyond
      :data:`NMM_WITHOUT_CONFIG_NM` looks like Nmm (or, beyond 1000 times that, like no
      torque at all); ``tau_Nm`` spanning 200-5000 times
      ``tau_ref_Nm`` (or the reverse; both spanning at least 0.01) says one of the two is in
      Nmm;
    - deflection: ``|alpha_rad| > pi`` looks like degrees (up to 180).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], increasing.
    tau_ref, tau : ndarray, shape (n,)
        Reference and measured torque [Nm].
    alpha : ndarray, shape (n,), optional
        Deflection [rad].
    torque_limit_Nm : float, optional
        Largest torque the actuator holds [Nm].
    line_of : callable
        File line of a sample (default: the sample after a one-line header).
    source : str
        The file, for the error.

    Raises
    ------
    ConfigError
        Naming the column (and the line of the offending value) and the conversion to make.
    """
    src = source
    dt = float(median(np.diff(t)))
    if dt > MAX_DT_S:
        problem = (f"median sample interval {dt:g} s: looks like milliseconds, convert to "
                   "seconds (t_s = t_ms / 1000)" if dt / 1000.0 <= MAX_DT_S else
                   f"median sample interval {dt:g} s is too long in any unit of time")  # fmt: skip
        raise ConfigError("t_s", problem, f"median interval <= {MAX_DT_S:g} s", src)
    for name, values in (("tau_ref_Nm", tau_ref), ("tau_Nm", tau)):
        j = _largest(values)
        v = float(values[j])
        where = f"{name} (line {line_of(j)})"
        if torque_limit_Nm is not None and math.isfinite(torque_limit_Nm):
            limit = 2.0 * torque_limit_Nm
            if abs(v) > limit:
                nmm = abs(v) / 1000.0 <= limit
                problem = (f"{v:g} Nm: looks like Nmm, convert to Nm (divide by 1000)" if nmm else
                           f"{v:g} Nm is beyond the actuator's torque range")  # fmt: skip
                raise ConfigError(where, problem, f"|torque| <= 2 x the config's profile range "
                                  f"{torque_limit_Nm:.4g} Nm", src)  # fmt: skip
        elif abs(v) > NMM_WITHOUT_CONFIG_NM:
            problem = (f"{v:g} Nm: looks like Nmm, convert to Nm (divide by 1000)"
                       if abs(v) / 1000.0 <= NMM_WITHOUT_CONFIG_NM else
                       f"{v:g} Nm is beyond any actuator's torque, in Nm or Nmm")  # fmt: skip
            raise ConfigError(where, problem, f"|torque| <= {NMM_WITHOUT_CONFIG_NM:g} Nm (give "
                              "--config for the actuator's own range)", src)  # fmt: skip
    span_ref = float(np.ptp(tau_ref))
    span_tau = float(np.ptp(tau))
    if min(span_ref, span_tau) >= _MIN_SPAN_NM:
        ratio = span_tau / span_ref
        lo, hi = _MISMATCH
        for name, r in (("tau_Nm", ratio), ("tau_ref_Nm", 1.0 / ratio)):
            if lo <= r <= hi:
                other = "tau_ref_Nm" if name == "tau_Nm" else "tau_Nm"
                raise ConfigError(name, f"spans {r:.4g} times {other} ({max(span_tau, span_ref):g}"
                                  f" vs {min(span_tau, span_ref):g}): looks like Nmm, convert to "
                                  "Nm (divide by 1000)", "both torques in Nm", src)  # fmt: skip
    if alpha is not None:
        j = _largest(alpha)
        if abs(alpha[j]) > math.pi:
            hint = ("looks like degrees, convert to radians" if abs(alpha[j]) <= 180.0 else
                    "a deflection in neither radians nor degrees")  # fmt: skip
            raise ConfigError(f"alpha_rad (line {line_of(j)})", f"deflection "
                              f"{alpha[j]:g} rad is beyond +-pi: {hint}", "|alpha_rad| <= pi",
                              src)  # fmt: skip
