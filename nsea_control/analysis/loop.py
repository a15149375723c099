"""Linearised closed loops of any model order, built with python-control.

The plant's small-signal model comes from :meth:`~nsea_control.model.ActuatorModel.linearize`
and the controller's from :meth:`~nsea_control.controllers.Controller.linearize` (both from the
compiled code that the simulator runs), linearised at the loop's rest state at a torque; they
are joined by name with ``control.interconnect`` (the plant's sensed outputs ``y_*`` feed the
controller, its command ``u`` the plant). A sampled controller closes the loop in discrete time
around the plant discretised with ``control.c2d(..., "zoh")`` at its period, optionally with a
computation delay of whole samples. Poles are ``StateSpace.poles()``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from ..controllers import Controller
from ..model import SENSED_NAMES, ActuatorModel
from ..model.layout import N_W, W_QD
from ..sim.equilibrium import equilibrium_state

__all__ = [
    "OperatingPoint",
    "bandwidth_rad_s",
    "closed_loop",
    "frequency_response",
    "loop_poles",
    "loop_stable",
    "operating_point",
    "sampled_closed_loop",
]


@dataclass(frozen=True)
class OperatingPoint:
    """The loop at rest at a torque reference."""

    tau_ref: float
    """Torque reference [Nm]."""
    x: np.ndarray
    """Plant state, shape (n_states,)."""
    y: np.ndarray
    """Sensed signals, shape (6,)."""
    u: float
    """Current command [A]."""
    z: np.ndarray
    """Controller states (of its continuous law), shape (n_z,)."""


def _unlimited(controller: Controller) -> Controller:
    """The controller without its current limit: the linearised loop is the unsaturated one
    (saturation alone does not destabilise a stable loop; a saturated linearisation would).
    The model's drive is linearised without its limits likewise
    (:meth:`~nsea_control.model.ActuatorModel.without_limits`)."""
    if controller.current_limit_A == float("inf"):
        return controller
    return controller.with_options(current_limit_A=float("inf"))


def operating_point(model: ActuatorModel, controller: Controller, tau_ref: float):
    """The rest state of the loop at ``tau_ref`` [Nm] (see
    :func:`~nsea_control.sim.equilibrium.equilibrium_state`), current limit ignored."""
    law = _unlimited(controller.continuous)
    model = model.without_limits()
    x = equilibrium_state(model, law, float(tau_ref))
    y = model.outputs(x, exact=True)[1:]  # the encoders linearise to identity
    z = law.initial_state(y, float(tau_ref))
    u, _ = law.output(y, float(tau_ref), z)
    return OperatingPoint(float(tau_ref), x, y, float(u), z)


def _plant(model: ActuatorModel, op: OperatingPoint) -> ct.StateSpace:
    w = np.zeros(N_W)
    w[W_QD] = 0.0
    return model.without_limits().linearize(op.x, op.u, w)


def _q_integrator(dt=0) -> ct.StateSpace:
    if dt:
        return ct.ss([[1.0]], [[dt]], [[1.0]], [[0.0]], dt, inputs="q_dot", outputs="q",
                     name="q_int")  # fmt: skip
    return ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], inputs="q_dot", outputs="q", name="q_int")


def closed_loop(
    model: ActuatorModel,
    controller: Controller,
    tau_op: float,
    *,
    inputs: tuple[str, ...] = ("tau_ref",),
    outputs: tuple[str, ...] = ("tau",),
) -> ct.StateSpace:
    """The continuous loop (the controller's continuous law, without its current limit)
    linearised at rest at ``tau_op``.

    Parameters
    ----------
    inputs : tuple of str
        Among ``"tau_ref"`` [Nm] and ``"q_dot"`` (imposed output velocity [rad/s]; the output
        angle is its integral).
    outputs : tuple of str
        Among ``"tau"`` [Nm], ``"u"`` [A] and the sensed signals.

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import actuator_model, scheduled_controller
    >>> cfg = Config()
    >>> cl = closed_loop(actuator_model(cfg), scheduled_controller(cfg), 5.0)
    >>> round(float(ct.dcgain(cl)), 9)
    1.0
    """
    op = operating_point(model, controller, tau_op)
    law = _unlimited(controller.continuous)
    systems = [_plant(model, op), law.linearize(op.y, op.tau_ref, op.z)]
    if "q_dot" in inputs:
        systems.append(_q_integrator())
    return ct.interconnect(systems, inplist=list(inputs), outlist=list(outputs),
                           inputs=list(inputs), outputs=list(outputs), check_unused=False,
                           name=f"{controller.name}_loop")  # fmt: skip


def sampled_closed_loop(
    model: ActuatorModel,
    controller: Controller,
    tau_op: float,
    *,
    delay_samples: int = 0,
    inputs: tuple[str, ...] = ("tau_ref",),
    outputs: tuple[str, ...] = ("tau",),
) -> ct.StateSpace:
    """The sampled loop at rest at ``tau_op``: ZOH plant, discrete controller, delay.

    Parameters
    ----------
    controller : Controller
        A sampled controller (its period is the loop's ``dt``).
    delay_samples : int
        Whole samples between a sample and the command it produces taking effect.

    The model's sensors delay every reading by their ``delay_samples`` (a delay line on each
    sensed signal between the plant and the controller; the reference is not delayed); their
    encoders linearise to identity and their noise is zero-mean.
    """
    op = operating_point(model, controller, tau_op)
    controller = _unlimited(controller)
    Ts = 1.0 / controller.rate_hz
    plant = ct.c2d(_plant(model, op), Ts, "zoh")
    y0 = op.y
    z0 = controller.initial_state(y0, op.tau_ref)
    ctrl = controller.linearize(y0, op.tau_ref, z0)
    systems = [plant, ctrl]
    n_read = getattr(model.sensors, "delay_samples", 0)
    if n_read:
        systems.append(_reading_delay(plant, n_read, Ts))
    if delay_samples:
        ctrl.output_labels = ["u_cmd"]
        delay = ct.ss(np.eye(delay_samples, k=-1), np.eye(delay_samples, 1),
                      np.eye(1, delay_samples, delay_samples - 1), [[0.0]], Ts,
                      inputs="u_cmd", outputs="u", name="delay")  # fmt: skip
        systems.append(delay)
    if "q_dot" in inputs:
        systems.append(_q_integrator(Ts))
    return ct.interconnect(systems, inplist=list(inputs), outlist=list(outputs),
                           inputs=list(inputs), outputs=list(outputs), check_unused=False,
                           name=f"{controller.name}_sampled_loop")  # fmt: skip


def _reading_delay(plant: ct.StateSpace, n: int, Ts: float) -> ct.StateSpace:
    """``n`` samples of delay on every sensed signal: the plant's sensed outputs are renamed
    ``<name>_now`` and the block outputs them ``n`` samples later under their own names."""
    m = len(SENSED_NAMES)
    plant.output_labels = [lab if lab not in SENSED_NAMES else f"{lab}_now"
                           for lab in plant.output_labels]  # fmt: skip
    eye = np.eye(m)
    A = np.kron(np.eye(n, k=-1), eye)
    B = np.kron(np.eye(n, 1), eye)
    C = np.kron(np.eye(1, n, n - 1), eye)
    return ct.ss(A, B, C, np.zeros((m, m)), Ts, inputs=[f"{s}_now" for s in SENSED_NAMES],
                 outputs=list(SENSED_NAMES), name="reading_delay")  # fmt: skip


def loop_poles(model: ActuatorModel, controller: Controller, tau_op: float) -> np.ndarray:
    """Poles of the linearised loop (continuous [1/s], or discrete for a sampled controller)."""
    if controller.sampled:
        return sampled_closed_loop(model, controller, tau_op).poles()
    return closed_loop(model, controller, tau_op).poles()


def loop_stable(model: ActuatorModel, controller: Controller, tau_op: float) -> bool:
    """Whether the loop linearised at rest at ``tau_op`` [Nm] is asymptotically stable.

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.build import actuator_model, scheduled_controller
    >>> cfg = Config()
    >>> m, gs = actuator_model(cfg), scheduled_controller(cfg)
    >>> loop_stable(m, gs, 5.0), loop_stable(m, gs.sampled_at(20.0), 5.0)
    (True, False)
    """
    p = loop_poles(model, controller, tau_op)
    if controller.sampled:
        return bool(np.all(np.abs(p) < 1.0))
    return bool(np.all(p.real < 0.0))


def frequency_response(sys: ct.StateSpace, omega) -> np.ndarray:
    """``G(j omega)`` of a SISO continuous state-space model, vectorised over ``omega`` [rad/s].

    The same numbers as ``control.frequency_response(sys, omega).complex`` (a test holds them
    together), evaluated as ``C (j omega I - A)^-1 B + D`` in one batched solve.

    Returns
    -------
    ndarray, shape (len(omega),), complex
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    if A.shape[0] == 0:
        return np.full(w.size, D[0, 0], dtype=complex)
    M = 1j * w[:, None, None] * np.eye(A.shape[0])[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B[None, :, :1], (w.size, A.shape[0], 1)))
    return (C[:1] @ X)[:, 0, 0] + D[0, 0]


def bandwidth_rad_s(sys: ct.StateSpace, dbdrop: float = -3.0) -> float:
    """First frequency [rad/s] where the gain falls ``dbdrop`` dB below the DC gain (as
    ``control.bandwidth``; NaN for an infinite DC gain, ``inf`` if it never falls)."""
    from scipy.optimize import brentq

    dc = abs(complex(frequency_response(sys, [0.0])[0]))
    if not np.isfinite(dc):
        return float("nan")
    target = dc * 10 ** (dbdrop / 20)
    w = np.geomspace(1e-3, 1e7, 601)
    drop = np.flatnonzero(np.abs(frequency_response(sys, w)) < target)
    if drop.size == 0:
        return float("inf")
    i = int(drop[0])
    lo = w[i - 1] if i else 0.0

    def f(x):
        return abs(complex(frequency_response(sys, [x])[0])) - target

    return float(brentq(f, lo, w[i], xtol=1e-12, rtol=1e-14))
