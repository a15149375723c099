"""Batch simulator of the non-linear actuator (eq 7) under its torque controllers.

State per scenario: motor angle ``theta`` [rad] and speed ``omega`` [rad/s]; imposed output motion
``q(t)`` [rad] (fixed output: ``q = 0``); deflection ``alpha = theta/n - q``::

    I_m omega' = g_m i - tau(alpha)/n - R_m omega

Scenarios share a number of steps but each has its own step ``dt`` [s], plant profile and
controller. Integration is classical fixed-step RK4, vectorised over the batch axis; scenarios
are grouped by (plant profile family, controller law, sampling) so that every integration stage
costs a few numpy operations per group, whatever the batch size. Sinh and linear profiles and
fixed gains are batched with per-scenario parameters; other profiles and schedules group by object.

Signals are callables of the per-scenario time ``t`` [s], shape (n_scenarios,): the torque
reference ``tau_ref(t)`` [Nm] and the output motion ``motion(t) -> (q, q_dot)`` [rad, rad/s].
The fourth RK4 stage samples the signals at ``t + dt (1 - 1e-6)`` so that a step at a grid time
takes effect from that grid time on (no half-step smearing across the jump).

Flags, per scenario: ``hit_range_limit`` when the deflection leaves the plant profile's range
(magnets touch at ``alpha_max``; the profile is evaluated with ``extrapolate=True`` beyond it, so
the result is flagged, never silently passed) and ``nonfinite`` when a state became NaN or inf:
that scenario is stopped (its state frozen, its later samples NaN).

``method="solve_ivp"`` is the scipy reference path (continuous controllers only, one
``solve_ivp`` call per scenario, split at the signals' ``breakpoints``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._version import __version__
from .controllers import TorqueController
from .exceptions import SimulationError
from .params import ActuatorParams
from .profile import PolynomialProfile, Profile, SinhProfile

__all__ = [
    "METHODS",
    "SimulationResult",
    "SineSignal",
    "SineVelocityMotion",
    "StepSignal",
    "equilibrium_state",
    "fastest_pole",
    "simulate",
]

METHODS = ("rk4", "solve_ivp")
_STAGE4 = 1.0 - 1e-6


# --- signals ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StepSignal:
    """Per-scenario step ``before -> after`` at ``t_step`` [s] (``after`` for ``t >= t_step``)."""

    before: np.ndarray
    """Value before the step, shape (n_scenarios,)."""
    after: np.ndarray
    """Value from the step on, shape (n_scenarios,)."""
    t_step: float
    """Step time [s]."""

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return np.where(t >= self.t_step - 1e-12, self.after, self.before)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Times where the signal jumps [s]."""
        return (self.t_step,)


@dataclass(frozen=True)
class SineSignal:
    """``offset + amplitude sin(2 pi freq_hz t)``, parameters per scenario (broadcastable)."""

    offset: np.ndarray
    """Offset, shape (n_scenarios,) or scalar."""
    amplitude: np.ndarray
    """Amplitude, shape (n_scenarios,) or scalar."""
    freq_hz: np.ndarray
    """Frequency [Hz], shape (n_scenarios,) or scalar."""

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return self.offset + self.amplitude * np.sin((2.0 * np.pi * self.freq_hz) * t)

    breakpoints: tuple[float, ...] = field(default=(), repr=False)
    """No jumps."""


@dataclass(frozen=True)
class SineVelocityMotion:
    """Imposed output motion with velocity ``q_dot = amplitude sin(2 pi f t)`` and ``q(0) = 0``.

    ``q = amplitude/(2 pi f) (1 - cos(2 pi f t))`` [rad].
    """

    amplitude: np.ndarray
    """Velocity amplitude [rad/s], shape (n_scenarios,) or scalar."""
    freq_hz: np.ndarray
    """Frequency [Hz], shape (n_scenarios,) or scalar."""

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = 2.0 * np.pi * np.asarray(self.freq_hz, dtype=float)
        wt = w * t
        return (self.amplitude / w) * (1.0 - np.cos(wt)), self.amplitude * np.sin(wt)


# --- result -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SimulationResult:
    """Trajectories and flags of a batch simulation.

    Samples are taken every ``record_every`` steps, first at the initial time and last at the
    final time.
    """

    t: np.ndarray
    """Time of every sample [s], shape (n_scenarios, n_samples)."""
    tau: np.ndarray
    """Element torque ``tau(alpha)`` [Nm], shape (n_scenarios, n_samples)."""
    tau_ref: np.ndarray
    """Torque reference [Nm], shape (n_scenarios, n_samples)."""
    current: np.ndarray
    """Motor current applied [A], shape (n_scenarios, n_samples)."""
    alpha: np.ndarray
    """Deflection [rad], shape (n_scenarios, n_samples)."""
    dt: np.ndarray
    """Integration step [s], shape (n_scenarios,)."""
    hit_range_limit: np.ndarray
    """Deflection left the plant profile's range at some step, shape (n_scenarios,), bool."""
    t_range_limit: np.ndarray
    """First time the range was left [s] (NaN if never), shape (n_scenarios,)."""
    nonfinite: np.ndarray
    """A state became NaN or inf (scenario stopped), shape (n_scenarios,), bool."""
    t_nonfinite: np.ndarray
    """Time of the step that produced it [s] (NaN if never), shape (n_scenarios,)."""
    labels: tuple[str, ...]
    """Label of every scenario (controller names unless given)."""
    method: str
    """Integrator: ``"rk4"`` or ``"solve_ivp"``."""
    version: str = __version__
    """nsea-control version."""

    @property
    def n_scenarios(self) -> int:
        """Batch size."""
        return int(self.tau.shape[0])

    @property
    def success(self) -> bool:
        """No scenario left the range or produced NaN/inf."""
        return not bool(np.any(self.hit_range_limit) or np.any(self.nonfinite))

    @property
    def message(self) -> str:
        """Summary of the flags."""
        n_r, n_n = int(self.hit_range_limit.sum()), int(self.nonfinite.sum())
        if not (n_r or n_n):
            return "ok"
        return f"{n_r} scenario(s) left the spring's range, {n_n} produced NaN/inf (stopped)"

    def to_timeresponse(self, index: int | None = None):
        """As python-control ``TimeResponseData``: outputs ``tau``, ``alpha``, input ``tau_ref``.

        Parameters
        ----------
        index : int, optional
            One scenario; default all (multi-trace, needs a common time grid).
        """
        import control as ct

        if index is None:
            if not np.allclose(self.t, self.t[:1]):
                raise SimulationError("scenarios have different time grids: pass index=")
            sel = slice(None)
            t = self.t[0]
        else:
            sel = slice(index, index + 1)
            t = self.t[index]
        outputs = np.stack([self.tau[sel], self.alpha[sel], self.current[sel]])
        inputs = self.tau_ref[sel][None]
        multi = index is None
        return ct.TimeResponseData(
            t,
            outputs if multi else outputs[:, 0],
            inputs=inputs if multi else inputs[:, 0],
            output_labels=["tau", "alpha", "i"],
            input_labels=["tau_ref"],
            multi_trace=multi,
            trace_labels=list(self.labels) if multi else None,
            success=self.success,
            message=self.message,
            sysname="nsea",
        )

    def to_dict(self) -> dict[str, Any]:
        """Flags and sizes (not the trajectories), JSON-serialisable."""
        return {
            "n_scenarios": self.n_scenarios,
            "n_samples": int(self.t.shape[1]),
            "labels": list(self.labels),
            "dt_s": self.dt.tolist(),
            "hit_range_limit": self.hit_range_limit.tolist(),
            "nonfinite": self.nonfinite.tolist(),
            "success": self.success,
            "message": self.message,
            "method": self.method,
            "version": self.version,
        }

    def plot(self, ax=None):
        """Torque and reference over time of every scenario."""
        from .plotting import plot_simulation

        return plot_simulation(self, ax=ax)


