"""The design model of the LQR: linear torque dynamics at a fixed stiffness (eq 8).

State ``x = [tau, tau_dot]`` [Nm, Nm/s] at fixed stiffness ``k`` [Nm/rad]::

    A = [[0, 1], [-k/(I_m n^2), -R_m/I_m]],   B = [[0], [k g/(I_m n)]]

with ``g = g_m`` for current input [A] and ``g = 1`` for motor-torque input [Nm]. It is the
small-signal form of the non-linear actuator (:mod:`nsea_control.model`, whose right-hand side
is the only one the simulator and the analysis evaluate) at rest at a deflection where
``k(alpha) = k``, in torque coordinates; ``tests/test_model.py`` holds the two together.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .exceptions import ConfigError
from .params import ActuatorParams

if TYPE_CHECKING:  # python-control (2 s to import, scipy.signal with it) only where used
    import control as ct

__all__ = ["linear_coefficients", "linear_plant"]


def linear_coefficients(
    actuator: ActuatorParams, k: np.ndarray | float, *, input: str | None = None
) -> tuple[np.ndarray, float, np.ndarray]:
    """Entries ``(a, c, b)`` of eq 8: ``A = [[0, 1], [-a, -c]]``, ``B = [[0], [b]]``.

    Parameters
    ----------
    actuator : ActuatorParams
    k : float or ndarray
        Stiffness [Nm/rad], any shape.
    input : {"current", "torque"}, optional
        Control input; default ``actuator.input``.

    Returns
    -------
    a : ndarray
        ``k/(I_m n^2)`` [1/s^2], shape of ``k``.
    c : float
        ``R_m/I_m`` [1/s].
    b : ndarray
        ``k g/(I_m n)`` [Nm/(s^2 unit)], shape of ``k``.
    """
    k = np.asarray(k, dtype=float)
    g = actuator.g_m if (input or actuator.input) == "current" else 1.0
    a = k / (actuator.I_m * actuator.n**2)
    b = k * g / (actuator.I_m * actuator.n)
    return a, actuator.R_m / actuator.I_m, b


def linear_plant(actuator: ActuatorParams, k: float, *, input: str | None = None) -> ct.StateSpace:
    """Linear torque model (eq 8) at stiffness ``k`` as a python-control ``StateSpace``.

    Parameters
    ----------
    actuator : ActuatorParams
    k : float
        Stiffness [Nm/rad], > 0.
    input : {"current", "torque"}, optional
        Control input; default ``actuator.input``.

    Raises
    ------
    ConfigError
        For ``k <= 0``, NaN or infinite (a spring with no stiffness has no torque dynamics).

    Returns
    -------
    control.StateSpace
        States and outputs ``tau`` [Nm], ``tau_dot`` [Nm/s] (C = I); input ``i`` [A] or
        ``tau_m`` [Nm].

    Examples
    --------
    >>> sys = linear_plant(ActuatorParams(), 30.0)
    >>> sys.input_labels, sys.output_labels
    (['i'], ['tau', 'tau_dot'])
    """
    import control as ct

    k = float(k)
    if not k > 0 or math.isinf(k):
        raise ConfigError("k", f"{k!r} is not positive and finite", "0 < k < inf [Nm/rad]",
                          "argument")  # fmt: skip
    input = input or actuator.input
    a, c, b = linear_coefficients(actuator, k, input=input)
    A = np.array([[0.0, 1.0], [-float(a), -c]])
    B = np.array([[0.0], [float(b)]])
    return ct.ss(
        A,
        B,
        np.eye(2),
        np.zeros((2, 1)),
        states=["tau", "tau_dot"],
        outputs=["tau", "tau_dot"],
        inputs=["i" if input == "current" else "tau_m"],
        name="sea_k" + f"{k:g}".replace(".", "p").replace("-", "m"),
    )
