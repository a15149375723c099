"""Step responses: the ``step`` study of the report (from :mod:`nsea_control.experiments`)."""

from __future__ import annotations

from ._simulation import simulation_study
from .registry import Study

__all__ = ["STUDY"]

STUDY = Study(
    "step", "Step responses",
    lambda config, progress=True: simulation_study("step", config, progress),
    group="report",
)  # fmt: skip
