"""Reading small numeric CSV tables (profiles, vendor force data) with line-precise errors."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .exceptions import ConfigError

__all__ = ["read_numeric_csv"]


def read_numeric_csv(
    path: str | Path,
    columns: Sequence[Sequence[str]],
    *,
    min_rows: int = 2,
    with_lines: bool = False,
) -> tuple[dict[str, np.ndarray], list[str]] | tuple[dict[str, np.ndarray], list[str], list[int]]:
    """Read a CSV with a header row and numeric data rows.

    Parameters
    ----------
    path : str or Path
        The file. Blank lines and lines starting with ``#`` are skipped.
    columns : sequence of sequences of str
        For each expected column, the header names accepted for it (first is canonical), e.g.
        ``[("alpha_rad", "alpha_deg"), ("tau_Nm",)]``.
    min_rows : int
        Fewest data rows accepted.
    with_lines : bool
        Also return the file line number (1-based) of every data row, so that callers can
        name the line of a value they reject.

    Returns
    -------
    data : dict of str to ndarray
        Column arrays keyed by the header name found in the file, each shape (n_rows,).
    names : list of str
        The header names found, in column order.
    lines : list of int
        Only with ``with_lines``: the line number of each data row.

    Raises
    ------
    ConfigError
        Naming the file and the line for a missing file, a wrong header, a row with the wrong
        number of fields, a field that is not a finite number, or too few rows.
    """
    if isinstance(columns, str) or any(isinstance(c, str) for c in columns):
        raise TypeError("columns: a sequence of sequences of header names, e.g. [('a',), ('b',)]")
    path = Path(path)
    src = str(path)
    allowed_header = ",".join("|".join(c) for c in columns)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        problem = f"cannot read: {exc.strerror or exc}"
        raise ConfigError("", problem, "a readable CSV file", src) from None
    except UnicodeDecodeError as exc:
        raise ConfigError(
            "", f"cannot read: not UTF-8 text ({exc.reason} at byte {exc.start})", "UTF-8 CSV", src
        ) from None
    names: list[str] | None = None
    rows: list[list[float]] = []
    row_lines: list[int] = []
    for lineno, fields in enumerate(csv.reader(text.splitlines()), start=1):
        if not fields or not "".join(fields).strip() or fields[0].lstrip().startswith("#"):
            continue
        fields = [f.strip() for f in fields]
        if names is None:
            if len(fields) != len(columns) or any(
                f not in accepted for f, accepted in zip(fields, columns, strict=True)
            ):
                raise ConfigError(
                    f"line {lineno}",
                    f"header {','.join(fields)!r} not recognised",
                    f"header {allowed_header}",
                    src,
                )
            names = fields
            continue
        if len(fields) != len(columns):
            raise ConfigError(
                f"line {lineno}",
                f"expected {len(columns)} fields, got {len(fields)} ({','.join(fields)!r})",
                f"{len(columns)} numbers",
                src,
            )
        try:
            values = [float(f) for f in fields]
        except ValueError:
            raise ConfigError(
                f"line {lineno}",
                f"not a number in {','.join(fields)!r}",
                f"{len(columns)} finite numbers",
                src,
            ) from None
        if not all(math.isfinite(v) for v in values):
            raise ConfigError(
                f"line {lineno}",
                f"non-finite value in {','.join(fields)!r}",
                f"{len(columns)} finite numbers",
                src,
            )
        rows.append(values)
        row_lines.append(lineno)
    if names is None:
        raise ConfigError("line 1", "no header row", f"header {allowed_header}", src)
    if len(rows) < min_rows:
        raise ConfigError("", f"has {len(rows)} data rows", f">= {min_rows} rows", src)
    table = np.array(rows, dtype=float)
    data = {name: table[:, j] for j, name in enumerate(names)}
    return (data, names, row_lines) if with_lines else (data, names)
