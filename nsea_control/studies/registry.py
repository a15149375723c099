"""The studies as a registry: one module per study, each ``run(config) -> StudyResult``.

A study module defines a :class:`StudyResult` subclass (``headline()``, ``tables()``,
``figures()``, ``summary()``) and one :class:`Study` record named ``STUDY`` (its name, title,
datasheet topic and ``run``). :func:`registry` imports the modules of :data:`MODULES` and
returns their records by name, in that order: ``nsea datasheet`` (and the report's datasheet
section) iterate it, so adding a study is its module, one entry in :data:`MODULES` and its tests.
"""

from __future__ import annotations

import importlib
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..params import Config

__all__ = ["GROUPS", "MODULES", "Computed", "NotApplicable", "Study", "StudyResult", "Table",
           "registry", "run_study", "study"]  # fmt: skip

MODULES = ("element", "gains", "step", "bode", "transparency", "certificate",
           "torque_bandwidth", "feasible", "impedance", "limits")  # fmt: skip
"""Modules of :mod:`nsea_control.studies` that register a study, in page order."""
GROUPS = ("report", "datasheet")
"""What a study belongs to: the report's sections, or the datasheet's topics."""


class NotApplicable(Exception):
    """The study does not apply to this config (the message says why)."""


@dataclass(frozen=True)
class Table:
    """One table of a study: a title, column headers (units in brackets) and plain rows."""

    name: str
    """File-name stem of its CSV (``step``, ``gains_laws``)."""
    title: str
    """Caption, with the conditions the numbers hold for."""
    headers: tuple[str, ...]
    """Column headers, units in brackets."""
    rows: tuple[tuple[Any, ...], ...]
    """Rows, each one value per header (float, int, str, bool or None)."""

    def columns(self) -> dict[str, list[Any]]:
        """``{header: column values}``, for CSV export."""
        return {h: [r[j] for r in self.rows] for j, h in enumerate(self.headers)}


class StudyResult(ABC):
    """What a study returns: a headline, tables, figures and a flat summary."""

    @abstractmethod
    def headline(self) -> str:
        """The key result in one line, with units and conditions."""

    @abstractmethod
    def tables(self) -> list[Table]:
        """The study's tables."""

    @abstractmethod
    def figures(self) -> list[Any]:
        """The study's matplotlib figures (drawn when called)."""

    @abstractmethod
    def summary(self) -> dict[str, Any]:
        """JSON-serialisable summary (what ``summary.json`` holds for the study)."""

    def left_out(self) -> dict[str, str]:
        """Entries the study could not compute for this config, with the reason."""
        return {}


@dataclass(frozen=True)
class Study:
    """A registered study."""

    name: str
    """Key (``torque_bandwidth``)."""
    title: str
    """Page title."""
    run: Callable[..., StudyResult] = field(repr=False)
    """``run(config, progress=True) -> StudyResult``."""
    description: str = ""
    """One paragraph: what it computes and under which conditions."""
    group: str = "datasheet"
    """One of :data:`GROUPS`."""
    modules: tuple[str, ...] = ()
    """Modules of :mod:`nsea_control` that ``run`` imports (``"studies.certify"``), for a
    process that forks it into a child: imported before the fork, they are the child's at no
    cost (:meth:`preload`)."""

    def preload(self) -> None:
        """Import :attr:`modules`."""
        for module in self.modules:
            importlib.import_module(f"nsea_control.{module}")


@dataclass(frozen=True)
class Computed(StudyResult):
    """A study's result given by its parts (the report's studies: their result objects keep
    their own ``plot()`` and ``to_dict()``)."""

    headline_text: str
    table_list: tuple[Table, ...]
    summary_dict: dict[str, Any]
    plot: Callable[[], list[Any]] = field(repr=False)
    result: Any = field(default=None, repr=False)
    """The underlying result object (a StepStudy, an LQRSweep, ...)."""

    def headline(self) -> str:
        return self.headline_text

    def tables(self) -> list[Table]:
        return list(self.table_list)

    def figures(self) -> list[Any]:
        return list(self.plot())

    def summary(self) -> dict[str, Any]:
        return self.summary_dict


def registry(group: str | None = None) -> dict[str, Study]:
    """The registered studies by name, in page order (``group``: only those of one of
    :data:`GROUPS`)."""
    out: dict[str, Study] = {}
    for module in MODULES:
        study = importlib.import_module(f".{module}", __package__).STUDY
        if group is None or study.group == group:
            out[study.name] = study
    return out


def study(name: str, group: str | None = None) -> Study:
    """The registered study ``name`` (of ``group``, when given), importing the modules of
    :data:`MODULES` only up to its own: a forked child that runs one study (the report's
    certificate) does not import python-control for the studies after it."""
    for module in MODULES:
        found = importlib.import_module(f".{module}", __package__).STUDY
        if found.name == name and (group is None or found.group == group):
            return found
    raise KeyError(name)


def run_study(name: str, config: Config, *, progress: bool = True) -> tuple[StudyResult, float]:
    """Run the registered study ``name``: its result and wall time [s]."""
    started = time.perf_counter()
    result = study(name).run(config, progress=progress)
    return result, time.perf_counter() - started
