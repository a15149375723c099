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
CH_VOLTAGE = 9
N_CH = 10

CHANNELS = ("tau", "tau_ref", "current", "alpha", "tau_error", "command", "q", "q_dot", "omega",
            "voltage")  # fmt: skip
"""Channel names in code order: spring torque, reference [Nm], winding current [A], deflection
[rad], torque error ``tau - tau_ref`` [Nm], current command [A], output angle [rad] and rate
[rad/s], motor speed [rad/s], winding voltage [V] (NaN for an ideal current source)."""
CHANNEL_UNITS = ("Nm", "Nm", "A", "rad", "Nm", "A", "rad", "rad/s", "rad/s", "V")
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
