"""Controller design: LQR gain sweeps over the stiffness grid and the N2(k) schedule laws.

The names are imported from their modules on first use (PEP 562): the sweeps need
python-control and scipy, which a caller of one light module (or ``nsea --help``) does not.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "ENGINES": "lqr",
    "FORMS": "schedule",
    "GAIN_FORMS": "schedule",
    "METHODS": "discrete",
    "DiscreteLQRSweep": "discrete",
    "DiscreteScheduleDesign": "discrete",
    "GainFit": "schedule",
    "LQRSweep": "lqr",
    "ScheduleDesign": "schedule",
    "ScheduleFit": "schedule",
    "discrete_lqr_sweep": "discrete",
    "discrete_lqr_sweep_from": "discrete",
    "discrete_schedule_design": "discrete",
    "exact_N2": "schedule",
    "fit_discrete_gain": "discrete",
    "fit_gain": "schedule",
    "fit_schedule": "schedule",
    "lqr_gains": "lqr",
    "lqr_sweep": "lqr",
    "pathological_period": "discrete",
    "schedule_design": "schedule",
}
"""Public name -> module of the package that defines it (imported on first use)."""

__all__ = [
    "ENGINES",
    "FORMS",
    "GAIN_FORMS",
    "METHODS",
    "DiscreteLQRSweep",
    "DiscreteScheduleDesign",
    "GainFit",
    "LQRSweep",
    "ScheduleDesign",
    "ScheduleFit",
    "discrete_lqr_sweep",
    "discrete_lqr_sweep_from",
    "discrete_schedule_design",
    "exact_N2",
    "fit_discrete_gain",
    "fit_gain",
    "fit_schedule",
    "lqr_gains",
    "lqr_sweep",
    "pathological_period",
    "schedule_design",
]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:  # pragma: no cover
    from .discrete import (
        METHODS,
        DiscreteLQRSweep,
        DiscreteScheduleDesign,
        discrete_lqr_sweep,
        discrete_lqr_sweep_from,
        discrete_schedule_design,
        fit_discrete_gain,
        pathological_period,
    )
    from .lqr import ENGINES, LQRSweep, lqr_gains, lqr_sweep
    from .schedule import (
        FORMS,
        GAIN_FORMS,
        GainFit,
        ScheduleDesign,
        ScheduleFit,
        exact_N2,
        fit_gain,
        fit_schedule,
        schedule_design,
    )
