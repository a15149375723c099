"""nsea-control: design and verification of progressive series-elastic actuators.

Magnet spring design, gain-scheduled LQR torque control, gain-table export, and non-linear
simulation studies. See ``SPEC.md`` for the model and ``README.md`` for a quickstart.

The names below are re-exported from their modules and imported on first use (PEP 562), so
that ``import nsea_control`` stays fast (python-control, numba, scipy.signal and matplotlib,
which the numerics need, take seconds to import): ``nsea_control.load_config`` imports
:mod:`nsea_control.config` only.
"""

from __future__ import annotations

import types
from typing import TYPE_CHECKING, Any

from ._lazy import lazy_exports
from ._version import __version__

_EXPORTS: dict[str, str] = {
    # build
    "actuator_model": "build",
    "controllers_from_config": "build",
    "discrete_schedule_design": "build",
    "discrete_scheduled_controller": "build",
    "dob_controller": "build",
    "fixed_gain_controller": "build",
    "pid_controller": "build",
    "plant_profile": "build",
    "profile_from_config": "build",
    "schedule_design": "build",
    "scheduled_controller": "build",
    # config
    "dump_config": "config",
    "load_config": "config",
    "shipped_configs": "config",
    # controllers
    "Controller": "controllers",
    "DisturbanceObserver": "controllers",
    "FixedGainLQR": "controllers",
    "GainScheduledLQR": "controllers",
    "PIDFeedForward": "controllers",
    "Sampled": "controllers",
    # design.lqr
    "LQRSweep": "design.lqr",
    "lqr_gains": "design.lqr",
    "lqr_sweep": "design.lqr",
    # design.schedule
    "ScheduleDesign": "design.schedule",
    "ScheduleFit": "design.schedule",
    "exact_N2": "design.schedule",
    "fit_schedule": "design.schedule",
    # element
    "ElementGeometry": "element",
    "ElementMetrics": "element",
    "ElementProfile": "element",
    "ForceCurve": "element",
    "element_geometry": "element",
    "element_metrics": "element",
    "element_profile": "element",
    # exceptions
    "ConfigError": "exceptions",
    "DesignError": "exceptions",
    "NseaError": "exceptions",
    "ProfileRangeError": "exceptions",
    "SimulationError": "exceptions",
    # experiments
    "StepStudy": "experiments",
    "TrackingStudy": "experiments",
    "TransparencyStudy": "experiments",
    "step_study": "experiments",
    "tracking_study": "experiments",
    "transparency_study": "experiments",
    # metrics
    "StepMetrics": "metrics",
    "bandwidth": "metrics",
    "fundamental": "metrics",
    "step_metrics": "metrics",
    # model
    "ActuatorModel": "model",
    # params
    "ActuatorParams": "params",
    "Config": "params",
    "ControllerParams": "params",
    "ElementParams": "params",
    "LQRParams": "params",
    "ProfileParams": "params",
    "ScheduleParams": "params",
    "SimulationParams": "params",
    "StepParams": "params",
    "TrackingParams": "params",
    "TransparencyParams": "params",
    # plant
    "linear_plant": "plant",
    # profile
    "MeasuredFit": "profile",
    "PolynomialProfile": "profile",
    "Profile": "profile",
    "SinhProfile": "profile",
    "TableProfile": "profile",
    "fit_measured_profile": "profile",
    # report
    "STUDIES": "report",
    "Report": "report",
    "ReportTable": "report",
    "StudyOutcome": "report",
    "build_report": "report",
    "write_report": "report",
    # sim
    "SimulationResult": "sim",
    "SineSignal": "sim",
    "SineVelocityMotion": "sim",
    "StepSignal": "sim",
    "simulate": "sim",
}
"""Public name -> module of the package that defines it."""

__all__ = [
    "STUDIES",
    "ActuatorModel",
    "ActuatorParams",
    "Config",
    "ConfigError",
    "Controller",
    "ControllerParams",
    "DesignError",
    "DisturbanceObserver",
    "ElementGeometry",
    "ElementMetrics",
    "ElementParams",
    "ElementProfile",
    "FixedGainLQR",
    "ForceCurve",
    "GainScheduledLQR",
    "LQRParams",
    "LQRSweep",
    "MeasuredFit",
    "NseaError",
    "PIDFeedForward",
    "PolynomialProfile",
    "Profile",
    "ProfileParams",
    "ProfileRangeError",
    "Report",
    "ReportTable",
    "Sampled",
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
    "TrackingParams",
    "TrackingStudy",
    "TransparencyParams",
    "TransparencyStudy",
    "__version__",
    "actuator_model",
    "bandwidth",
    "build_report",
    "controllers_from_config",
    "discrete_schedule_design",
    "discrete_scheduled_controller",
    "dob_controller",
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
    "pid_controller",
    "plant_profile",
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
"""Every public name: the keys of ``_EXPORTS`` and ``__version__`` (a test checks they agree)."""


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)


class _Package(types.ModuleType):
    """Keeps an exported function when a submodule of the same name is imported.

    ``nsea_control.simulate`` is the function of :mod:`nsea_control.sim`; a submodule of the
    same name as an export would otherwise rebind the attribute to the module when imported.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if (
            isinstance(value, types.ModuleType)
            and name in _EXPORTS
            and value.__name__ == f"{__name__}.{name}"
        ):
            return
        super().__setattr__(name, value)


import sys as _sys  # noqa: E402

_sys.modules[__name__].__class__ = _Package
del _sys

if TYPE_CHECKING:  # pragma: no cover
    from .build import (
        actuator_model,
        controllers_from_config,
        discrete_schedule_design,
        discrete_scheduled_controller,
        dob_controller,
        fixed_gain_controller,
        pid_controller,
        plant_profile,
        profile_from_config,
        schedule_design,
        scheduled_controller,
    )
    from .config import dump_config, load_config, shipped_configs
    from .controllers import (
        Controller,
        DisturbanceObserver,
        FixedGainLQR,
        GainScheduledLQR,
        PIDFeedForward,
        Sampled,
    )
    from .design.lqr import LQRSweep, lqr_gains, lqr_sweep
    from .design.schedule import ScheduleDesign, ScheduleFit, exact_N2, fit_schedule
    from .element import (
        ElementGeometry,
        ElementMetrics,
        ElementProfile,
        ForceCurve,
        element_geometry,
        element_metrics,
        element_profile,
    )
    from .exceptions import ConfigError, DesignError, NseaError, ProfileRangeError, SimulationError
    from .experiments import (
        StepStudy,
        TrackingStudy,
        TransparencyStudy,
        step_study,
        tracking_study,
        transparency_study,
    )
    from .metrics import StepMetrics, bandwidth, fundamental, step_metrics
    from .model import ActuatorModel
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
    from .plant import linear_plant
    from .profile import (
        MeasuredFit,
        PolynomialProfile,
        Profile,
        SinhProfile,
        TableProfile,
        fit_measured_profile,
    )
    from .report import STUDIES, Report, ReportTable, StudyOutcome, build_report, write_report
    from .sim import SimulationResult, SineSignal, SineVelocityMotion, StepSignal, simulate
