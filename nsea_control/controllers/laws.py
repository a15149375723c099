"""Gain laws ``N(k)`` of a controller, in the form the compiled code evaluates.

A gain law is a constant, or one of the schedule laws of :mod:`nsea_control.design.schedule`
(the exact LQR law, the power, rational and rational2 fits, the uniform lookup table). It takes
``GAIN_F = 6`` floats of a row: the form, then its parameters (the table: first stiffness, step,
blob offset, length).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit, njit_inline, table_get
from ..design.schedule import GainFit, ScheduleFit
from ..model.blob import Blob

__all__ = [
    "GAIN_CONST",
    "GAIN_EXACT",
    "GAIN_F",
    "GAIN_LUT",
    "GAIN_POWER",
    "GAIN_RATIONAL",
    "GAIN_RATIONAL2",
    "gain_eval",
    "pack_gain",
]

GAIN_CONST = 0
GAIN_EXACT = 1
GAIN_POWER = 2
GAIN_RATIONAL = 3
GAIN_RATIONAL2 = 4
GAIN_LUT = 5
GAIN_F = 6
_FORMS = {"exact": GAIN_EXACT, "power": GAIN_POWER, "rational": GAIN_RATIONAL,
          "rational2": GAIN_RATIONAL2}  # fmt: skip
_PARAMS = {
    "exact": ("N1", "c", "beta", "q2_over_R"),
    "power": ("c0", "c1", "p"),
    "rational": ("a0", "a1", "b1"),
    "rational2": ("a0", "a1", "a2", "b1", "b2"),
}


def pack_gain(
    row, f0: int, blob: Blob, law: float | ScheduleFit | GainFit, *, lut: bool = False
) -> None:
    """Write a gain law at ``row[f0:f0 + 6]``.

    Parameters
    ----------
    law : float, ScheduleFit or GainFit
        A constant gain, or a schedule (its own form, or its lookup table when ``lut``): the
        continuous N2 law, or any scheduled gain (the discrete ``N1d``, ``N2d``).
    lut : bool
        Evaluate the schedule's uniform lookup table instead of its formula.
    """
    if not isinstance(law, ScheduleFit | GainFit):
        row[f0], row[f0 + 1] = GAIN_CONST, float(law)
        return
    if lut or law.form == "lut":
        values = law.lut_N2 if isinstance(law, ScheduleFit) else law.lut_values
        table = np.asarray(values, dtype=float)
        dk = float(law.lut_k[-1] - law.lut_k[0]) / (table.size - 1)
        row[f0 : f0 + 5] = (GAIN_LUT, float(law.lut_k[0]), dk, blob.add(table), table.size)
        return
    row[f0] = _FORMS[law.form]
    for j, name in enumerate(_PARAMS[law.form]):
        row[f0 + 1 + j] = law.params[name]


@njit
def _lut(a, b, off, n, blob, k):
    """Uniform table from ``a`` in steps ``b``: linear interpolation, clamped at the ends (as
    the exported C code)."""
    off, n = int(off), int(n)
    x = (k - a) / b
    x = min(max(x, 0.0), n - 1.0)
    j = min(int(x), n - 2)
    frac = x - j
    return table_get(blob, off + j) + frac * (
        table_get(blob, off + j + 1) - table_get(blob, off + j)
    )


@njit
def _fit(form, a, b, c, d, e, k):
    if form == GAIN_POWER:
        return a + b * k**c
    if form == GAIN_RATIONAL:
        return (a + b * k) / (1.0 + c * k)
    return (a + b * k + c * k * k) / (1.0 + d * k + e * k * k)


@njit_inline
def gain_eval(form, a, b, c, d, e, blob, k):
    """Value of a gain law (its six floats: the form, then ``a..e``) at the stiffness ``k``
    [Nm/rad]."""
    if form == GAIN_CONST:
        return a
    if form == GAIN_EXACT:
        N1, cc, beta, q2r = a, b, c, d
        bk = beta * k
        y = bk * (2.0 * N1 + bk * q2r)
        return y / (math.sqrt(cc * cc + y) + cc) / bk
    if form == GAIN_LUT:
        return _lut(a, b, c, d, blob, k)
    return _fit(form, a, b, c, d, e, k)
