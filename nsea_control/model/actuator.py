"""The actuator model: components composed into one state layout and one right-hand side.

:class:`ActuatorModel` holds the components (motor with its drive, friction, gearbox, spring,
output side, sensors). :func:`plant_rhs` is the ONE right-hand side of the composition, compiled;
the batch integrator, the scipy reference, the linearisation (:meth:`ActuatorModel.linearize`),
the equilibrium solver and the integrator's step guard all evaluate it. The paper's plant is the
default composition (:meth:`ActuatorModel.paper`): eq 7 with an ideal current source, viscous
friction, a rigid gearbox, fixed or imposed output and exact sensing::

    delta' = omega - n q'                      (delta = theta - n q, alpha = delta / n)
    I_m omega' = g_m i - tau(alpha)/n - R_m omega

Components beyond the paper, each off by default: Coulomb and Stribeck friction
(:class:`~nsea_control.model.friction.StribeckFriction`), a load on the output
(:class:`~nsea_control.model.output.Load`, which adds the states ``q``, ``q_dot``), gearbox
efficiency and backlash (:class:`~nsea_control.model.gearbox.Gearbox`).

State layout, exogenous inputs and sensed signals: :mod:`nsea_control.model.layout`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from .._jit import (
    ROW56,
    njit,
    njit_inline,
    padded_tuple,
    row_tuple,
    state_template,
    tables_address,
    tuple_setitem,
    zeros_like,
)
from ..params import ActuatorParams
from ..profile import Profile
from . import friction, gearbox, motor, output, sensors
from .blob import Blob
from .friction import StribeckFriction, ViscousFriction
from .gearbox import Gearbox
from .jacobian import jacobian
from .layout import (
    N_PF,
    N_W,
    N_Y,
    PF_ALPHA_MAX,
    PF_ALPHA_MIN,
    PF_N_X,
    PF_SPRING,
    PF_SPRING_C0,
    PF_SPRING_C1,
    PF_SPRING_C2,
    PF_SPRING_LEN,
    PF_SPRING_OFF,
    PF_X_I,
    STATE_NAMES,
    STATE_UNITS,
    X_DELTA,
    X_OMEGA,
)
from .motor import CurrentLoopDrive, IdealCurrentSource, Motor
from .output import FixedOutput, ImposedMotion, Load
from .sensors import ExactSensing, Sensors, exact_rows
from .spring import pack_spring, spring_data, spring_eval

if TYPE_CHECKING:  # python-control (2 s to import, scipy.signal with it) only where used
    import control as ct

__all__ = [
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "SENSED_NAMES",
    "ActuatorModel",
    "plant_dynamics",
    "plant_eval",
    "plant_rhs",
    "plant_spring",
    "spring_torque",
]

SENSED_NAMES = ("y_alpha", "y_alpha_dot", "y_omega", "y_theta", "y_q", "y_q_dot")
"""Names of the sensed signals, in the order of the ``Y_*`` slots."""
OUTPUT_NAMES = ("tau", *SENSED_NAMES)
"""Outputs of :meth:`ActuatorModel.linearize`: the physical spring torque, then the sensed."""
INPUT_NAMES = ("u", "q", "q_dot")
"""Inputs of :meth:`ActuatorModel.linearize`: current command [A], output angle and rate."""


@njit_inline
def spring_torque(p, blob, alpha):
    """Torque [Nm] and stiffness [Nm/rad] of the plant's spring at deflection ``alpha``."""
    return spring_eval(p[PF_SPRING], p[PF_SPRING_C0], p[PF_SPRING_C1], p[PF_SPRING_C2],
                       p[PF_SPRING_OFF], p[PF_SPRING_LEN], blob, alpha)  # fmt: skip


@njit_inline
def plant_spring(p, blob, s):
    """The spring's ``(tau [Nm], k [Nm/rad])`` at the state ``s`` (the first half of
    :func:`plant_rhs`, shared with a controller that believes the same spring)."""
    return spring_torque(p, blob, gearbox.spring_deflection(p, s[X_DELTA]))


