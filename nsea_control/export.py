"""Writers for results: CSV, JSON, C header; every file written atomically.

:class:`OutputDir` stages a run's files in a hidden folder next to the output folder and moves
them into place only when the whole run succeeded, so a failed run leaves earlier results intact.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._version import __version__
from .design.schedule import ScheduleFit

__all__ = [
    "OutputDir",
    "atomic_write_bytes",
    "atomic_write_text",
    "csv_text",
    "json_text",
    "mat_bytes",
    "schedule_header",
    "schedule_json",
]


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` via a temporary file and an atomic rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def json_text(data: Mapping[str, Any]) -> str:
    """JSON text of ``data`` (numpy values converted, NaN as null, inf as ``"inf"``)."""
    return json.dumps(_plain(data), indent=2, allow_nan=False) + "\n"


def csv_text(columns: Mapping[str, Sequence[Any] | np.ndarray]) -> str:
    """CSV text, one column per entry of ``columns`` (equal lengths), floats at full precision."""
    names = list(columns)
    arrays = [np.asarray(columns[n]) for n in names]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(names)
    for row in zip(*arrays, strict=True):
        writer.writerow([repr(float(v)) if isinstance(v, float | np.floating) else v for v in row])
    return buf.getvalue()


def mat_bytes(variables: Mapping[str, Any]) -> bytes:
    """MATLAB ``.mat`` (v5) file contents holding ``variables`` (arrays and scalars).

    Examples
    --------
    >>> import scipy.io
    >>> data = scipy.io.loadmat(io.BytesIO(mat_bytes({"k": np.array([30.0, 300.0])})))
    >>> data["k"].ravel().tolist()
    [30.0, 300.0]
    """
    import scipy.io

    buf = io.BytesIO()
    scipy.io.savemat(buf, {name: np.asarray(v) for name, v in variables.items()}, oned_as="column")
    return buf.getvalue()


class OutputDir:
    """Stage a run's output files and publish them together.

    Use as a context manager: files written with :meth:`write_text` / :meth:`write_bytes` /
    :meth:`path_for` land in a staging folder; on a clean exit they replace their namesakes in
    ``directory`` (each by an atomic rename), on an exception the staging folder is removed and
    ``directory`` is left untouched.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> with OutputDir(d / "out") as out:
    ...     _ = out.write_text("a.txt", "hello")
    >>> (d / "out" / "a.txt").read_text()
    'hello'
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self._staging: Path | None = None
        self.written: list[str] = []

    def __enter__(self) -> OutputDir:
        parent = self.directory.resolve().parent
        parent.mkdir(parents=True, exist_ok=True)
        self._staging = Path(
            tempfile.mkdtemp(prefix=f".{self.directory.name}.staging.", dir=parent)
        )
        return self

    def path_for(self, name: str) -> Path:
        """Staging path for a file that another library writes (a figure, say)."""
        assert self._staging is not None, "use OutputDir as a context manager"
        if name not in self.written:
            self.written.append(name)
        return self._staging / name

    def write_text(self, name: str, text: str) -> Path:
        """Stage a text file; returns its final path."""
        self.path_for(name).write_text(text, encoding="utf-8")
        return self.directory / name

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Stage a binary file; returns its final path."""
        self.path_for(name).write_bytes(data)
        return self.directory / name

    def __exit__(self, exc_type, exc, tb) -> None:
        assert self._staging is not None
        try:
            if exc_type is None:
                self.directory.mkdir(parents=True, exist_ok=True)
                for name in self.written:
                    os.replace(self._staging / name, self.directory / name)
        finally:
            shutil.rmtree(self._staging, ignore_errors=True)
            self._staging = None


def _c(x: float) -> str:
    return f"{x:.17g}" if "e" in f"{x:.17g}" or "." in f"{x:.17g}" else f"{x:.17g}.0"


def _c_expression(fit: ScheduleFit) -> tuple[str, bool]:
    """C expression of the fitted law in ``k`` and whether it needs <math.h>."""
    p = {name: _c(v) for name, v in fit.params.items()}
    if fit.form == "power":
        return f"{p['c0']} + {p['c1']} * pow(k, {p['p']})", True
    if fit.form == "rational":
        return f"({p['a0']} + {p['a1']} * k) / (1.0 + {p['b1']} * k)", False
    if fit.form == "rational2":
        return (
            f"({p['a0']} + k * ({p['a1']} + {p['a2']} * k)) / "
            f"(1.0 + k * ({p['b1']} + {p['b2']} * k))"
        ), False
    if fit.form == "exact":
        body = (
            f"2.0 * {p['beta']} * k * {p['N1']} + "
            f"({p['beta']} * k) * ({p['beta']} * k) * {p['q2_over_R']}"
        )
        return (
            f"({body}) / (sqrt({p['c']} * {p['c']} + {body}) + {p['c']}) / ({p['beta']} * k)"
        ), True
    return "nsea_N2_lut(k)", False


def schedule_header(fit: ScheduleFit, *, config_name: str = "", input_unit: str = "A") -> str:
    """A self-contained C99 header with the gain schedule.

    Defines ``NSEA_N1``, ``NSEA_N_FF``, ``NSEA_K_MIN``, ``NSEA_K_MAX``, ``NSEA_LUT_SIZE``,
    ``static inline double nsea_N2_lut(double k)`` (uniform table, linear interpolation,
    clamped at the range ends) and ``static inline double nsea_N2(double k)`` (the fitted law).
    Compiles warning-free with ``gcc -std=c99 -Wall -Wextra -Werror``; the power and exact forms
    need ``-lm``.
    """
    expr, needs_math = _c_expression(fit)
    n = fit.lut_k.size
    dk = (fit.k_max - fit.k_min) / (n - 1)
    rows = [", ".join(_c(v) for v in fit.lut_N2[j : j + 4]) for j in range(0, n, 4)]
    table = ",\n        ".join(rows)
    includes = "#include <math.h>\n" if needs_math else ""
    return f"""\
