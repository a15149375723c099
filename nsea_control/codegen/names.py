"""Names the command line offers (a light module: ``nsea --help`` imports it)."""

from __future__ import annotations

__all__ = ["CODEGEN_CONTROLLERS", "REALS"]

REALS = ("double", "float")
"""Floating-point types of the generated code."""
CODEGEN_CONTROLLERS = ("gs", "low", "high", "gs_d", "pid", "dob")
"""Controllers a config can generate: the scheduled LQR, the fixed LQRs at ``k_low`` and
``k_high``, the sampled-data design, PID+FF and the disturbance observer around ``gs``."""
