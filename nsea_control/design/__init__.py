"""Controller design: LQR gain sweeps over the stiffness grid and the N2(k) schedule laws."""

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
