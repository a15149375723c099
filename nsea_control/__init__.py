"""nsea-control: design and verification of progressive series-elastic actuators.

Magnet spring design, gain-scheduled LQR torque control, gain-table export, and non-linear
simulation studies. See ``SPEC.md`` for the model and ``README.md`` for a quickstart.

The names below are imported on first use, so that ``import nsea_control`` stays fast (the
compiled simulator and python-control load only when a study needs them).
"""

from __future__ import annotations

import importlib
from typing import Any

from ._version import __version__  # noqa: F401  (in __all__)

_EXPORTS = {
    ".config": ("dump_config", "load_config", "shipped_configs"),
    ".controllers": (
        "Controller",
        "DisturbanceObserver",
        "FixedGainLQR",
        "GainScheduledLQR",
        "PIDFeedForward",
        "Sampled",
    ),
    ".build": (
        "actuator_model",
        "controllers_from_config",
        "dob_controller",
        "fixed_gain_controller",
        "pid_controller",
        "scheduled_controller",
    ),
    ".element": (
        "ElementGeometry",
        "ElementMetrics",
        "ElementProfile",
        "ForceCurve",
        "element_geometry",
        "element_metrics",
        "element_profile",
    ),
    ".exceptions": (
        "ConfigError",
        "DesignError",
        "NseaError",
        "ProfileRangeError",
        "SimulationError",
    ),
    ".experiments": (
        "StepStudy",
        "TrackingStudy",
        "TransparencyStudy",
        "step_study",
        "tracking_study",
        "transparency_study",
    ),
    ".design.lqr": ("LQRSweep", "lqr_gains", "lqr_sweep"),
    ".design.schedule": (
        "ScheduleDesign",
        "ScheduleFit",
        "exact_N2",
        "fit_schedule",
        "schedule_design",
    ),
    ".metrics": ("StepMetrics", "bandwidth", "fundamental", "step_metrics"),
    ".model": ("ActuatorModel",),
    ".params": (
        "ActuatorParams",
        "Config",
        "ControllerParams",
        "ElementParams",
        "LQRParams",
        "ProfileParams",
        "ScheduleParams",
        "SimulationParams",
        "StepParams",
        "TrackingParams",
        "TransparencyParams",
    ),
    ".plant": ("linear_plant",),
    ".profile": (
        "MeasuredFit",
        "PolynomialProfile",
        "Profile",
        "SinhProfile",
        "TableProfile",
        "fit_measured_profile",
        "profile_from_config",
    ),
    ".report": (
        "STUDIES",
        "Report",
        "ReportTable",
        "StudyOutcome",
        "build_report",
        "write_report",
    ),
    ".sim": (
        "SimulationResult",
        "SineSignal",
        "SineVelocityMotion",
        "StepSignal",
        "simulate",
    ),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(["__version__", *_WHERE])


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'nsea_control' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
