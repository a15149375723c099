"""Torque tracking (Bode, bandwidth): the report's ``bode`` study (from experiments)."""

from __future__ import annotations

from ._simulation import simulation_study
from .registry import Study

__all__ = ["STUDY"]

STUDY = Study(
    "bode", "Torque tracking (Bode, bandwidth)",
    lambda config, progress=True: simulation_study("bode", config, progress),
    group="report",
)  # fmt: skip