# --- kernels ------------------------------------------------------------------------------------
def _profile_family(p: Profile) -> tuple:
    if isinstance(p, SinhProfile):
        return ("sinh",)
    if isinstance(p, PolynomialProfile) and p.coeffs.size == 1:
        return ("linear",)
    return ("object", id(p))


def _const(values) -> float | np.ndarray:
    values = np.asarray(values, dtype=float)
    return float(values[0]) if np.all(values == values[0]) else values


def _profile_kernel(family: tuple, profiles: Sequence[Profile], exp: Callable) -> Callable:
    """``f(alpha) -> (tau, k)`` over a group slice, parameters stacked per scenario."""
    if family[0] == "sinh":
        k0 = np.array([p.k0 for p in profiles])
        lam = np.array([p.lam for p in profiles])
        inv_lam, c_tau, c_k = _const(1.0 / lam), _const(0.5 * k0 * lam), _const(0.5 * k0)

        def sinh_kernel(alpha):
            e = exp(alpha * inv_lam)
            ie = 1.0 / e
            return c_tau * (e - ie), c_k * (e + ie)

        return sinh_kernel
    if family[0] == "linear":
        kk = _const([float(p.coeffs[0]) for p in profiles])

        def linear_kernel(alpha):
            return kk * alpha, kk

        return linear_kernel
    p = profiles[0]

    def object_kernel(alpha):
        return p.tau(alpha, extrapolate=True), p.k(alpha, extrapolate=True)

    return object_kernel


def _law_family(c: TorqueController) -> tuple:
    if c.law == "fixed":
        return ("fixed",)
    return (c.law, id(c.schedule))


def _law_kernel(family: tuple, ctrls: Sequence[TorqueController], sqrt: Callable):
    """``N2(k) k`` [A/rad s...] as a constant, an array or a function of ``k``."""
    if family[0] == "fixed":
        return ("fixed", _const([c.N2_fixed for c in ctrls]))
    c = ctrls[0]
    fit = c.schedule
    if c.law == "exact" and fit.form == "exact":
        N1, cc, beta, q2r = (fit.params[n] for n in ("N1", "c", "beta", "q2_over_R"))
        c2, two_N1, inv_beta = cc * cc, 2.0 * N1, 1.0 / beta

        def exact_N2k(k):
            bk = beta * k
            y = bk * (two_N1 + bk * q2r)
            return y / (sqrt(c2 + y) + cc) * inv_beta

        return ("law", exact_N2k)
    law = fit.lut if c.law == "lut" else fit

    def generic_N2k(k):
        return law(k) * k

    return ("law", generic_N2k)


