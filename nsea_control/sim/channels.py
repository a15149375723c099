"""Signals a run can record or analyse, by channel code (the same codes in the compiled kernel)."""

from __future__ import annotations

__all__ = ["CHANNELS", "CHANNEL_UNITS", "N_CH", "channel_codes"]

CH_TAU = 0
CH_TAU_REF = 1
CH_CURRENT = 2
CH_ALPHA = 3
CH_TAU_ERROR = 4
CH_COMMAND = 5
CH_Q = 6
CH_Q_DOT = 7
CH_OMEGA = 8
CH_TAU_SENSED = 9
CH_ALPHA_SENSED = 10
CH_VOLTAGE = 11
N_CH = 12

CHANNELS = ("tau", "tau_ref", "current", "alpha", "tau_error", "command", "q", "q_dot", "omega",
            "tau_sensed", "alpha_sensed", "voltage")  # fmt: skip
"""Channel names in code order: spring torque, reference [Nm], winding current [A], deflection
[rad], torque error ``tau - tau_ref`` [Nm], current command [A], output angle [rad] and rate
[rad/s], motor speed [rad/s] (all physical), then what the controller read: the torque [Nm]
(a sampled controller's reading at its last sample, sensor noise and delay included; a
continuous one's estimate from the sensed deflection) and the sensed deflection [rad] (the
encoders' ``theta_enc/n - q_enc``; under exact sensing the readings are the belief of the
controller at the physical deflection), and the winding voltage [V] (NaN for an ideal current
source)."""
CHANNEL_UNITS = ("Nm", "Nm", "A", "rad", "Nm", "A", "rad", "rad/s", "rad/s", "Nm", "rad", "V")
"""Unit of each channel."""


def channel_codes(names) -> list[int]:
    """Codes of channel names.

    Examples
    --------
    >>> channel_codes(["tau", "current"])
    [0, 2]
    """
    from ..exceptions import SimulationError

    out = []
    for name in names:
        if name not in CHANNELS:
            raise SimulationError(f"unknown channel {name!r} (allowed: {', '.join(CHANNELS)})")
        out.append(CHANNELS.index(name))
    return out
