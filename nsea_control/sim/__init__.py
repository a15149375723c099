"""The batch simulator: the compiled RK4 integrator over scenarios, the scipy reference, the
step guard, online figures and the run signals."""

from .guard import RK4_STABLE_STEP, StepSizeError, fastest_pole
from .result import SimulationResult
from .signals import (
    FixedMotion,
    PiecewiseConstant,
    Signal,
    SineSignal,
    SineVelocityMotion,
    StepSignal,
    TableSignal,
)
from .simulate import DEFAULT_RECORD, METHODS, FundamentalSpec, StepSpec, simulate

__all__ = [
    "DEFAULT_RECORD",
    "METHODS",
    "RK4_STABLE_STEP",
    "FixedMotion",
    "FundamentalSpec",
    "PiecewiseConstant",
    "Signal",
    "SimulationResult",
    "SineSignal",
    "SineVelocityMotion",
    "StepSignal",
    "StepSizeError",
    "StepSpec",
    "TableSignal",
    "fastest_pole",
    "simulate",
]
