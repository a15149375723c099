"""Controller design: LQR gain sweeps over the stiffness grid and the N2(k) schedule laws."""

from .lqr import ENGINES, LQRSweep, lqr_gains, lqr_sweep
from .schedule import FORMS, ScheduleDesign, ScheduleFit, exact_N2, fit_schedule, schedule_design

__all__ = [
    "ENGINES",
    "FORMS",
    "LQRSweep",
    "ScheduleDesign",
    "ScheduleFit",
    "exact_N2",
    "fit_schedule",
    "lqr_gains",
    "lqr_sweep",
    "schedule_design",
]
