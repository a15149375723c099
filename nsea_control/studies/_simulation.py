"""The simulation studies of the report (step, Bode, transparency) as registered results."""

from __future__ import annotations

from functools import partial

from ..params import Config
from ._records import bode_table, failures, figures_of, plain_summary, records_tables, sim_headline
from .registry import Computed

__all__ = ["simulation_study"]

_SIM_APIS = {  # function of :mod:`nsea_control.experiments` (imported when a study runs), title
    "step": ("step_study", "Step metrics per torque level and controller"),
    "bode": ("tracking_study", "Torque tracking: -3 dB bandwidth per plant and offset"),
    "transparency": ("transparency_study", "Transparency: torque error amplitude"),
}


def simulation_study(name: str, config: Config, progress: bool = True) -> Computed:
    """The step, Bode or transparency study of ``config`` as a registered study's result."""
    from .. import experiments

    func, title = _SIM_APIS[name]
    result = getattr(experiments, func)(config, progress=progress)
    d = result.to_dict()
    records = list(d.get("results", []))
    summary = plain_summary(d)
    summary["results"] = records
    tables = records_tables(name, title, records)
    if name == "bode" and records:
        extra = bode_table(result, records)
        if extra is not None:
            tables.append(extra)
    success = d.get("success", True)
    headline = sim_headline(name, records)
    if success is False:
        headline = f"not all scenarios succeeded ({failures(d, records)}); " + headline
    return Computed(headline, tuple(tables), summary, partial(_figures, result), result)


def _figures(result) -> list:
    return figures_of(result.plot())
