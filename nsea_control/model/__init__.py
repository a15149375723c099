"""The actuator model: components (motor and drive, friction, gearbox, spring, output side,
sensors) composed into one state layout and one compiled right-hand side."""

from .actuator import INPUT_NAMES, OUTPUT_NAMES, SENSED_NAMES, ActuatorModel, plant_rhs
from .blob import Blob
from .friction import StribeckFriction, ViscousFriction
from .gearbox import Gearbox
from .motor import CurrentLoopDrive, IdealCurrentSource, Motor
from .output import FixedOutput, ImposedMotion, Load
from .sensors import ExactSensing, Sensors
from .spring import SpringData, spring_data

__all__ = [
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "SENSED_NAMES",
    "ActuatorModel",
    "Blob",
    "CurrentLoopDrive",
    "ExactSensing",
    "FixedOutput",
    "Gearbox",
    "IdealCurrentSource",
    "ImposedMotion",
    "Load",
    "Motor",
    "Sensors",
    "SpringData",
    "StribeckFriction",
    "ViscousFriction",
    "plant_rhs",
    "spring_data",
]
