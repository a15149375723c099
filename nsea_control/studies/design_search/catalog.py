"""The magnet catalogue of a design search: off-the-shelf block sizes and their grades.

A catalogue is a CSV with the header ``length_mm,width_mm,thickness_mm,grades``: the two sides
of the pole face, the side along the magnetisation (the box thickness ``a``) and the NdFeB grades
the size is offered in, separated by spaces. Lines starting with ``#`` are comments (the shipped
catalogue states its source there). Dimensions only: the forces are the element model's.
"""

from __future__ import annotations

import csv
import importlib.resources
import math
from dataclasses import dataclass
from pathlib import Path

from ...element.geometry import GRADES
from ...exceptions import ConfigError

__all__ = ["CATALOG_COLUMNS", "MagnetCatalog", "read_catalog", "shipped_catalog"]

CATALOG_COLUMNS = ("length_mm", "width_mm", "thickness_mm", "grades")
"""Header of a catalogue CSV."""


@dataclass(frozen=True)
class MagnetCatalog:
    """Block magnet sizes and the grades each is offered in."""

    length_mm: tuple[float, ...]
    """Longer side of the pole face [mm], one per size."""
    width_mm: tuple[float, ...]
    """Shorter side of the pole face [mm]."""
    thickness_mm: tuple[float, ...]
    """Side along the magnetisation [mm] (the box thickness ``a``)."""
    grades: tuple[tuple[str, ...], ...]
    """Grades offered per size."""
    lines: tuple[int, ...]
    """Line of the file each size came from (1-based)."""
    source: str
    """Path of the CSV."""

    def __len__(self) -> int:
        return len(self.length_mm)

    def label(self, i: int) -> str:
        """``"30x12x12"``: length x width x thickness [mm] of size ``i``."""
        return "x".join(f"{v:g}" for v in (self.length_mm[i], self.width_mm[i],
                                            self.thickness_mm[i]))  # fmt: skip

    def sizes(self) -> list[dict]:
        """One dict per size (for ``summary.json``)."""
        return [{"size": self.label(i), "length_mm": self.length_mm[i],
                 "width_mm": self.width_mm[i], "thickness_mm": self.thickness_mm[i],
                 "grades": list(self.grades[i])} for i in range(len(self))]  # fmt: skip


def shipped_catalog() -> Path:
    """Path of the catalogue shipped with the package (``configs/magnet_catalog.csv``)."""
    return Path(str(importlib.resources.files("nsea_control.configs") / "magnet_catalog.csv"))


def read_catalog(path: str | Path | None = None) -> MagnetCatalog:
    """Read and check a magnet catalogue CSV.

    Parameters
    ----------
    path : str or Path, optional
        The CSV; default the shipped catalogue (:func:`shipped_catalog`).

    Returns
    -------
    MagnetCatalog

    Raises
    ------
    ConfigError
        Naming the file and the line: a wrong header, a row with the wrong number of fields, a
        dimension that is not a positive finite number, a thickness beyond 10 m, an unknown
        grade, a size listed twice, or no size at all.

    Examples
    --------
    >>> cat = read_catalog()
    >>> "30x12x12" in [cat.label(i) for i in range(len(cat))], len(cat) >= 20
    (True, True)
    """
    path = shipped_catalog() if path is None else Path(path)
    src = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise ConfigError("", f"cannot read: {exc.strerror or exc}", "a readable CSV file",
                          src) from None  # fmt: skip
    except UnicodeDecodeError as exc:
        raise ConfigError("", f"cannot read: not UTF-8 text ({exc.reason} at byte {exc.start})",
                          "UTF-8 CSV", src) from None  # fmt: skip
    header = None
    rows: list[tuple[float, float, float, tuple[str, ...], int]] = []
    seen: dict[tuple[float, float, float], int] = {}
    for lineno, fields in enumerate(csv.reader(text.splitlines()), start=1):
        if not fields or not "".join(fields).strip() or fields[0].lstrip().startswith("#"):
            continue
        fields = [f.strip() for f in fields]
        if header is None:
            if tuple(fields) != CATALOG_COLUMNS:
                raise ConfigError(f"line {lineno}", f"header {','.join(fields)!r} not recognised",
                                  "header " + ",".join(CATALOG_COLUMNS), src)  # fmt: skip
            header = fields
            continue
        if len(fields) != len(CATALOG_COLUMNS):
            raise ConfigError(f"line {lineno}", f"expected 4 fields, got {len(fields)} "
                              f"({','.join(fields)!r})",
                              "length_mm,width_mm,thickness_mm,grades", src)  # fmt: skip
        dims = []
        for name, value in zip(CATALOG_COLUMNS[:3], fields[:3], strict=True):
            try:
                v = float(value)
            except ValueError:
                v = math.nan
            if not (math.isfinite(v) and 0 < v <= 10_000):
                what = "is out of range" if v > 10_000 else "is not a positive size"
                raise ConfigError(f"line {lineno}", f"{name} {value!r} {what}",
                                  "0 < value <= 10000 mm", src)  # fmt: skip
            dims.append(v)
        grades = tuple(fields[3].split())
        if not grades:
            raise ConfigError(f"line {lineno}", "lists no grade",
                              "grades separated by spaces: " + " ".join(GRADES), src)  # fmt: skip
        for g in grades:
            if g not in GRADES:
                raise ConfigError(f"line {lineno}", f"unknown grade {g!r}",
                                  "one of " + " ".join(GRADES), src)  # fmt: skip
        length, width = max(dims[:2]), min(dims[:2])
        key = (length, width, dims[2])
        if key in seen:
            raise ConfigError(f"line {lineno}", f"size {length:g}x{width:g}x{dims[2]:g} mm is "
                              f"listed twice (first on line {seen[key]})",
                              "each size once, with all its grades", src)  # fmt: skip
        seen[key] = lineno
        rows.append((length, width, dims[2], tuple(dict.fromkeys(grades)), lineno))
    if header is None:
        raise ConfigError("line 1", "no header row", "header " + ",".join(CATALOG_COLUMNS), src)
    if not rows:
        raise ConfigError("", "lists no magnet", ">= 1 size", src)
    return MagnetCatalog(
        length_mm=tuple(r[0] for r in rows),
        width_mm=tuple(r[1] for r in rows),
        thickness_mm=tuple(r[2] for r in rows),
        grades=tuple(r[3] for r in rows),
        lines=tuple(r[4] for r in rows),
        source=src,
    )
