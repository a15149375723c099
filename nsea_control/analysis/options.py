"""The option names and example values of the analysis (SDP solvers, supply voltage).

No numerics imported: the command line reads them when it builds its parser;
:mod:`.certificate` and :mod:`.rates`, which need scipy, re-export them.
"""

from __future__ import annotations

__all__ = ["EXAMPLE_SUPPLY_V", "SOLVERS"]

SOLVERS = ("CLARABEL", "SCS")
"""SDP solvers tried in order (both ship as wheels with cvxpy)."""
EXAMPLE_SUPPLY_V = 24.0
"""Example supply voltage [V] behind the default motor-speed bound (``V / g_m``)."""
