"""Transparency: the ``transparency`` study of the report (from :mod:`nsea_control.experiments`)."""

from __future__ import annotations

from ._simulation import simulation_study
from .registry import Study

__all__ = ["STUDY"]

STUDY = Study(
    "transparency", "Transparency",
    lambda config, progress=True: simulation_study("transparency", config, progress),
    group="report",
)  # fmt: skip
