"""The actuator model: linear torque dynamics (eq 8) and non-linear motor dynamics (eq 7).

Linear model at fixed stiffness ``k`` [Nm/rad], state ``x = [tau, tau_dot]`` [Nm, Nm/s]::

    A = [[0, 1], [-k/(I_m n^2), -R_m/I_m]],   B = [[0], [k g/(I_m n)]]

with ``g = g_m`` for current input [A] and ``g = 1`` for motor-torque input [Nm].

Non-linear model, state ``x = [theta, omega]`` (motor angle [rad] and speed [rad/s]), imposed
output angle ``q`` [rad], deflection ``alpha = theta/n - q``::

    I_m omega' = g_m i - tau(alpha)/n - R_m omega
"""

from __future__ import annotations

import control as ct
import numpy as np

from .params import ActuatorParams
from .profile import Profile

__all__ = [
    "linear_coefficients",
    "linear_plant",
    "nonlinear_iosystem",
    "nonlinear_rhs",
]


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


def nonlinear_rhs(
    x: np.ndarray, i: np.ndarray, q: np.ndarray, *, actuator: ActuatorParams, profile: Profile
) -> np.ndarray:
    """Right-hand side of eq 7 over a batch.

    Parameters
    ----------
    x : ndarray, shape (..., 2)
        Motor angle ``theta`` [rad] and speed ``omega`` [rad/s].
    i : ndarray, shape (...)
        Motor current [A].
    q : ndarray, shape (...)
        Imposed output angle [rad].
    actuator : ActuatorParams
    profile : Profile
        Element profile; evaluated with ``extrapolate=True`` (the caller flags the range).

    Returns
    -------
    ndarray, shape (..., 2)
        ``[omega, omega_dot]`` [rad/s, rad/s^2].
    """
    theta, omega = x[..., 0], x[..., 1]
    alpha = theta / actuator.n - q
    tau = profile.tau(alpha, extrapolate=True)
    omega_dot = (actuator.g_m * i - tau / actuator.n - actuator.R_m * omega) / actuator.I_m
    return np.stack([omega, omega_dot], axis=-1)


def nonlinear_iosystem(actuator: ActuatorParams, profile: Profile) -> ct.NonlinearIOSystem:
    """Eq 7 as a python-control ``NonlinearIOSystem``.

    Inputs ``i`` [A] and ``q`` [rad]; states ``theta`` [rad], ``omega`` [rad/s]; outputs
    ``tau`` [Nm] (element torque) and ``alpha`` [rad] (deflection).
    """

    def updfcn(t, x, u, params):
        return nonlinear_rhs(np.asarray(x), u[0], u[1], actuator=actuator, profile=profile)

    def outfcn(t, x, u, params):
        alpha = x[0] / actuator.n - u[1]
        return np.array([float(profile.tau(alpha, extrapolate=True)), alpha])

    return ct.nlsys(
        updfcn,
        outfcn,
        inputs=["i", "q"],
        states=["theta", "omega"],
        outputs=["tau", "alpha"],
        name="nsea",
    )
