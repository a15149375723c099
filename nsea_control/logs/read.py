"""Reading a measured log: ``t_s, tau_ref_Nm, tau_Nm`` (+ ``q_rad``, ``current_A``,
``alpha_rad``), one vectorised pass, every refusal naming the line or the column."""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..csvdata import CsvTable, read_csv_table
from ..exceptions import ConfigError
from .units import check_units

__all__ = ["OPTIONAL_COLUMNS", "REQUIRED_COLUMNS", "MeasuredLog", "read_log"]

REQUIRED_COLUMNS = ("t_s", "tau_ref_Nm", "tau_Nm")
"""Columns every log has: time [s], torque reference [Nm], measured spring torque [Nm]."""
OPTIONAL_COLUMNS = ("q_rad", "current_A", "alpha_rad")
"""Columns a log may have: output angle [rad], motor current [A], deflection [rad]."""
_ALLOWED = (
    f"columns {', '.join(REQUIRED_COLUMNS)}; optional {', '.join(OPTIONAL_COLUMNS)} (SI units)"
)
# header names that say another unit than the one the toolbox reads, and what to do about it
_OTHER_UNITS = {
    "t_ms": ("t_s", "time in milliseconds: looks like milliseconds, convert to seconds "
             "(t_s = t_ms / 1000)"),
    "t_us": ("t_s", "time in microseconds: convert to seconds (t_s = t_us / 1e6)"),
    "tau_ref_Nmm": ("tau_ref_Nm", "torque in Nmm: convert to Nm (divide by 1000)"),
    "tau_Nmm": ("tau_Nm", "torque in Nmm: convert to Nm (divide by 1000)"),
    "q_deg": ("q_rad", "angle in degrees: convert to radians"),
    "alpha_deg": ("alpha_rad", "deflection in degrees: convert to radians"),
    "current_mA": ("current_A", "current in mA: convert to A (divide by 1000)"),
}  # fmt: skip


@dataclass(frozen=True)
class MeasuredLog:
    """A log as read from its file: samples in file order (times increasing), SI units."""

    t: np.ndarray
    """Sample times [s], strictly increasing, shape (n,)."""
    tau_ref: np.ndarray
    """Torque reference [Nm], shape (n,)."""
    tau: np.ndarray
    """Measured spring torque [Nm], shape (n,)."""
    q: np.ndarray | None
    """Output angle [rad], shape (n,) (``None``: not logged)."""
    current: np.ndarray | None
    """Motor current [A], shape (n,) (``None``: not logged)."""
    alpha: np.ndarray | None
    """Spring deflection [rad], shape (n,) (``None``: not logged)."""
    source: str
    """The file."""
    ignored_columns: tuple[str, ...] = ()
    """Header names the toolbox does not read."""
    table: CsvTable | None = field(default=None, repr=False, compare=False)
    """The table read, for the file line of a sample (:meth:`line_of`)."""

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns the log has, required ones first."""
        have = {"q_rad": self.q, "current_A": self.current, "alpha_rad": self.alpha}
        return (*REQUIRED_COLUMNS, *(n for n, v in have.items() if v is not None))

    def line_of(self, row: int) -> int:
        """File line (1-based) of sample ``row`` (0-based)."""
        return self.table.line_of(row) if self.table is not None else int(row) + 2


def _check_header(names: tuple[str, ...], src: str) -> None:
    """Refuse headers that name another unit, and missing required columns (naming them)."""
    for name in names:
        if name in _OTHER_UNITS:
            wanted, problem = _OTHER_UNITS[name]
            raise ConfigError(name, problem, f"a column {wanted}; {_ALLOWED}", src)
    missing = [c for c in REQUIRED_COLUMNS if c not in names]
    if missing:
        hints = []
        spare = [n for n in names if n not in REQUIRED_COLUMNS]  # not one already in use
        for c in missing:
            close = difflib.get_close_matches(c, spare, n=1, cutoff=0.6)
            if close:
                hints.append(f"{close[0]!r} for {c}?")
        hint = f"; did you mean {' '.join(hints)}" if hints else ""
        what = "required column missing" if len(missing) == 1 else "required columns missing"
        raise ConfigError(", ".join(missing), f"{what} (the header has "
                          f"{', '.join(names)}){hint}", _ALLOWED, src)  # fmt: skip


def _check_finite(table: CsvTable, src: str) -> None:
    """Name the first line with a NaN or inf."""
    bad = ~np.isfinite(table.data)
    if not bad.any():
        return
    row = int(np.argmax(bad.any(axis=1)))
    cols = [table.names[j] for j in np.flatnonzero(bad[row])]
    values = ", ".join(f"{c} = {table.data[row, table.names.index(c)]:g}" for c in cols)
    raise ConfigError(f"line {table.line_of(row)}", f"non-finite value ({values})",
                      "finite numbers in every column", src)  # fmt: skip


def _check_time(t: np.ndarray, table: CsvTable, src: str) -> None:
    """Name the first line whose time is not after the previous one."""
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        row = int(bad[0]) + 1
        what = "repeats" if dt[row - 1] == 0 else "is before"
        raise ConfigError(f"line {table.line_of(row)}", f"t_s = {t[row]:.9g} s {what} the "
                          f"previous sample's {t[row - 1]:.9g} s (line {table.line_of(row - 1)}): "
                          "time is not monotonic", "strictly increasing t_s",
                          src)  # fmt: skip


def read_log(path: str | Path, *, torque_limit_Nm: float | None = None) -> MeasuredLog:
    """Read a measured log CSV (one vectorised pass: a 600 000-row log in a fraction of a second).

    Parameters
    ----------
    path : str or Path
        CSV with a header row naming the columns: ``t_s``, ``tau_ref_Nm``, ``tau_Nm`` at least;
        ``q_rad``, ``current_A``, ``alpha_rad`` optional; other columns are ignored. Blank
        lines and ``#`` comments are skipped.
    torque_limit_Nm : float, optional
        The largest torque the actuator can hold [Nm] (the config's profile range), to tell
        torques logged in Nmm; without it a torque beyond 1000 Nm is taken for Nmm.

    Returns
    -------
    MeasuredLog

    Raises
    ------
    ConfigError
        One line naming the file and the line or column: a header in other units (``t_ms``,
        ``tau_Nmm``, ...), a missing required column, a field that is not a number, NaN/inf,
        time not strictly increasing, times that look like milliseconds, torques that look
        like Nmm, a deflection that looks like degrees.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> _ = p.write_text("t_s,tau_ref_Nm,tau_Nm\\n0,0,0\\n0.001,1,0.2\\n0.002,1,0.5\\n")
    >>> log = read_log(p)
    >>> log.n_samples, log.columns, log.q is None
    (3, ('t_s', 'tau_ref_Nm', 'tau_Nm'), True)
    """
    src = str(path)
    table = read_csv_table(path, columns=(*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS), min_rows=2)
    header = table.header
    _check_header(header, src)
    _check_finite(table, src)
    t = table.column("t_s")
    _check_time(t, table, src)

    def optional(name):
        return table.column(name) if name in table.names else None

    log = MeasuredLog(
        t=t, tau_ref=table.column("tau_ref_Nm"), tau=table.column("tau_Nm"), q=optional("q_rad"),
        current=optional("current_A"), alpha=optional("alpha_rad"), source=src,
        ignored_columns=tuple(n for n in header if n not in table.names), table=table,
    )  # fmt: skip
    check_units(log.t, log.tau_ref, log.tau, log.alpha, torque_limit_Nm=torque_limit_Nm,
                line_of=log.line_of, source=src)  # fmt: skip
    return log