class _Group:
    """Scenarios sharing kernels, a contiguous slice of the (sorted) batch."""

    def __init__(
        self, sl: slice, profiles, ctrls, dt: np.ndarray, same_estimator: bool, scalar: bool
    ) -> None:
        exp = math.exp if scalar else np.exp
        sqrt = math.sqrt if scalar else np.sqrt
        self.sl = sl
        self.scalar = scalar
        self.plant = _profile_kernel(_profile_family(profiles[0]), profiles, exp)
        self.estimator = (
            None
            if same_estimator
            else _profile_kernel(_profile_family(ctrls[0].profile), [c.profile for c in ctrls], exp)
        )
        kind, law = _law_kernel(_law_family(ctrls[0]), ctrls, sqrt)
        self._family = _profile_family(profiles[0])
        self._profiles = profiles
        self._exact = (
            ctrls[0].law == "exact" and ctrls[0].schedule.form == "exact" and kind == "law"
        )
        self._schedule = ctrls[0].schedule
        self.N2_fixed = law if kind == "fixed" else None
        self.N2k = law if kind == "law" else None
        self.N1 = _const([c.N1 for c in ctrls])
        self.N_FF = _const([c.N_FF for c in ctrls])
        limit = np.array([c.current_limit_A for c in ctrls])
        self.limit = None if np.all(np.isinf(limit)) else _const(limit)
        self.sampled = ctrls[0].sampled
        if self.sampled:
            Ts = 1.0 / np.array([c.rate_hz for c in ctrls])
            m = np.rint(Ts / dt[sl])
            wrong = (m < 1) | (np.abs(m * dt[sl] - Ts) > 1e-6 * Ts)
            if np.any(wrong):
                j = int(np.argmax(wrong))
                raise SimulationError(
                    f"sampled controller at {1 / Ts[j]:g} Hz needs an integration step that "
                    f"divides its period {Ts[j]:g} s, got dt = {dt[sl][j]:g} s"
                )
            self.m = m.astype(np.int64)
            self.m_common = int(self.m[0]) if np.all(self.m == self.m[0]) else None
            self.Ts = Ts
            fc = np.array([c.derivative_filter_hz for c in ctrls])
            self.a_filt = np.exp(-2.0 * np.pi * fc * Ts)

    def fast(self, gm_I: float, inv_nI: float, R_I: float) -> Callable | None:
        """``f(alpha, alpha_dot, ref, omega) -> omega_dot`` with the gains folded into few
        operations (continuous law, own profile, no limit, sinh or linear plant), else None."""
        if self.sampled or self.estimator is not None or self.limit is not None or self.scalar:
            return None
        A_r = gm_I * self.N_FF
        if self._family == ("linear",) and self.N2_fixed is not None:
            k = _const([float(p.coeffs[0]) for p in self._profiles])
            A_a = (gm_I * self.N1 + inv_nI) * k
            A_ad = gm_I * self.N2_fixed * k

            def linear_fixed(a, ad, r, w):
                return A_r * r - A_a * a - A_ad * ad - R_I * w

            return linear_fixed
        if self._family != ("sinh",):
            return None
        kernel = self.plant
        A_tau = gm_I * self.N1 + inv_nI
        if self.N2_fixed is not None:
            A_k = gm_I * self.N2_fixed

            def sinh_fixed(a, ad, r, w):
                tau, k = kernel(a)
                return A_r * r - A_tau * tau - (A_k * k) * ad - R_I * w

            return sinh_fixed
        if self._exact:
            prm = self._schedule.params
            N1, cc, beta, q2r = (prm[n] for n in ("N1", "c", "beta", "q2_over_R"))
            two_N1, scale = 2.0 * N1, gm_I / beta
            k0, lam = self._profiles[0].k0, self._profiles[0].lam
            if not all(p.k0 == k0 and p.lam == lam for p in self._profiles):
                return None
            inv_lam, c_tau, c_bk = 1.0 / lam, 0.5 * k0 * lam, 0.5 * k0 * beta

            def sinh_exact(a, ad, r, w):
                e = np.exp(a * inv_lam)
                ie = 1.0 / e
                bk = c_bk * (e + ie)
                # N2 k = (sqrt(c^2 + y) - c) / beta, y = bk (2 N1 + bk q2/R) >> c^2 here
                N2k = (np.sqrt(cc * cc + bk * (two_N1 + bk * q2r)) - cc) * scale
                return A_r * r - A_tau * (c_tau * (e - ie)) - N2k * ad - R_I * w

            return sinh_exact
        return None

    def estimates(self, alpha, tau, k):
        if self.estimator is None:
            return tau, k
        return self.estimator(alpha)

    def current(self, ref, tau_hat, k_hat, alpha_dot):
        """Continuous law with ``tau_hat_dot = k_hat alpha_dot``."""
        N2k = self.N2_fixed * k_hat if self.N2k is None else self.N2k(k_hat)
        i = self.N_FF * ref - self.N1 * tau_hat - N2k * alpha_dot
        if self.limit is not None:
            if self.scalar:
                return min(max(i, -self.limit), self.limit)
            i = np.clip(i, -self.limit, self.limit)
        return i

    def current_from_rate(self, ref, tau_hat, k_hat, tau_hat_dot):
        """Sampled law with a given torque-rate estimate."""
        N2 = self.N2_fixed if self.N2k is None else self.N2k(k_hat) / k_hat
        i = self.N_FF * ref - self.N1 * tau_hat - N2 * tau_hat_dot
        if self.limit is not None:
            i = np.clip(i, -self.limit, self.limit)
        return i


def _merged_fast(groups: list[_Group], g_consts, consts) -> Callable | None:
    """One kernel over the whole batch when every group is a continuous law (fixed or exact N2)
    on the same sinh profile: the profile and the folded law run once on the full arrays and
    only N2 is evaluated per group."""
    if len(groups) < 2:
        return None
    prof = groups[0]._profiles[0]
    for g in groups:
        if (
            g.sampled or g.estimator is not None or g.limit is not None or g.scalar
            or g._family != ("sinh",) or not (g.N2_fixed is not None or g._exact)
            or any(p.k0 != prof.k0 or p.lam != prof.lam for p in g._profiles)
        ):  # fmt: skip
            return None
    _, gm_I_all, inv_nI_all, R_I = consts
    if not isinstance(R_I, float):
        return None
    inv_gm = 1.0 / gm_I_all
    B = groups[-1].sl.stop
    A_r = np.empty(B)
    A_tau = np.empty(B)
    pieces = []
    for g, (gm_I, inv_nI, _) in zip(groups, g_consts, strict=True):
        A_r[g.sl] = gm_I * g.N_FF
        A_tau[g.sl] = gm_I * g.N1 + inv_nI
        if g.N2_fixed is not None:
            pieces.append((g.sl, None, gm_I * g.N2_fixed))
        else:
            prm = g._schedule.params
            N1, cc, beta, q2r = (prm[n] for n in ("N1", "c", "beta", "q2_over_R"))
            pieces.append((g.sl, (2.0 * N1, cc, beta, q2r), gm_I / beta))
    inv_lam, c_tau, c_k = 1.0 / prof.lam, 0.5 * prof.k0 * prof.lam, 0.5 * prof.k0
    N2k = np.empty(B)

    def merged(a, ad, r, w, tau_buf=None, i_buf=None):
        """omega_dot; with buffers also the torque and the current (from omega_dot)."""
        e = np.exp(a * inv_lam)
        ie = 1.0 / e
        k = c_k * (e + ie)
        for sl, exact, scale in pieces:
            if exact is None:
                np.multiply(k[sl], scale, out=N2k[sl])
            else:
                two_N1, cc, beta, q2r = exact
                bk = beta * k[sl]
                N2k[sl] = (np.sqrt(cc * cc + bk * (two_N1 + bk * q2r)) - cc) * scale
        tau = c_tau * (e - ie)
        od = A_r * r - A_tau * tau - N2k * ad - R_I * w
        if tau_buf is not None:
            tau_buf[:] = tau
            i_buf[:] = (od + inv_nI_all * tau + R_I * w) * inv_gm
        return od

    return merged


