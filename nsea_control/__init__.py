"""nsea-control: design and verification of progressive series-elastic actuators.

Magnet spring design, gain-scheduled LQR torque control, gain-table export, and non-linear
simulation studies. See ``SPEC.md`` for the model and ``README.md`` for a quickstart.
"""

from ._version import __version__
from .config import dump_config, load_config, shipped_configs
from .controllers import (
    TorqueController,
    controllers_from_config,
    fixed_gain_controller,
    scheduled_controller,
)
from .design.lqr import LQRSweep, lqr_gains, lqr_sweep
from .design.schedule import ScheduleDesign, ScheduleFit, exact_N2, fit_schedule, schedule_design
from .element import (
    ElementGeometry,
    ElementMetrics,
    ElementProfile,
    ForceCurve,
    element_geometry,
    element_metrics,
    element_profile,
)
from .exceptions import (
    ConfigError,
    DesignError,
    NseaError,
    ProfileRangeError,
    SimulationError,
)
from .experiments import (
    StepStudy,
    TrackingStudy,
    TransparencyStudy,
    step_study,
    tracking_study,
    transparency_study,
)
from .metrics import StepMetrics, bandwidth, fundamental, step_metrics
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
    MeasuredFit,
    PolynomialProfile,
    Profile,
    SinhProfile,
    TableProfile,
    fit_measured_profile,
    profile_from_config,
)
from .report import STUDIES, Report, ReportTable, StudyOutcome, build_report, write_report
from .simulate import (
    SimulationResult,
    SineSignal,
    SineVelocityMotion,
    StepSignal,
    simulate,
)

__all__ = [
    "STUDIES",
    "ActuatorParams",
    "Config",
    "ConfigError",
    "ControllerParams",
    "DesignError",
    "ElementGeometry",
    "ElementMetrics",
    "ElementParams",
    "ElementProfile",
    "ForceCurve",
    "LQRParams",
    "LQRSweep",
    "MeasuredFit",
    "NseaError",
    "PolynomialProfile",
    "Profile",
    "ProfileParams",
    "ProfileRangeError",
    "Report",
    "ReportTable",
    "ScheduleDesign",
    "ScheduleFit",
    "ScheduleParams",
    "SimulationError",
    "SimulationParams",
    "SimulationResult",
    "SineSignal",
    "SineVelocityMotion",
    "SinhProfile",
    "StepMetrics",
    "StepParams",
    "StepSignal",
    "StepStudy",
    "StudyOutcome",
    "TableProfile",
    "TorqueController",
    "TrackingParams",
    "TrackingStudy",
    "TransparencyParams",
    "TransparencyStudy",
    "__version__",
    "bandwidth",
    "build_report",
    "controllers_from_config",
    "dump_config",
    "element_geometry",
    "element_metrics",
    "element_profile",
    "exact_N2",
    "fit_measured_profile",
    "fit_schedule",
    "fixed_gain_controller",
    "fundamental",
    "linear_plant",
    "load_config",
    "lqr_gains",
    "lqr_sweep",
    "nonlinear_iosystem",
    "nonlinear_rhs",
    "profile_from_config",
    "schedule_design",
    "scheduled_controller",
    "shipped_configs",
    "simulate",
    "step_metrics",
    "step_study",
    "tracking_study",
    "transparency_study",
    "write_report",
]