@njit_inline
def plant_dynamics(p, s, u, q_dot, spring, held):
    """``(ds, i, v)`` for the command ``u`` [A] given the spring's ``(tau, k)`` at ``s`` (the
    second half of :func:`plant_rhs`); ``q_dot`` is the output's rate
    (:func:`~nsea_control.model.output.output_motion`); ``held = (sampled, v)``: the current
    loop's held voltage [V] when it is sampled (:func:`~nsea_control.model.motor.drive_rates`).
    ``i`` is the winding current [A], ``v`` the winding voltage [V] (NaN for an ideal current
    source)."""
    tau = spring[0]
    i = motor.drive_current(p, s, u)
    omega = s[X_OMEGA]
    tau_f = friction.friction_torque(p, omega)
    ds = zeros_like(s)
    ds = tuple_setitem(ds, X_DELTA, output.relative_rate(p, omega, q_dot))
    ds = tuple_setitem(ds, X_OMEGA, motor.rotor_acceleration(
        p, i, gearbox.reflected_torque(p, tau, omega), tau_f))  # fmt: skip
    ds, v = motor.drive_rates(p, s, ds, u, omega, held)
    return output.output_rates(p, s, ds, tau), i, v


@njit_inline
def plant_rhs(p, blob, s, u, q, q_dot):
    """Derivative of the stacked state ``s`` (plant entries; the controller's are zero) for the
    current command ``u`` [A] with the output at ``q``, ``q_dot`` (the motion signal; a load's
    own states replace it); a current loop runs in continuous time.

    ``p`` is the plant's parameter row as a tuple (:meth:`ActuatorModel.pack`). Returns
    ``(ds, tau [Nm], k [Nm/rad], i [A])``: the spring torque and stiffness and the winding
    current.
    """
    q, q_dot = output.output_motion(p, s, q, q_dot)
    spring = plant_spring(p, blob, s)
    ds, i, _ = plant_dynamics(p, s, u, q_dot, spring, (False, 0.0))
    return ds, spring[0], spring[1], i


@njit
def plant_eval(pf, blob, x, u, q, q_dot, template, dx, out):
    """Array form of :func:`plant_rhs` for Python callers: fills ``dx`` (the plant's states) and
    ``out = [tau, *sensed]``."""
    blob = tables_address(blob)
    p = row_tuple(pf, ROW56)
    n = x.size
    s = padded_tuple(x, n, template)
    ds, tau, _, _ = plant_rhs(p, blob, s, u, q, q_dot)
    for j in range(n):
        dx[j] = ds[j]
    q, q_dot = output.output_motion(p, s, q, q_dot)
    y = sensors.sense(p, s, q, q_dot)
    out[0] = tau
    for j in range(len(y)):
        out[1 + j] = y[j]


