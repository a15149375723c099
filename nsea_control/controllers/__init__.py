"""Torque controllers as objects behind one protocol (:class:`Controller`).

Gain-scheduled LQR (exact, fit and lookup-table laws), fixed-gain LQR at any stiffness, PID with
feed-forward and a motor-side disturbance observer, each continuous or sampled
(:class:`Sampled`: rate, filtered torque-rate difference, zero-order hold), each with a current
limit. Build them from a config with :mod:`nsea_control.build`.
"""

from .base import CONTROLLER_INPUTS, Controller
from .dob import DisturbanceObserver
from .lqr import LAWS, FixedGainLQR, GainScheduledLQR
from .pid import PIDFeedForward
from .sampled import Sampled

__all__ = [
    "CONTROLLER_INPUTS",
    "CONTROLLER_NAMES",
    "LAWS",
    "Controller",
    "DisturbanceObserver",
    "FixedGainLQR",
    "GainScheduledLQR",
    "PIDFeedForward",
    "Sampled",
]

CONTROLLER_NAMES = ("gs", "low", "high")
"""Names of the controllers the studies compare: gain-scheduled, fixed at k_low, fixed at k_high."""