def _stage_times(j0: int, j1: int, dt) -> np.ndarray:
    """Stage times of steps j0..j1-1, shape (n, 3, n_scenarios): t, t + dt/2, t + dt (1-1e-6)."""
    j = np.arange(j0, j1, dtype=float)[:, None, None]
    c = np.array([0.0, 0.5, _STAGE4])[None, :, None]
    return (j + c) * np.asarray(dt, dtype=float)


def _block(fn: Callable, t: np.ndarray, B: int, pair: bool):
    """Evaluate a signal on a block of stage times at once, falling back to per-row calls."""
    try:
        out = fn(t)
        parts = out if pair else (out,)
        parts = tuple(np.broadcast_to(np.asarray(v, dtype=float), t.shape) for v in parts)
    except (ValueError, TypeError, IndexError):
        rows = [fn(tt) for tt in t.reshape(-1, B)]
        if pair:
            parts = tuple(
                np.stack([np.broadcast_to(r[i], (B,)) for r in rows]).reshape(t.shape)
                for i in range(2)
            )
        else:
            parts = (np.stack([np.broadcast_to(r, (B,)) for r in rows]).reshape(t.shape),)
    return parts if pair else parts[0]


def equilibrium_state(
    actuator: ActuatorParams, profile: Profile, tau: np.ndarray, q=0.0, q_dot=0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Motor angle and speed at which the element carries ``tau`` [Nm] at rest relative to q.

    Returns
    -------
    theta, omega : ndarray
        ``theta = n (alpha_of_tau(tau) + q)`` [rad], ``omega = n q_dot`` [rad/s].
    """
    alpha = profile.alpha_of_tau(np.asarray(tau, dtype=float), extrapolate=True)
    return actuator.n * (alpha + q), actuator.n * np.broadcast_to(q_dot, np.shape(alpha))


def _as_batch(value, n: int, name: str) -> list:
    if isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) != n:
            raise SimulationError(f"{name}: got {len(value)} entries for {n} scenarios")
        return list(value)
    return [value] * n


def simulate(
    actuator: ActuatorParams | Sequence[ActuatorParams],
    profile: Profile | Sequence[Profile],
    controller: TorqueController | Sequence[TorqueController],
    tau_ref: Callable[[np.ndarray], np.ndarray],
    *,
    n_steps: int,
    dt: float | np.ndarray,
    motion: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
    x0: tuple[np.ndarray, np.ndarray] | None = None,
    n_scenarios: int | None = None,
    record_every: int = 1,
    labels: Sequence[str] | None = None,
    method: str = "rk4",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    progress: bool = False,
) -> SimulationResult:
    """Simulate a batch of closed-loop scenarios of the non-linear actuator (eq 7).

    Parameters
    ----------
    actuator : ActuatorParams or sequence of ActuatorParams
        Motor and gearbox, shared or one per scenario (a parameter study).
    profile : Profile or sequence of Profile
        Plant element profile, shared or one per scenario.
    controller : TorqueController or sequence of TorqueController
        Shared or one per scenario.
    tau_ref : callable
        ``tau_ref(t) -> ndarray, shape (n_scenarios,)`` [Nm] for ``t`` of shape (n_scenarios,).
    n_steps : int
        Integration steps, common to all scenarios.
    dt : float or ndarray, shape (n_scenarios,)
        Step of every scenario [s].
    motion : callable, optional
        ``motion(t) -> (q, q_dot)`` [rad, rad/s]; default: fixed output.
    x0 : (theta, omega), optional
        Initial states [rad, rad/s], each shape (n_scenarios,); default: equilibrium at
        ``tau_ref(0)``.
    n_scenarios : int, optional
        Batch size; default the length of ``profile``/``controller``/``dt`` if one is a sequence.
    record_every : int
        Keep every ``record_every``-th step.
    labels : sequence of str, optional
        Scenario labels; default the controller names.
    method : {"rk4", "solve_ivp"}
        Fixed-step RK4, or the scipy reference (``solve_ivp`` DOP853 at ``rtol``/``atol``).
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> from nsea_control import Config
    >>> from nsea_control.controllers import scheduled_controller
    >>> cfg = Config()
    >>> ctrl = scheduled_controller(cfg)
    >>> ref = StepSignal(np.array([0.0]), np.array([1.0]), 0.01)
    >>> res = simulate(cfg.actuator, ctrl.profile, ctrl, ref, n_steps=3000, dt=1e-4,
    ...                n_scenarios=1)
    >>> round(float(res.tau[0, -1]), 3), bool(res.success)
    (1.0, True)
    """
    if method not in METHODS:
        raise SimulationError(f"unknown method {method!r} (allowed: {', '.join(METHODS)})")
    if n_scenarios is None:
        for v in (actuator, profile, controller, dt):
            if isinstance(v, Sequence | np.ndarray) and not isinstance(v, str | Profile):
                n_scenarios = len(v)
                break
        else:
            n_scenarios = 1
    B = int(n_scenarios)
    n_steps = int(n_steps)
    record_every = int(record_every)
    if n_steps < 1 or record_every < 1:
        raise SimulationError(f"n_steps ({n_steps}) and record_every must be >= 1")
    profiles = _as_batch(profile, B, "profile")
    actuators = _as_batch(actuator, B, "actuator")
    ctrls = _as_batch(controller, B, "controller")
    dt_arr = np.broadcast_to(np.asarray(dt, dtype=float), (B,)).copy()
    if not np.all(np.isfinite(dt_arr)) or np.any(dt_arr <= 0):
        raise SimulationError("dt: every integration step must be positive and finite")
    labels = tuple(labels) if labels is not None else tuple(c.name for c in ctrls)
    if len(labels) != B:
        raise SimulationError(f"labels: got {len(labels)} for {B} scenarios")

    t0 = np.zeros(B)
    q0, qd0 = motion(t0) if motion is not None else (np.zeros(B), np.zeros(B))
    if x0 is None:
        ref0 = np.broadcast_to(tau_ref(t0), (B,))
        theta0 = np.empty(B)
        omega0 = np.empty(B)
        for j in range(B):
            th, om = equilibrium_state(actuators[j], profiles[j], ref0[j], q0[j], qd0[j])
            theta0[j], omega0[j] = float(th), float(om)
    else:
        theta0 = np.broadcast_to(np.asarray(x0[0], dtype=float), (B,)).copy()
        omega0 = np.broadcast_to(np.asarray(x0[1], dtype=float), (B,)).copy()

    if method == "rk4":
        _check_rk4_step(actuators, profiles, ctrls, dt_arr, tau_ref, n_steps)
    if method == "solve_ivp":
        return _simulate_solve_ivp(
            actuators, profiles, ctrls, tau_ref, motion, theta0, omega0, dt_arr, n_steps,
            record_every, labels, rtol, atol,
        )  # fmt: skip
    return _simulate_rk4(
        actuators, profiles, ctrls, tau_ref, motion, theta0, omega0, dt_arr, n_steps,
        record_every, labels, progress,
    )  # fmt: skip


RK4_STABLE_STEP = 2.5
"""Largest ``|lambda| dt`` accepted for fixed-step RK4 (its stability region reaches 2.78 on the
negative real axis and 2.83 on the imaginary axis)."""


def fastest_pole(
    actuator: ActuatorParams,
    plant: Profile,
    controller: TorqueController,
    tau_span: float | None = None,
) -> float:
    """Largest closed-loop pole magnitude [rad/s] of the loop linearised over a deflection window.

    Linearised about a deflection ``alpha``, eq 7 with the control law (output fixed) is
    ``I_m n alpha'' + (R_m n + g_m N2 k_hat) alpha' + (k/n + g_m N1 k_hat) alpha = 0`` with the
    plant's ``k = k(alpha)`` and the controller's ``k_hat``; a sampled controller leaves the
    integrator only the open-loop plant (``N1 = N2 = 0``). Evaluated on 65 deflections where
    ``|tau| <= tau_span`` [Nm] (default: everywhere), and at most up to 0.5 deg short of the range
    ends (the stiffness of ideal magnets is unbounded at contact).
    """
    margin = min(np.radians(0.5), 0.25 * (plant.alpha_max - plant.alpha_min))
    lo, hi = plant.alpha_min + margin, plant.alpha_max - margin
    if tau_span is not None:
        t = min(float(tau_span), plant.tau_max, -plant.tau_min)
        lo = max(lo, float(plant.alpha_of_tau(-t)))
        hi = min(hi, float(plant.alpha_of_tau(t)))
    alpha = np.linspace(lo, hi, 65)
    k = plant.k(alpha)
    if controller.sampled:
        k_hat = N1 = N2 = np.zeros_like(alpha)
    else:
        k_hat = controller.profile.k(alpha, extrapolate=True)
        N1, N2 = controller.N1, controller.N2(k_hat)
    m = actuator.I_m * actuator.n
    p1 = (actuator.R_m * actuator.n + actuator.g_m * N2 * k_hat) / m
    p0 = (k / actuator.n + actuator.g_m * N1 * k_hat) / m
    disc = p1 * p1 / 4.0 - p0
    real_root = np.abs(p1) / 2.0 + np.sqrt(np.maximum(disc, 0.0))
    return float(np.max(np.where(disc >= 0, real_root, np.sqrt(np.abs(p0)))))


def _check_rk4_step(actuators, profiles, ctrls, dt_arr, tau_ref, n_steps) -> None:
    """Refuse a fixed step that RK4 cannot integrate stably for some scenario's loop.

    The loop is linearised over the deflections that carry up to twice the largest reference
    torque of the run plus 2 Nm (65 samples of the horizon), which covers overshoot and the
    torque errors of imposed motion without judging the step by stiffnesses never reached.
    """
    B = len(ctrls)
    t = np.linspace(0.0, 1.0, 65)[:, None] * (n_steps * dt_arr)[None, :]
    refs = np.stack([np.broadcast_to(tau_ref(ti), (B,)) for ti in t])
    span = np.ceil(2.0 * np.max(np.abs(refs), axis=0) + 2.0)  # whole Nm: few distinct windows
    seen: dict[tuple[int, int, int, float], float] = {}
    for j, (act, prof, ctrl, dt) in enumerate(zip(actuators, profiles, ctrls, dt_arr, strict=True)):
        key = (id(act), id(prof), id(ctrl), float(span[j]))
        if key not in seen:
            seen[key] = fastest_pole(act, prof, ctrl, tau_span=float(span[j]))
        lam = seen[key]
        if lam * dt > RK4_STABLE_STEP:
            raise SimulationError(
                f"simulation.dt_s: {dt:.3g} s is too large for fixed-step RK4 on controller "
                f"'{ctrl.name}', whose fastest closed-loop pole is {lam:.4g} rad/s (allowed: "
                f'dt_s <= {RK4_STABLE_STEP / lam:.3g} s, or [simulation] method = "solve_ivp")'
            )


def _group_order(profiles, ctrls) -> tuple[np.ndarray, list[tuple[tuple, np.ndarray]]]:
    keys = []
    for p, c in zip(profiles, ctrls, strict=True):
        same = c.profile is p or (
            _profile_family(p) == _profile_family(c.profile)
            and p.describe() == c.profile.describe()
        )
        est = ("same",) if same else _profile_family(c.profile)
        keys.append((_profile_family(p), est, _law_family(c), c.sampled))
    uniq: dict[tuple, list[int]] = {}
    for j, key in enumerate(keys):
        uniq.setdefault(key, []).append(j)
    order = np.concatenate([np.array(v, dtype=np.intp) for v in uniq.values()])
    return order, [(k, np.array(v, dtype=np.intp)) for k, v in uniq.items()]


_BLOCK = 256


def _simulate_rk4(
    actuator, profiles, ctrls, tau_ref, motion, theta0, omega0, dt_orig, n_steps, record_every,
    labels, progress,
) -> SimulationResult:  # fmt: skip
    B = len(profiles)
    order, groups_idx = _group_order(profiles, ctrls)
    inverse = np.empty_like(order)
    inverse[order] = np.arange(B)
    dt = dt_orig[order]
    scalar = B == 1 and not ctrls[0].sampled
    groups: list[_Group] = []
    start = 0
    for key, idx in groups_idx:
        sl = slice(start, start + idx.size)
        groups.append(
            _Group(
                sl, [profiles[j] for j in idx], [ctrls[j] for j in idx], dt,
                key[1] == ("same",), scalar,
            )
        )  # fmt: skip
        start += idx.size
    identity = bool(np.all(order == np.arange(B)))

    def block(j0, j1):
        """Signals at the stage times of steps j0..j1-1, in sorted order, shape (n, 3, B)."""
        t = _stage_times(j0, j1, dt_orig)
        ref = _block(tau_ref, t, B, False)
        if motion is None:
            q = qd = None
        else:
            q, qd = _block(motion, t, B, True)
        if not identity:
            ref = ref[..., order]
            if q is not None:
                q, qd = q[..., order], qd[..., order]
        if scalar:
            ref = ref[..., 0].tolist()
            if q is not None:
                q, qd = q[..., 0].tolist(), qd[..., 0].tolist()
        return ref, q, qd

    acts = [actuator[j] for j in order]
    n_a = np.array([a.n for a in acts])
    I_a = np.array([a.I_m for a in acts])
    consts = tuple(
        _const(c)
        for c in (1.0 / n_a, np.array([a.g_m for a in acts]) / I_a, 1.0 / (n_a * I_a),
                  np.array([a.R_m for a in acts]) / I_a)
    )  # fmt: skip
    alpha_lo = np.array([profiles[j].alpha_min for j in order])
    alpha_hi = np.array([profiles[j].alpha_max for j in order])
    n_rec = n_steps // record_every + 1 + (1 if n_steps % record_every else 0)
    rec = np.empty((3, n_rec, B))
    rec_step = np.empty(n_rec, dtype=np.int64)
    steps = range(0, n_steps + 1, _BLOCK)
    if progress:
        from tqdm import tqdm

        steps = tqdm(
            steps, desc="simulating", unit="block", leave=False, mininterval=0.5, disable=None
        )
    loop = _loop_scalar if scalar else _loop_batch
    # integrate delta = theta - n q instead of theta: the imposed motion is then exact, and the
    # truncation error scales with the (small) deflection, not with the output travel
    q0 = np.zeros(B) if motion is None else np.broadcast_to(motion(np.zeros(B))[0], (B,))
    n = np.array([a.n for a in actuator])
    with np.errstate(all="ignore"):
        r, stop_step, a_min, a_max = loop(
            groups, (theta0 - n * q0)[order], omega0[order].copy(), dt, n_steps, record_every,
            steps, block, consts, rec, rec_step,
        )  # fmt: skip
    rec_tau, rec_i, rec_alpha = (x[:r].T[inverse] for x in rec)
    steps_rec = rec_step[:r]
    t_rec = dt_orig[:, None] * steps_rec[None, :]
    stop_step = stop_step[inverse]
    nonfinite = stop_step >= 0
    t_nonfinite = np.where(nonfinite, stop_step * dt_orig, np.nan)
    late = nonfinite[:, None] & (steps_rec[None, :] >= stop_step[:, None])
    for arr in (rec_tau, rec_i, rec_alpha):
        arr[late] = np.nan
    with np.errstate(invalid="ignore"):
        hit = ((a_min < alpha_lo - 1e-12) | (a_max > alpha_hi + 1e-12))[inverse]
    return _finish(
        t_rec, rec_tau, rec_i, rec_alpha, tau_ref, dt_orig, hit, nonfinite, t_nonfinite,
        profiles, labels, "rk4",
    )  # fmt: skip


def _loop_scalar(groups, theta, omega, dt, n_steps, record_every, steps, block, consts, rec,
                 rec_step):  # fmt: skip
    """RK4 of one continuous scenario on Python floats (no numpy overhead per operation)."""
    g = groups[0]
    inv_n, gm_I, inv_nI, R_I = (float(np.ravel(c)[0]) for c in consts)
    n = 1.0 / inv_n
    theta, omega, h = float(theta[0]), float(omega[0]), float(dt[0])
    h2, h6 = 0.5 * h, h / 6.0
    plant, est, current = g.plant, g.estimates, g.current
    a_min, a_max = math.inf, -math.inf
    stop = -1
    r = 0
    isfinite = math.isfinite

    def f(th, w, ref, q, qd):
        alpha = th * inv_n
        tau, k = plant(alpha)
        tau_hat, k_hat = est(alpha, tau, k)
        i = current(ref, tau_hat, k_hat, w * inv_n - qd)
        return (gm_I * i - inv_nI * tau) - R_I * w, alpha, tau, i

    for j0 in steps:
        j1 = min(j0 + _BLOCK, n_steps + 1)
        refs, qs, qds = block(j0, j1)
        for jj in range(j1 - j0):
            j = j0 + jj
            ref = refs[jj]
            q = qs[jj] if qs is not None else (0.0, 0.0, 0.0)
            qd = qds[jj] if qds is not None else (0.0, 0.0, 0.0)
            k1, alpha, tau, i = f(theta, omega, ref[0], q[0], qd[0])
            a_min = min(a_min, alpha)
            a_max = max(a_max, alpha)
            if j % record_every == 0 or j == n_steps:
                rec[0, r, 0], rec[1, r, 0], rec[2, r, 0] = tau, i, alpha
                rec_step[r] = j
                r += 1
            if j == n_steps or stop >= 0:
                continue
            d1 = omega - n * qd[0]
            w2 = omega + h2 * k1
            k2 = f(theta + h2 * d1, w2, ref[1], q[1], qd[1])[0]
            d2 = w2 - n * qd[1]
            w3 = omega + h2 * k2
            k3 = f(theta + h2 * d2, w3, ref[1], q[1], qd[1])[0]
            d3 = w3 - n * qd[1]
            w4 = omega + h * k3
            k4 = f(theta + h * d3, w4, ref[2], q[2], qd[2])[0]
            d4 = w4 - n * qd[2]
            th_new = theta + h6 * (d1 + 2.0 * (d2 + d3) + d4)
            w_new = omega + h6 * (k1 + 2.0 * (k2 + k3) + k4)
            if isfinite(th_new) and isfinite(w_new):
                theta, omega = th_new, w_new
            else:
                stop = j + 1
    return r, np.array([stop]), np.array([a_min]), np.array([a_max])


def _loop_batch(groups, theta, omega, dt, n_steps, record_every, steps, block, consts, rec,
                rec_step):  # fmt: skip
    """RK4 over the batch, one set of numpy operations per group and stage."""
    B = theta.size
    inv_n = consts[0]
    n = 1.0 / inv_n

    def part(c, sl):
        return c if isinstance(c, float) else c[sl]

    g_consts = [tuple(part(c, g.sl) for c in consts[1:]) for g in groups]
    single = len(groups) == 1
    any_sampled = any(g.sampled for g in groups)
    omega_dot = np.empty(B)
    tau_buf = np.empty(B)
    i_buf = np.empty(B)
    i_hold = np.zeros(B)
    d_filt = np.zeros(B)
    tau_prev = np.zeros(B)
    h, h2, h6 = dt, 0.5 * dt, dt / 6.0
    a_min = np.full(B, np.inf)
    a_max = np.full(B, -np.inf)
    track = record_every > 1
    stopped = np.zeros(B, dtype=bool)
    stop_step = np.full(B, -1, dtype=np.int64)
    theta_frozen, omega_frozen = theta.copy(), omega.copy()
    stopped_any = False

    fast = [g.fast(*gc) for g, gc in zip(groups, g_consts, strict=True)]
    merged = _merged_fast(groups, g_consts, consts)

    def rhs(theta, omega, ref, q, qd, want):
        alpha = theta * inv_n
        alpha_dot = omega * inv_n if qd is None else omega * inv_n - qd
        if merged is not None:
            if want:
                return merged(alpha, alpha_dot, ref, omega, tau_buf, i_buf), alpha
            return merged(alpha, alpha_dot, ref, omega), alpha
        for g, fg, (gm_I, inv_nI, R_I) in zip(groups, fast, g_consts, strict=True):
            sl = g.sl
            a = alpha if single else alpha[sl]
            if fg is not None and not want:
                od = fg(
                    a, alpha_dot if single else alpha_dot[sl], ref if single else ref[sl],
                    omega if single else omega[sl],
                )  # fmt: skip
                if single:
                    return od, alpha
                omega_dot[sl] = od
                continue
            tau, k = g.plant(a)
            if g.sampled:
                i = i_hold if single else i_hold[sl]
            else:
                tau_hat, k_hat = g.estimates(a, tau, k)
                i = g.current(
                    ref if single else ref[sl], tau_hat, k_hat,
                    alpha_dot if single else alpha_dot[sl],
                )  # fmt: skip
            w = omega if single else omega[sl]
            od = (gm_I * i - inv_nI * tau) - R_I * w
            if want:
                tau_buf[sl] = tau
                i_buf[sl] = i
            if single:
                return od, alpha
            omega_dot[sl] = od
        return omega_dot.copy(), alpha

    def sample(theta, omega, ref, q, qd, j):
        first = j == 0
        alpha = theta * inv_n
        alpha_dot = omega * inv_n if qd is None else omega * inv_n - qd
        for g in groups:
            if not g.sampled:
                continue
            sl = g.sl
            mask = None
            if g.m_common is not None:
                if j % g.m_common and not first:
                    continue
            else:
                mask = (j % g.m) == 0
                if not first and not mask.any():
                    continue
            a = alpha[sl]
            tau, k = g.plant(a)
            tau_hat, k_hat = g.estimates(a, tau, k)
            if first:
                d0 = k_hat * alpha_dot[sl]
                d_filt[sl] = d0
                tau_prev[sl] = tau_hat - d0 * g.Ts
            d_new = g.a_filt * d_filt[sl] + (1.0 - g.a_filt) * (tau_hat - tau_prev[sl]) / g.Ts
            i_new = g.current_from_rate(ref[sl], tau_hat, k_hat, d_new)
            if mask is None or first:
                d_filt[sl], tau_prev[sl], i_hold[sl] = d_new, tau_hat, i_new
            else:
                d_filt[sl] = np.where(mask, d_new, d_filt[sl])
                tau_prev[sl] = np.where(mask, tau_hat, tau_prev[sl])
                i_hold[sl] = np.where(mask, i_new, i_hold[sl])

    r = 0
    for j0 in steps:
        j1 = min(j0 + _BLOCK, n_steps + 1)
        refs, qs, qds = block(j0, j1)
        for jj in range(j1 - j0):
            j = j0 + jj
            ref = refs[jj]
            q = qs[jj] if qs is not None else (None, None, None)
            qd = qds[jj] if qds is not None else (None, None, None)
            if any_sampled:
                sample(theta, omega, ref[0], q[0], qd[0], j)
            k1, alpha = rhs(theta, omega, ref[0], q[0], qd[0], True)
            if track:
                np.minimum(a_min, alpha, out=a_min)
                np.maximum(a_max, alpha, out=a_max)
            if j % record_every == 0 or j == n_steps:
                rec[0, r] = tau_buf
                rec[1, r] = i_buf
                rec[2, r] = alpha
                rec_step[r] = j
                r += 1
            if j == n_steps:
                break
            moving = qd[0] is not None
            d1 = omega - n * qd[0] if moving else omega
            w2 = omega + h2 * k1
            k2 = rhs(theta + h2 * d1, w2, ref[1], q[1], qd[1], False)[0]
            d2 = w2 - n * qd[1] if moving else w2
            w3 = omega + h2 * k2
            k3 = rhs(theta + h2 * d2, w3, ref[1], q[1], qd[1], False)[0]
            d3 = w3 - n * qd[1] if moving else w3
            w4 = omega + h * k3
            k4 = rhs(theta + h * d3, w4, ref[2], q[2], qd[2], False)[0]
            d4 = w4 - n * qd[2] if moving else w4
            theta_new = theta + h6 * (d1 + 2.0 * (d2 + d3) + d4)
            omega_new = omega + h6 * (k1 + 2.0 * (k2 + k3) + k4)
            if stopped_any:
                theta_new = np.where(stopped, theta_frozen, theta_new)
                omega_new = np.where(stopped, omega_frozen, omega_new)
            if not math.isfinite(omega_new.sum() + theta_new.sum()):
                bad = ~(np.isfinite(omega_new) & np.isfinite(theta_new))
            else:
                bad = None
            if bad is not None and bad.any():
                stop_step[bad] = j + 1
                theta_frozen = np.where(bad, theta, theta_frozen)
                omega_frozen = np.where(bad, omega, omega_frozen)
                stopped = stopped | bad
                stopped_any = True
                theta_new = np.where(stopped, theta_frozen, theta_new)
                omega_new = np.where(stopped, omega_frozen, omega_new)
            theta, omega = theta_new, omega_new
    if not track:  # every stage-1 deflection was recorded: take the range from the record
        a_min = np.fmin.reduce(rec[2, :r], axis=0)
        a_max = np.fmax.reduce(rec[2, :r], axis=0)
    return r, stop_step, a_min, a_max


def _finish(
    t, tau, current, alpha, tau_ref, dt, hit, nonfinite, t_nonfinite, profiles, labels, method
) -> SimulationResult:
    B = t.shape[0]
    ref = _block(tau_ref, np.ascontiguousarray(t.T), B, False).T.copy()
    lo = np.array([p.alpha_min for p in profiles])[:, None]
    hi = np.array([p.alpha_max for p in profiles])[:, None]
    with np.errstate(invalid="ignore"):
        out = (alpha < lo - 1e-12) | (alpha > hi + 1e-12)
    first = np.where(out.any(axis=1), t[np.arange(B), np.argmax(out, axis=1)], np.nan)
    # a range exit between samples: report the time of the next sample at the latest
    t_hit = np.where(hit & np.isnan(first), t[:, -1], first)
    t_hit = np.where(hit, t_hit, np.nan)
    return SimulationResult(
        t=t,
        tau=tau,
        tau_ref=ref,
        current=current,
        alpha=alpha,
        dt=dt,
        hit_range_limit=np.asarray(hit, dtype=bool),
        t_range_limit=t_hit,
        nonfinite=np.asarray(nonfinite, dtype=bool),
        t_nonfinite=t_nonfinite,
        labels=labels,
        method=method,
    )


def _simulate_solve_ivp(
    actuator, profiles, ctrls, tau_ref, motion, theta0, omega0, dt, n_steps, record_every,
    labels, rtol, atol,
) -> SimulationResult:  # fmt: skip
    from scipy.integrate import solve_ivp

    if any(c.sampled for c in ctrls):
        raise SimulationError("method 'solve_ivp' supports continuous controllers only")
    B = len(profiles)
    steps = np.arange(0, n_steps + 1, record_every)
    if steps[-1] != n_steps:
        steps = np.append(steps, n_steps)
    breaks = tuple(getattr(tau_ref, "breakpoints", ()))
    tau_out = np.empty((B, steps.size))
    i_out = np.empty_like(tau_out)
    alpha_out = np.empty_like(tau_out)
    hit = np.zeros(B, dtype=bool)
    nonfinite = np.zeros(B, dtype=bool)
    t_nonfinite = np.full(B, np.nan)
    for b in range(B):
        p, c, act = profiles[b], ctrls[b], actuator[b]
        n = act.n

        def signals(t, b=b):
            tt = np.full(B, t)
            ref = float(np.broadcast_to(tau_ref(tt), (B,))[b])
            if motion is None:
                return ref, 0.0, 0.0
            q, qd = motion(tt)
            return ref, float(np.broadcast_to(q, (B,))[b]), float(np.broadcast_to(qd, (B,))[b])

        def fun(t, x, p=p, c=c, signals=signals, act=act):
            ref, q, qd = signals(t)
            n = act.n
            alpha = x[0] / n - q
            i = float(c.current(ref, alpha, x[1] / n - qd))
            tau = float(p.tau(alpha, extrapolate=True))
            return [x[1], (act.g_m * i - tau / n - act.R_m * x[1]) / act.I_m]

        t_eval = steps * dt[b]
        t_end = n_steps * dt[b]
        edges = [0.0, *[tb for tb in breaks if 0.0 < tb < t_end], t_end]
        x = np.array([theta0[b], omega0[b]])
        states = np.full((2, steps.size), np.nan)
        for lo, hi_t in itertools.pairwise(edges):
            last = hi_t == t_end
            # stop just before a jump so that the right-hand side never sees it
            end = hi_t if last else hi_t - 1e-10
            sel = (t_eval >= lo - 1e-12) & ((t_eval <= hi_t) if last else (t_eval < hi_t - 1e-12))
            # trial steps of the adaptive solver may overflow the profile: they are rejected
            with np.errstate(all="ignore"):
                sol = solve_ivp(
                    fun, (lo, end), x, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
                    first_step=min(float(dt[b]), end - lo),
                )  # fmt: skip
            if sol.status != 0 or not np.all(np.isfinite(sol.y)):
                nonfinite[b] = True
                t_nonfinite[b] = lo
                break
            states[:, sel] = sol.sol(np.clip(t_eval[sel], lo, end))
            x = sol.y[:, -1]
        tt = t_eval
        refs = np.array([signals(ti)[0] for ti in tt])
        qs = np.array([signals(ti)[1] for ti in tt])
        qds = np.array([signals(ti)[2] for ti in tt])
        alpha = states[0] / n - qs
        alpha_out[b] = alpha
        tau_out[b] = p.tau(alpha, extrapolate=True)
        i_out[b] = c.current(refs, alpha, states[1] / n - qds)
        hit[b] = bool(np.any(~p.in_range(alpha[np.isfinite(alpha)])))
    t = dt[:, None] * steps[None, :]
    return _finish(
        t, tau_out, i_out, alpha_out, tau_ref, dt, hit, nonfinite, t_nonfinite, profiles,
        labels, "solve_ivp",
    )  # fmt: skip