@dataclass(frozen=True)
class ActuatorModel:
    """An actuator composed of components, with one compiled right-hand side.

    Build the paper's plant with :meth:`paper`; replace a component with :meth:`replace`
    (``model.replace(output=ImposedMotion())``).
    """

    motor: Motor
    """Rotor inertia and torque constant."""
    drive: IdealCurrentSource | CurrentLoopDrive
    """The motor drive."""
    friction: ViscousFriction | StribeckFriction
    """Motor-side friction."""
    gearbox: Gearbox
    """Gear ratio between motor and spring."""
    spring: Profile
    """The elastic element's torque profile (the plant's true spring)."""
    output: FixedOutput | ImposedMotion | Load = field(default_factory=FixedOutput)
    """Output side."""
    sensors: ExactSensing | Sensors = field(default_factory=ExactSensing)
    """What the controller reads (exact, or encoders, torque noise and delay)."""

    @classmethod
    def paper(
        cls, actuator: ActuatorParams, spring: Profile, *, output: str = "fixed"
    ) -> ActuatorModel:
        """The paper's composition (eq 7) for an ``[actuator]`` section and a spring profile.

        Parameters
        ----------
        actuator : ActuatorParams
        spring : Profile
        output : {"fixed", "imposed"}

        Examples
        --------
        >>> from nsea_control.profile import SinhProfile
        >>> m = ActuatorModel.paper(ActuatorParams(), SinhProfile(30.0, 0.0413, 0.17))
        >>> m.state_names, m.n_states
        (('delta', 'omega'), 2)
        """
        return cls(
            motor=Motor(I_m=actuator.I_m, g_m=actuator.g_m),
            drive=IdealCurrentSource(),
            friction=ViscousFriction(R_m=actuator.R_m),
            gearbox=Gearbox(n=actuator.n),
            spring=spring,
            output=ImposedMotion() if output == "imposed" else FixedOutput(),
        )

    def replace(self, **components: Any) -> ActuatorModel:
        """A copy with components replaced."""
        return dataclasses.replace(self, **components)

    def without_limits(self) -> ActuatorModel:
        """The model with its drive's current and voltage limits lifted (the unsaturated loop
        that small-signal analysis and rest states are about)."""
        unlimited = self.drive.unlimited()
        return self if unlimited == self.drive else self.replace(drive=unlimited)

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @property
    def state_names(self) -> tuple[str, ...]:
        """State names, in layout order (the motor side's, a load's ``q``, ``q_dot``, then a
        current loop's ``i``, ``xi``)."""
        return STATE_NAMES + self.output.states + self.drive.states

    @property
    def state_units(self) -> tuple[str, ...]:
        """State units, in layout order."""
        return STATE_UNITS + self.output.units + self.drive.units

    def components(self) -> dict[str, Any]:
        """The components by role."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def describe(self) -> dict[str, Any]:
        """Flat JSON-serialisable description of the composition."""
        out: dict[str, Any] = {}
        for role, comp in self.components().items():
            if role == "spring":
                out[role] = comp.describe()
            else:
                out[role] = {"component": type(comp).__name__, **dataclasses.asdict(comp)}
        return out

    # --- compiled form -----------------------------------------------------------------------
    def pack(self, blob: Blob) -> np.ndarray:
        """Parameter row of this model (floats, :mod:`~nsea_control.model.layout`), its tables
        added to ``blob``."""
        pf = np.zeros(N_PF)
        for role, comp in self.components().items():
            if role != "spring":
                comp.pack(pf)
        d = spring_data(self.spring)
        pack_spring(pf, PF_SPRING, d, blob.add(d.table))
        pf[PF_ALPHA_MIN], pf[PF_ALPHA_MAX] = self.gearbox.input_range(d.alpha_min, d.alpha_max)
        pf[PF_N_X] = self.n_states
        pf[PF_X_I] = len(STATE_NAMES) + len(self.output.states)
        return pf

    @cached_property
    def _packed(self) -> tuple[np.ndarray, np.ndarray]:
        blob = Blob()
        pf = self.pack(blob)
        return pf, blob.array()

    def _eval(self, x, u: float, w, *, exact: bool = False) -> tuple[np.ndarray, np.ndarray]:
        pf, blob = self._packed
        if exact and self.sensors.quantises:
            pf = exact_rows(pf)
        x = np.ascontiguousarray(x, dtype=float)
        q, q_dot = (0.0, 0.0) if w is None else (float(w[0]), float(w[1]))
        dx, out = np.zeros(self.n_states), np.zeros(1 + N_Y)
        plant_eval(pf, blob, x, float(u), q, q_dot, state_template(self.n_states), dx, out)
        return dx, out

    # --- Python evaluation of the compiled right-hand side -----------------------------------
    def rhs(self, x, u: float, w=None) -> np.ndarray:
        """State derivative [per layout] at state ``x``, command ``u`` [A], inputs ``w = (q,
        q_dot)`` [rad, rad/s].

        Examples
        --------
        >>> from nsea_control.profile import SinhProfile
        >>> m = ActuatorModel.paper(ActuatorParams(), SinhProfile(30.0, 0.0413, 0.17))
        >>> m.rhs([0.0, 1.0], 0.0).round(6).tolist()   # viscous friction only
        [1.0, -1.802885]
        """
        return self._eval(x, u, w)[0]

    def outputs(self, x, w=None, *, exact: bool = False) -> np.ndarray:
        """``[tau, *sensed]`` (see :data:`OUTPUT_NAMES`) at state ``x``: the sensed signals as
        the sensors read them (encoder counts), or as exact sensing reads them (``exact``)."""
        return self._eval(x, 0.0, w, exact=exact)[1]

    def state_at_rest(self, tau: float, q: float = 0.0, q_dot: float = 0.0) -> np.ndarray:
        """State at which the spring carries ``tau`` [Nm], moving with the output.

        ``delta = n alpha(tau)``, ``omega = n q_dot``: the equilibrium of the paper's plant
        under a controller whose estimate of the torque is exact. Backlash adds half its width
        on the side of the torque (the middle of the gap at ``tau = 0``). A load rests where its
        environment spring holds the torque (:meth:`~nsea_control.model.output.Load.rest`;
        a free load carrying a torque has no rest state: ``q`` is kept, ``q_dot = 0``).
        """
        return self.states_at_rest(np.array([float(tau)]), np.array([float(q)]),
                                   np.array([float(q_dot)]))[0]  # fmt: skip

    def states_at_rest(self, tau, q=0.0, q_dot=0.0) -> np.ndarray:
        """:meth:`state_at_rest` of arrays (broadcast together), shape (m, n_states)."""
        tau, q, q_dot = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=float))
                                              for v in (tau, q, q_dot)))  # fmt: skip
        alpha = self.spring.alpha_of_tau(tau, extrapolate=True)
        X = np.zeros((tau.size, self.n_states))
        X[:, X_DELTA] = self.gearbox.n * self.gearbox.input_deflection(alpha)
        n_out = len(self.output.states)
        if n_out:
            for j in range(tau.size):
                X[j, X_OMEGA + 1 : X_OMEGA + 1 + n_out] = self.output.rest(float(tau[j]),
                                                                          float(q[j]))  # fmt: skip
        else:
            X[:, X_OMEGA] = self.gearbox.n * q_dot
        if self.drive.states:
            omega = X[:, X_OMEGA]
            i = (tau / self.gearbox.n + friction.friction_curve(self.friction, omega)) \
                / self.motor.g_m  # fmt: skip
            j0 = X_OMEGA + 1 + n_out
            for j in range(tau.size):
                X[j, j0:] = self.drive.rest(float(i[j]), float(omega[j]))
        return X

    def iosystem(self) -> ct.NonlinearIOSystem:
        """The model as a python-control ``NonlinearIOSystem`` on the compiled right-hand side.

        Inputs :data:`INPUT_NAMES`, states :attr:`state_names`, outputs :data:`OUTPUT_NAMES`.
        """
        import control as ct

        def updfcn(t, x, u, params):
            return self.rhs(x, u[0], u[1:])

        def outfcn(t, x, u, params):
            return self.outputs(x, u[1:])

        return ct.nlsys(updfcn, outfcn, inputs=list(INPUT_NAMES), states=list(self.state_names),
                        outputs=list(OUTPUT_NAMES), name="actuator")  # fmt: skip

    def linearize(self, x0, u0: float = 0.0, w0=None) -> ct.StateSpace:
        """Small-signal model at ``(x0, u0, w0)`` from the compiled right-hand side.

        Returns
        -------
        control.StateSpace
            States as :attr:`state_names`; inputs :data:`INPUT_NAMES` (current command [A],
            output angle [rad] and rate [rad/s]); outputs :data:`OUTPUT_NAMES` (spring torque
            [Nm], then the sensed signals). The encoders linearise to identity (the mean gain of
            a quantiser on signals large beside a count: the sensed outputs are the exact ones);
            noise is zero-mean and a delay of the readings belongs to the sampled loop.

        Examples
        --------
        >>> from nsea_control.profile import SinhProfile
        >>> m = ActuatorModel.paper(ActuatorParams(), SinhProfile(30.0, 0.0413, 0.17))
        >>> sys = m.linearize(m.state_at_rest(0.0))
        >>> round(float(sys.A[1, 0]), 3)    # -k/(I_m n^2) at k = 30 Nm/rad
        -195.012
        """
        import control as ct

        x0 = np.asarray(x0, dtype=float)
        w0 = np.zeros(N_W) if w0 is None else np.asarray(w0, dtype=float)
        nx = self.n_states
        v0 = np.concatenate([x0, [u0], w0])

        def f(v):
            dx, out = self._eval(v[:nx], v[nx], v[nx + 1 :], exact=True)
            return np.concatenate([dx, out])

        step = {"delta": self.gearbox.n * 1e-2, "q": 1e-2, "i": 1e-2, "xi": 1e-2}
        scale = np.array([step.get(name, 1.0) for name in self.state_names] + [1.0, 1e-2, 1.0])
        J = jacobian(f, v0, scale)
        A, B = J[:nx, :nx], J[:nx, nx:]
        C, D = J[nx:, :nx], J[nx:, nx:]
        return ct.ss(
            A, B, C, D, states=list(self.state_names), inputs=list(INPUT_NAMES),
            outputs=list(OUTPUT_NAMES), name="actuator",
        )  # fmt: skip