/* Gain schedule of a progressive series-elastic actuator, generated by nsea-control {__version__}
 * from config '{config_name}'. Do not edit: regenerate with `nsea gains`.
 *
 * Control law (units: input {input_unit}, torque Nm, stiffness Nm/rad):
 *   u = NSEA_N_FF * tau_ref - NSEA_N1 * tau_hat - nsea_N2(k_hat) * tau_hat_dot
 * nsea_N2: '{fit.form}' law, worst relative error {fit.max_rel_error:.3e} over
 * [{fit.k_min:g}, {fit.k_max:g}] Nm/rad (it extrapolates outside); nsea_N2_lut: {n}-entry table,
 * clamped at the range ends.
 */
#ifndef NSEA_SCHEDULE_H
#define NSEA_SCHEDULE_H

{includes}
#define NSEA_N1 ({_c(fit.N1)})
#define NSEA_N_FF ({_c(fit.N_FF)})
#define NSEA_K_MIN ({_c(fit.k_min)})
#define NSEA_K_MAX ({_c(fit.k_max)})
#define NSEA_LUT_SIZE {n}

static inline double nsea_N2_lut(double k)
{{
    static const double table[NSEA_LUT_SIZE] = {{
        {table}
    }};
    const double dk = {_c(dk)};
    double x;
    int i;
    if (!(k > NSEA_K_MIN)) {{
        return table[0];
    }}
    if (k >= NSEA_K_MAX) {{
        return table[NSEA_LUT_SIZE - 1];
    }}
    x = (k - NSEA_K_MIN) / dk;
    i = (int)x;
    if (i > NSEA_LUT_SIZE - 2) {{
        i = NSEA_LUT_SIZE - 2;
    }}
    return table[i] + (x - (double)i) * (table[i + 1] - table[i]);
}}

static inline double nsea_N2(double k)
{{
    return {expr};
}}

#endif /* NSEA_SCHEDULE_H */
"""


def schedule_json(
    fit: ScheduleFit, *, config_name: str = "", input_unit: str = "A"
) -> dict[str, Any]:
    """The schedule as a JSON-ready dict: gains, fitted law and lookup table."""
    return {
        "generator": f"nsea-control {__version__}",
        "config": config_name,
        "input_unit": input_unit,
        "N1": fit.N1,
        "N_FF": fit.N_FF,
        "k_min": fit.k_min,
        "k_max": fit.k_max,
        "fit": fit.to_dict(),
        "lut": {"k": fit.lut_k.tolist(), "N2": fit.lut_N2.tolist(), "clamped": True},
    }
