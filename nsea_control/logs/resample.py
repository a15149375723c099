"""A log on a uniform time grid: irregular sample times and a few missing rows are interpolated
onto the median interval, and the result says what was done."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import ConfigError
from .filters import median
from .read import MeasuredLog

__all__ = ["MAX_GAP_SAMPLES", "Resampling", "UniformLog", "resample_log"]

MAX_GAP_SAMPLES = 100
"""Longest run of missing samples interpolated over (in median intervals); a longer gap is
refused: interpolation would invent the response."""
_JITTER = 1e-3
"""Relative deviation of an interval from the median that is still a uniform grid (the
rounding of times written with few digits)."""


@dataclass(frozen=True)
class Resampling:
    """What was done to put a log on a uniform grid."""

    resampled: bool
    """The samples were interpolated (``False``: the log was uniform as written)."""
    dt_s: float
    """Interval of the uniform grid: the median interval of the log [s]."""
    n_logged: int
    """Samples in the file."""
    n_uniform: int
    """Samples on the uniform grid."""
    n_gaps: int
    """Intervals longer than 1.5 grid steps (missing rows)."""
    n_missing: int
    """Samples those gaps miss, estimated as ``round(interval / dt) - 1`` each."""
    longest_gap_s: float
    """Longest interval of the log [s]."""
    interval_range_s: tuple[float, float]
    """Shortest and longest interval of the log [s]."""

    @property
    def text(self) -> str:
        """One sentence for the summary and the printed table."""
        ms = 1e3 * self.dt_s
        if not self.resampled:
            return f"uniform {ms:.4g} ms grid as logged ({self.n_logged} samples)"
        lo, hi = (1e3 * v for v in self.interval_range_s)
        gaps = (f"; {self.n_gaps} gaps ({self.n_missing} missing samples, longest "
                f"{1e3 * self.longest_gap_s:.4g} ms)" if self.n_gaps else "")  # fmt: skip
        return (f"resampled by linear interpolation onto a uniform {ms:.4g} ms grid (the median "
                f"interval): {self.n_logged} samples logged at intervals of {lo:.4g} to "
                f"{hi:.4g} ms{gaps}; {self.n_uniform} samples on the grid")  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """Flat record for ``summary.json``."""
        return {
            "resampled": self.resampled,
            "dt_s": self.dt_s,
            "n_logged": self.n_logged,
            "n_uniform": self.n_uniform,
            "n_gaps": self.n_gaps,
            "n_missing": self.n_missing,
            "longest_gap_s": self.longest_gap_s,
            "resampling": self.text,
        }


@dataclass(frozen=True)
class UniformLog:
    """A log on a uniform time grid, SI units."""

    t: np.ndarray
    """Sample times [s], ``t[0] + dt * arange(n)``, shape (n,)."""
    tau_ref: np.ndarray
    """Torque reference [Nm], shape (n,)."""
    tau: np.ndarray
    """Measured spring torque [Nm], shape (n,)."""
    q: np.ndarray | None
    """Output angle [rad], shape (n,), or ``None``."""
    current: np.ndarray | None
    """Motor current [A], shape (n,), or ``None``."""
    alpha: np.ndarray | None
    """Deflection [rad], shape (n,), or ``None``."""
    resampling: Resampling
    """How the grid was made."""
    source: str
    """The file."""

    @property
    def dt(self) -> float:
        """Grid interval [s]."""
        return self.resampling.dt_s

    @property
    def n_samples(self) -> int:
        """Samples on the grid."""
        return int(self.t.size)

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns the log has, required ones first."""
        have = {"q_rad": self.q, "current_A": self.current, "alpha_rad": self.alpha}
        return ("t_s", "tau_ref_Nm", "tau_Nm", *(n for n, v in have.items() if v is not None))


def resample_log(log: MeasuredLog, *, max_gap_samples: int = MAX_GAP_SAMPLES) -> UniformLog:
    """Put a log on a uniform grid of its median interval (linear interpolation if needed).

    Parameters
    ----------
    log : MeasuredLog
    max_gap_samples : int
        Longest gap interpolated over, in grid steps.

    Returns
    -------
    UniformLog

    Raises
    ------
    ConfigError
        Naming the line after a gap longer than ``max_gap_samples`` intervals.

    Examples
    --------
    >>> t = np.array([0.0, 0.001, 0.002, 0.004, 0.005])  # the sample at 3 ms is missing
    >>> log = MeasuredLog(t, t, 2 * t, None, None, None, "log.csv")
    >>> u = resample_log(log)
    >>> u.n_samples, u.resampling.n_missing, round(float(u.tau[3]), 6)
    (6, 1, 0.006)
    """
    t = log.t
    steps = np.diff(t)
    dt = float(median(steps))
    lo, hi = float(steps.min()), float(steps.max())
    if hi > (max_gap_samples + 1) * dt:
        row = int(np.argmax(steps)) + 1
        raise ConfigError(f"line {log.line_of(row)}", f"{hi:g} s without a sample (t_s "
                          f"{t[row - 1]:.9g} to {t[row]:.9g} s, {hi / dt:.4g} intervals of "
                          f"{dt:g} s): too long a gap to interpolate over",
                          f"gaps up to {max_gap_samples} intervals", log.source)  # fmt: skip
    gap = steps > 1.5 * dt
    n_missing = int(np.sum(np.round(steps[gap] / dt) - 1))
    uniform = hi - lo <= 2 * _JITTER * dt
    if uniform:
        grid = t
        columns = [log.tau_ref, log.tau, log.q, log.current, log.alpha]
    else:
        n = int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
        grid = t[0] + dt * np.arange(n)
        columns = [None if v is None else np.interp(grid, t, v)
                   for v in (log.tau_ref, log.tau, log.q, log.current, log.alpha)]  # fmt: skip
    info = Resampling(resampled=not uniform, dt_s=dt, n_logged=log.n_samples,
                      n_uniform=int(grid.size), n_gaps=int(gap.sum()), n_missing=n_missing,
                      longest_gap_s=hi, interval_range_s=(lo, hi))  # fmt: skip
    return UniformLog(grid, *columns, resampling=info, source=log.source)
