"""Designs side by side: the datasheet's headline metrics and curves of several configs.

Each config runs the registered datasheet studies (:mod:`.registry`); the comparison is a table
with one column per design (torque range, stiffness, small-signal and non-linear bandwidth,
feasible amplitude, passivity, ratings, spring energy) and figures with every design on shared
axes (bandwidth against preload, feasible amplitude against frequency, stiffness against
torque).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import as_config
from ..params import Config
from .registry import StudyResult, Table, registry

__all__ = ["Comparison", "compare_designs"]


@dataclass(frozen=True)
class Comparison:
    """Every design's datasheet results."""

    names: tuple[str, ...]
    """Label of each design (config name, made unique)."""
    configs: tuple[Config, ...]
    results: tuple[dict[str, StudyResult], ...]
    """Per design: ``{study: result}``."""

    def metrics(self) -> list[tuple[str, str, list[Any]]]:
        """``(metric, unit, value per design)`` rows (``None``: not available, see summary)."""
        rows: list[tuple[str, str, list[Any]]] = []

        def add(name, unit, fn):
            vals = []
            for r in self.results:
                try:
                    v = fn(r)
                except (AttributeError, KeyError, TypeError, ValueError):
                    v = None
                vals.append(None if v is None or not np.isfinite(v) else float(v))
            rows.append((name, unit, vals))

        def tb(r):
            return r["torque_bandwidth"]

        def mid(a):
            return int(np.argmin(np.abs(np.asarray(a))))

        add("torque range (max)", "Nm", lambda r: r["limits"].tau_Nm.max())
        add(
            "stiffness at zero torque",
            "Nm/rad",
            lambda r: np.interp(0.0, r["limits"].tau_Nm, r["limits"].stiffness_Nm_per_rad),
        )
        add("peak stiffness", "Nm/rad", lambda r: r["limits"].stiffness_Nm_per_rad.max())
        add(
            "small-signal bandwidth at the preload nearest 0",
            "Hz",
            lambda r: tb(r).linearised_hz[mid(tb(r).preloads_Nm)],
        )
        add("small-signal bandwidth, highest", "Hz", lambda r: np.nanmax(tb(r).linearised_hz))
        add(
            "non-linear bandwidth, lowest over the map",
            "Hz",
            lambda r: np.nanmin(tb(r).bandwidth_hz),
        )
        add(
            "non-linear bandwidth, highest over the map",
            "Hz",
            lambda r: np.nanmax(tb(r).bandwidth_hz),
        )
        add(
            "feasible amplitude at 1 Hz, preload nearest 0",
            "Nm",
            lambda r: r["feasible"]._at(1.0)[mid(r["feasible"].preloads_Nm)],
        )
        add(
            "feasible amplitude at 10 Hz, preload nearest 0",
            "Nm",
            lambda r: r["feasible"]._at(10.0)[mid(r["feasible"].preloads_Nm)],
        )
        add(
            "lowest non-passive frequency, sampled",
            "Hz",
            lambda r: min((b[0][0] for b in r["impedance"].bands("sampled") if b), default=None),
        )
        add("rated output torque", "Nm", lambda r: r["limits"].ratings.rated_torque_Nm)
        add("peak output torque", "Nm", lambda r: r["limits"].ratings.peak_torque_Nm)
        add("spring energy at the range ends", "J", lambda r: r["limits"].energy_J.max())
        return rows  # fmt: skip

    def table(self) -> Table:
        rows = tuple((m, u, *v) for m, u, v in self.metrics())
        return Table("compare", "designs side by side (datasheet conditions of each config)",
                     ("metric", "unit", *self.names), rows)  # fmt: skip

    def figures(self) -> list[Any]:
        from ..plotting.datasheet import plot_comparison

        return plot_comparison(self)

    def summary(self) -> dict[str, Any]:
        return {
            "designs": list(self.names),
            "configs": [c.source for c in self.configs],
            "metrics": {m: dict(zip(self.names, v, strict=True)) for m, _, v in self.metrics()},
            "units": {m: u for m, u, _ in self.metrics()},
            "headlines": {n: {k: r.headline() for k, r in res.items()}
                          for n, res in zip(self.names, self.results, strict=True)},
            "left_out": {n: {k: r.left_out() for k, r in res.items() if r.left_out()}
                         for n, res in zip(self.names, self.results, strict=True)},
        }  # fmt: skip


def _unique(names: list[str]) -> tuple[str, ...]:
    out, seen = [], {}
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n}#{seen[n]}")
    return tuple(out)


def compare_designs(configs: Sequence[Config | str], *, progress: bool = True) -> Comparison:
    """Run the datasheet studies of every config (at least two)."""
    from ..exceptions import ConfigError

    cfgs = [as_config(c) for c in configs]
    if len(cfgs) < 2:
        raise ConfigError("CONFIG", f"{len(cfgs)} config given", "two or more configs",
                          "argument")  # fmt: skip
    studies = registry("datasheet")
    results = tuple({k: s.run(c, progress=progress) for k, s in studies.items()} for c in cfgs)
    return Comparison(_unique([c.name for c in cfgs]), tuple(cfgs), results)
