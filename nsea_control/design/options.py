"""The option names of the design (LQR engines, schedule forms): no numerics imported.

The command line offers them as choices when it builds its parser; :mod:`.lqr` and
:mod:`.schedule`, which need python-control and scipy, re-export them.
"""

from __future__ import annotations

__all__ = ["ENGINES", "FORMS", "GAIN_FORMS"]

ENGINES = ("closed-form", "python-control")
"""Engines of :func:`~nsea_control.design.lqr.lqr_sweep`: the closed form of eq 8, or ``ct.lqr``."""
FORMS = ("power", "rational", "rational2", "exact", "lut")
"""Laws :func:`~nsea_control.design.schedule.fit_schedule` offers for N2(k)."""
GAIN_FORMS = ("power", "rational", "rational2", "lut")
"""Forms :func:`~nsea_control.design.schedule.fit_gain` offers (``"exact"`` is the continuous
N2 law only)."""
