"""The controllers of a config that ``nsea codegen`` and ``nsea sil`` generate."""

from __future__ import annotations

from ..build import (
    controller_from_name,
    discrete_scheduled_controller,
    dob_controller,
    pid_controller,
    scheduled_controller,
)
from ..controllers import Controller
from ..exceptions import ConfigError
from ..params import Config
from .c_source import Encoders
from .names import CODEGEN_CONTROLLERS

__all__ = ["CODEGEN_CONTROLLERS", "config_encoders", "target_controller"]


def target_controller(config: Config, name: str, *, law: str | None = None) -> Controller:
    """The sampled controller ``name`` of ``config`` (at ``[controller] rate_hz``).

    Raises
    ------
    ConfigError
        An unknown name (the allowed ones listed), a rate the loop cannot run at.
    """
    if name == "gs":
        return scheduled_controller(config, law=law, sampled=True)
    if name in ("low", "high"):
        return controller_from_name(config, name, sampled=True)
    if name == "gs_d":
        return discrete_scheduled_controller(config, law=law)
    if name == "pid":
        return pid_controller(config, sampled=True)
    if name == "dob":
        return dob_controller(config, sampled=True)
    raise ConfigError("--controller", f"{name!r} has no C form", ", ".join(CODEGEN_CONTROLLERS),
                      "argument")  # fmt: skip


def config_encoders(config: Config) -> Encoders | None:
    """The encoders of ``[sensors]`` when both are given (the deflection from counts)."""
    s = config.sensors
    if s.motor_cpr and s.output_cpr:
        return Encoders(int(s.motor_cpr), int(s.output_cpr), float(config.actuator.n))
    return None
