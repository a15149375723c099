"""Requirement-driven design search over a magnet catalogue (``nsea design``).

- :mod:`.catalog`: the catalogue of off-the-shelf block sizes and grades (CSV, dimensions only);
- :mod:`.requirements`: requirements files (a config plus ``[requirements]``), shipped ones;
- :mod:`.evaluate`: the slice model of many candidates at once, the linearised loop metrics;
- :mod:`.search`: the design space, the staged search, ranking, Pareto front, design configs.
"""

from .catalog import CATALOG_COLUMNS, MagnetCatalog, read_catalog, shipped_catalog
from .evaluate import BoxBatch, loop_metrics, loop_metrics_general
from .requirements import load_requirements, shipped_requirements
from .search import (
    REQUIREMENTS,
    DesignRecord,
    DesignSearch,
    Requirement,
    candidate_space,
    design_config,
    design_search,
    pareto_front,
)

__all__ = [
    "CATALOG_COLUMNS",
    "REQUIREMENTS",
    "BoxBatch",
    "DesignRecord",
    "DesignSearch",
    "MagnetCatalog",
    "Requirement",
    "candidate_space",
    "design_config",
    "design_search",
    "load_requirements",
    "loop_metrics",
    "loop_metrics_general",
    "pareto_front",
    "read_catalog",
    "shipped_catalog",
    "shipped_requirements",
]
