"""Reading numeric CSV tables with line-precise errors: small ones (profiles, vendor force data)
row by row, large ones (measured logs) in one vectorised pass."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .exceptions import ConfigError

__all__ = ["CsvTable", "read_csv_table", "read_numeric_csv"]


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


@dataclass(frozen=True)
class CsvTable:
    """A numeric CSV table read by :func:`read_csv_table`: named columns and their file lines."""

    names: tuple[str, ...]
    """Names of the columns read, in column order (stripped)."""
    data: np.ndarray
    """Values, shape (n_rows, n_columns) (NaN and inf kept as written), column-major: each
    column contiguous."""
    header_line: int
    """File line (1-based) of the header."""
    source: str
    """The file, as given."""
    header: tuple[str, ...] = ()
    """Every name of the header line, read or not."""
    _lines: np.ndarray | None = field(default=None, repr=False)
    """File line of every data row when blank or comment lines sit between them (else the rows
    follow the header one line each)."""

    def column(self, name: str) -> np.ndarray:
        """Values of column ``name``, shape (n_rows,)."""
        return self.data[:, self.names.index(name)]

    def line_of(self, row: int) -> int:
        """File line (1-based) of data row ``row`` (0-based)."""
        if self._lines is None:
            return self.header_line + 1 + int(row)
        return int(self._lines[int(row)])


def _header(lines: list[str], src: str) -> tuple[int, list[str]]:
    """Index and fields of the first line that is neither blank nor a comment."""
    for idx, line in enumerate(lines):
        if line.strip() and not line.lstrip().startswith("#"):
            return idx, [f.strip() for f in line.split(",")]
    raise ConfigError("line 1", "no header row", "a header line naming the columns", src)


def _slow_rows(lines: list[str], start: int, names: Sequence[str], src: str):
    """Parse data lines one by one (the path for files ``np.loadtxt`` refuses): the first bad
    line raises naming it; otherwise the table and the line of every row."""
    n = len(names)
    rows: list[list[float]] = []
    where: list[int] = []
    for idx in range(start, len(lines)):
        text = lines[idx]
        if not text.strip() or text.lstrip().startswith("#"):
            continue
        fields = [f.strip() for f in text.split(",")]
        lineno = idx + 1
        if len(fields) != n:
            raise ConfigError(f"line {lineno}", f"expected {n} fields ({','.join(names)}), got "
                              f"{len(fields)} ({text.strip()!r})", f"{n} numbers",
                              src)  # fmt: skip
        values = []
        for name, f in zip(names, fields, strict=True):
            try:
                values.append(float(f))
            except ValueError:
                what = "an empty field" if not f else f"{f!r} is not a number"
                raise ConfigError(f"line {lineno}", f"{name}: {what}", f"{n} numbers",
                                  src) from None  # fmt: skip
        rows.append(values)
        where.append(lineno)
    data = np.array(rows, dtype=float).reshape(len(rows), n)
    return data, np.array(where, dtype=np.int64)


def read_csv_table(
    path: str | Path, *, columns: Sequence[str] | None = None, min_rows: int = 2
) -> CsvTable:
    """Read a numeric CSV with a header row, fast (``np.loadtxt``), with line-precise errors.

    For large files (a 10-minute log at 1 kHz: 600 000 rows), unlike :func:`read_numeric_csv`:
    the columns are whatever the header names (the caller checks them), values are parsed in
    one vectorised pass, and NaN / inf are kept (the caller names the line of one it rejects,
    :meth:`CsvTable.line_of`). Blank lines and lines starting with ``#`` are skipped.

    Parameters
    ----------
    path : str or Path
        The file (UTF-8, a byte-order mark allowed).
    columns : sequence of str, optional
        Read only these columns of the header (those present; the others are not parsed, but
        every row must still have the header's number of fields; none present: nothing is
        parsed and the table is empty). Default: every column.
    min_rows : int
        Fewest data rows accepted.

    Returns
    -------
    CsvTable

    Raises
    ------
    ConfigError
        Naming the file and the line for a file that cannot be read, no header, a row with
        the wrong number of fields or a field that is not a number, or too few rows.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> _ = p.write_text("t_s,tau_Nm\\n0,1.5\\n# pause\\n0.001,nan\\n")
    >>> table = read_csv_table(p)
    >>> table.names, table.data.shape, table.line_of(1)
    (('t_s', 'tau_Nm'), (2, 2), 4)
    """
    import warnings

    path = Path(path)
    src = str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        problem = f"cannot read: {exc.strerror or exc}"
        raise ConfigError("", problem, "a readable CSV file", src) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            "", f"cannot read: not UTF-8 text ({exc.reason} at byte {exc.start})", "UTF-8 CSV", src
        ) from None
    # the header: scan the first lines only (the data may be large)
    head = text[: 1 << 16].splitlines()
    h_idx, names = _header(head, src)
    if len(head) == h_idx + 1 and len(text) > (1 << 16):  # a header line longer than 64 kB
        h_idx, names = _header(text.splitlines(), src)
    if any(not n for n in names) or len(set(names)) != len(names):
        raise ConfigError(f"line {h_idx + 1}", f"header {','.join(names)!r}: empty or repeated "
                          "column name", "distinct column names", src)  # fmt: skip
    body = text.split("\n", h_idx + 1)[-1] if text.count("\n", 0, 1 << 16) > h_idx else ""
    irregular = "#" in body or "\n\n" in body or "\n\r\n" in body or body[:1] in ("\n", "\r")
    keep = list(range(len(names))) if columns is None else [
        j for j, n in enumerate(names) if n in set(columns)]  # fmt: skip
    if not keep:  # none of the columns asked for: nothing to parse
        return CsvTable(names=(), data=np.empty((0, 0)), header_line=h_idx + 1, source=src,
                        header=tuple(names))  # fmt: skip
    data = None
    lines_of = None
    if not irregular:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "input contained no data": counted below
                every = len(keep) == len(names)  # then loadtxt checks each row's field count
                data = np.loadtxt(path, delimiter=",", skiprows=h_idx + 1, comments=None,
                                  quotechar=None, ndmin=2, dtype=float,
                                  usecols=None if every else keep,
                                  encoding="utf-8-sig")  # fmt: skip
            if data.size and data.shape[1] != len(keep):
                data = None
            elif data.size and not every:  # usecols does not see a row with extra fields
                data = data if _field_counts_agree(body, len(names)) else None
        except ValueError:
            data = None
    if data is None:  # blank or comment lines, or a bad line: one line at a time
        lines = text.splitlines()
        data, lines_of = _slow_rows(lines, h_idx + 1, names, src)
        data = data[:, keep]
    if data.shape[0] < min_rows:
        raise ConfigError("", f"has {data.shape[0]} data rows", f">= {min_rows} rows", src)
    data = np.asfortranarray(data)  # each column contiguous: what the callers read
    return CsvTable(names=tuple(names[j] for j in keep), data=data, header_line=h_idx + 1,
                    source=src, header=tuple(names), _lines=lines_of)  # fmt: skip


def _field_counts_agree(body: str, n_fields: int) -> bool:
    """Every line of ``body`` has ``n_fields`` fields (counted by commas, vectorised)."""
    lines = body.count("\n") + (0 if body.endswith("\n") or not body else 1)
    return body.count(",") == lines * (n_fields - 1)
