"""nsea-control: design and verification of progressive series-elastic actuators.

Magnet spring design, gain-scheduled LQR torque control, gain-table export, and non-linear
simulation studies. See ``SPEC.md`` for the model and ``README.md`` for a quickstart.
"""

from ._version import __version__
from .config import dump_config, load_config, shipped_configs
from .exceptions import (
    ConfigError,
    DesignError,
    NseaError,
    ProfileRangeError,
    SimulationError,
)
from .lqr import LQRSweep, lqr_gains, lqr_sweep
from .params import (
    ActuatorParams,
    Config,
    ControllerParams,
    ElementParams,
    LQRParams,
    ProfileParams,
    ScheduleParams,
    SimulationParams,
    StepParams,
    TrackingParams,
    TransparencyParams,
)
from .plant import linear_plant, nonlinear_iosystem, nonlinear_rhs
from .profile import (
    PolynomialProfile,
    Profile,
    SinhProfile,
    TableProfile,
    profile_from_config,
)
from .report import STUDIES, Report, ReportTable, StudyOutcome, build_report, write_report
from .schedule import ScheduleFit, exact_N2, fit_schedule

__all__ = [
    "STUDIES",
    "ActuatorParams",
    "Config",
    "ConfigError",
    "ControllerParams",
    "DesignError",
    "ElementParams",
    "LQRParams",
    "LQRSweep",
    "NseaError",
    "PolynomialProfile",
    "Profile",
    "ProfileParams",
    "ProfileRangeError",
    "Report",
    "ReportTable",
    "ScheduleFit",
    "ScheduleParams",
    "SimulationError",
    "SimulationParams",
    "SinhProfile",
    "StepParams",
    "StudyOutcome",
    "TableProfile",
    "TrackingParams",
    "TransparencyParams",
    "__version__",
    "build_report",
    "dump_config",
    "exact_N2",
    "fit_schedule",
    "linear_plant",
    "load_config",
    "lqr_gains",
    "lqr_sweep",
    "nonlinear_iosystem",
    "nonlinear_rhs",
    "profile_from_config",
    "shipped_configs",
    "write_report",
]
