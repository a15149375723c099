"""The scipy reference: each scenario integrated by ``solve_ivp`` (DOP853) on the same compiled
closed-loop derivative as the batch integrator (:mod:`.closed_loop`).

Integration is split at the signals' breakpoints (so that the adaptive solver never steps across
a jump) and, for a sampled controller, at its sample instants, where the controller's compiled
sample hook sets the held command. Records are read from the dense output at the same sample
times as the batch integrator's; step figures and fundamentals come from the offline functions of
:mod:`nsea_control.metrics` on those records.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.integrate import solve_ivp

from .._jit import state_template
from ..controllers.kernels import control_sample_eval, control_start_eval
from ..controllers.layout import D_TAU_NOISE, D_TAU_PREV, N_D
from ..metrics import fundamental, step_metrics
from ..model import Blob
from ..model.actuator import plant_eval
from ..model.layout import N_Y, PF_SCENARIO
from ..model.sensors import BUFFER_ZERO, exact_rows, sensor_sample, sensor_start
from .channels import CHANNELS, N_CH
from .closed_loop import closed_loop_batch, drive_sample_row
from .equilibrium import equilibrium_state
from .result import SimulationResult

__all__ = ["simulate_reference"]

_RTOL, _ATOL = 1e-10, 1e-12


class _Scenario:
    """One scenario's packed rows and signals, with the closed loop as Python callables.

    The integrated vector is the plant's states, then the continuous law's state (if any); a
    sampled controller's states advance at its samples.
    """

    def __init__(self, model, ctrl, tau_ref, motion, b: int, B: int, key: int) -> None:
        blob = Blob()
        self.pf = model.pack(blob)
        self.pf[PF_SCENARIO] = key
        self.pf_exact = exact_rows(self.pf)
        self.p = tuple(float(v) for v in self.pf)
        self.buf = BUFFER_ZERO
        self.cf = ctrl.pack(blob)
        self.blob = blob.array()
        self.nx = model.n_states
        self.nz = 0 if ctrl.sampled else ctrl.n_states
        self.template = state_template(self.nx)
        self.ctrl, self.tau_ref, self.motion, self.b, self.B = ctrl, tau_ref, motion, b, B
        self.held = 0.0
        self.d = np.zeros(N_D)
        self.drive_Ts = getattr(model.drive, "Ts", None)
        self.volts = 0.0

    def signals(self, t: float) -> tuple[float, float, float]:
        tt = np.full(self.B, t)
        r = float(np.broadcast_to(self.tau_ref(tt), (self.B,))[self.b])
        q, qd = (float(np.broadcast_to(v, (self.B,))[self.b]) for v in self.motion(tt))
        return r, q, qd

    def evaluate(self, t: float, v: np.ndarray):
        """``(dv, channel values)`` at ``(t, v)``."""
        r, q, qd = self.signals(t)
        x = np.ascontiguousarray(v[: self.nx])
        z = np.array([float(v[self.nx]) if self.nz else 0.0])
        ds, res = np.zeros((1, self.nx + 1)), np.zeros((1, 6))
        closed_loop_batch(self.pf, self.cf, self.blob, x[None], z, np.array([[r, q, qd]]),
                          self._hold(), self.template, ds, res)  # fmt: skip
        tau, i, u, q, qd, volts = res[0]
        ds = ds[0]
        out, exact = np.zeros(1 + N_Y), np.zeros(1 + N_Y)
        plant_eval(self.pf, self.blob, x, 0.0, q, qd, self.template, np.zeros(self.nx), out)
        plant_eval(self.pf_exact, self.blob, x, 0.0, q, qd, self.template, np.zeros(self.nx),
                   exact)  # fmt: skip
        if self.ctrl.sampled:
            read = self.d[D_TAU_PREV]
        else:
            read = float(self.ctrl.profile.tau(out[1], extrapolate=True))
        ch = np.array([tau, r, i, exact[1], tau - r, u, q, qd, v[1], read, out[1], volts])
        return ds[: self.nx + self.nz], ch

    def _hold(self) -> tuple[bool, float, bool, float]:
        return (self.ctrl.sampled, self.held, self.drive_Ts is not None, self.volts)

    def drive_sample(self, t: float, v: np.ndarray) -> np.ndarray:
        """The current loop's sample at ``t``: holds its voltage, returns the state after it."""
        r, q, qd = self.signals(t)
        x = np.ascontiguousarray(v[: self.nx])
        out = np.zeros(self.nx)
        z = float(v[self.nx]) if self.nz else 0.0
        self.volts = float(drive_sample_row(self.pf, self.cf, self.blob, x, z,
                                            np.array([r, q, qd]), self._hold(), self.template,
                                            out))  # fmt: skip
        v = v.copy()
        v[: self.nx] = out
        return v

    def _sensed(self, t: float, v: np.ndarray) -> tuple[np.ndarray, float]:
        r, q, qd = self.signals(t)
        out = np.zeros(1 + N_Y)
        x = np.ascontiguousarray(v[: self.nx])
        plant_eval(self.pf, self.blob, x, 0.0, q, qd, self.template, np.zeros(self.nx), out)
        return out[1:], r

    def start(self, x0: np.ndarray) -> np.ndarray:
        y, r = self._sensed(0.0, x0)
        out = np.zeros(1 + N_D)
        control_start_eval(self.cf, self.blob, y, r, out)
        self.d = out[1:].copy()
        self.buf = sensor_start(self.p, tuple(float(v) for v in y), BUFFER_ZERO)
        v = np.zeros(self.nx + self.nz)
        v[: self.nx] = x0
        if self.nz:
            v[self.nx] = out[0]
        return v

    def sample(self, t: float, v: np.ndarray) -> None:
        y, r = self._sensed(t, v)
        k = round(t * self.ctrl.rate_hz)
        y, self.d[D_TAU_NOISE], self.buf = sensor_sample(self.p, tuple(float(v) for v in y), k,
                                                         self.buf)  # fmt: skip
        self.held = float(control_sample_eval(self.cf, self.blob, np.array(y), r, self.d))


def _edges(sc: _Scenario, t_end: float, dt: float) -> list[float]:
    edges = {0.0, t_end}
    edges.update(tb for tb in getattr(sc.tau_ref, "breakpoints", ()) if 0.0 < tb < t_end)
    periods = [1.0 / sc.ctrl.rate_hz] if sc.ctrl.sampled else []
    if sc.drive_Ts is not None:
        periods.append(sc.drive_Ts)
    for Ts in periods:
        edges.update(np.arange(1, int(np.floor(t_end / Ts + 1e-9)) + 1) * Ts)
    return sorted(e for e in edges if e <= t_end)


def _integrate(sc: _Scenario, s: np.ndarray, t_eval: np.ndarray, dt: float):
    """Channel values at ``t_eval`` (NaN after a failure) and the failure time."""
    t_end = float(t_eval[-1])
    out = np.full((N_CH, t_eval.size), np.nan)
    Ts = 1.0 / sc.ctrl.rate_hz if sc.ctrl.sampled else None
    edges = _edges(sc, t_end, dt)
    jumps = {float(tb) for tb in getattr(sc.tau_ref, "breakpoints", ())}
    for lo, hi in itertools.pairwise(edges):
        if Ts is not None and abs(lo / Ts - round(lo / Ts)) < 1e-9:
            sc.sample(lo, s)
        if sc.drive_Ts is not None and abs(lo / sc.drive_Ts - round(lo / sc.drive_Ts)) < 1e-9:
            s = sc.drive_sample(lo, s)
        last = hi == t_end
        # stop short of a jump of the signals (the solver must not sample past it); a sample
        # instant is reached exactly (the held values change only in the sample hook)
        end = hi - 1e-10 if (not last and hi in jumps) else hi
        sel = (t_eval >= lo - 1e-12) & ((t_eval <= hi) if last else (t_eval < hi - 1e-12))
        with np.errstate(all="ignore"):
            sol = solve_ivp(lambda t, v: sc.evaluate(t, v)[0], (lo, end), s, method="DOP853",
                            rtol=_RTOL, atol=_ATOL, dense_output=True,
                            first_step=min(dt, end - lo))  # fmt: skip
        if sol.status != 0 or not np.all(np.isfinite(sol.y)):
            return out, lo
        for j in np.flatnonzero(sel):
            out[:, j] = sc.evaluate(float(t_eval[j]), sol.sol(min(max(t_eval[j], lo), end)))[1]
        s = sol.y[:, -1].copy()
    if sc.ctrl.sampled and abs(t_end / Ts - round(t_end / Ts)) < 1e-9:
        sc.sample(t_end, s)
    if sc.drive_Ts is not None and abs(t_end / sc.drive_Ts - round(t_end / sc.drive_Ts)) < 1e-9:
        s = sc.drive_sample(t_end, s)
    out[:, -1] = sc.evaluate(t_end, s)[1]
    return out, np.nan


def simulate_reference(models, ctrls, tau_ref, motion, *, n_steps, dt, x0, record, record_every,
                       step, fundamentals, labels, keys) -> SimulationResult:  # fmt: skip
    """The scipy reference of :func:`nsea_control.sim.simulate` (same arguments, packed;
    ``keys`` the scenarios' noise keys)."""
    B = len(models)
    steps = np.arange(0, n_steps + 1, record_every)
    if steps[-1] != n_steps:
        steps = np.append(steps, n_steps)
    chans = np.full((B, N_CH, steps.size), np.nan)
    t_fail = np.full(B, np.nan)
    q0, qd0 = motion(np.zeros(B))
    for b in range(B):
        sc = _Scenario(models[b], ctrls[b], tau_ref, motion, b, B, int(keys[b]))
        r0 = sc.signals(0.0)[0]
        if x0 is None:
            xb = equilibrium_state(models[b], ctrls[b], r0, float(np.broadcast_to(q0, (B,))[b]),
                                   float(np.broadcast_to(qd0, (B,))[b]))  # fmt: skip
        else:
            xb = np.broadcast_to(np.asarray(x0, dtype=float), (B, models[b].n_states))[b]
        chans[b], t_fail[b] = _integrate(sc, sc.start(xb), steps * dt[b], float(dt[b]))
    limits = np.array([min(c.current_limit_A, m.drive.current_limit_A)
                       for c, m in zip(ctrls, models, strict=True)])  # fmt: skip
    return _reference_result(chans, steps, dt, models, limits, record, step, fundamentals, labels,
                             t_fail)  # fmt: skip


def _reference_result(chans, steps, dt, models, limits, record, step, fundamentals, labels,
                      t_fail):  # fmt: skip
    t = dt[:, None] * steps[None, :]
    alpha = chans[:, 3]
    lo = np.array([m.spring.alpha_min for m in models])[:, None] - 1e-12
    hi = np.array([m.spring.alpha_max for m in models])[:, None] + 1e-12
    with np.errstate(invalid="ignore"):
        out = (alpha < lo) | (alpha > hi)
    hit = out.any(axis=1)
    first = np.where(hit, t[np.arange(t.shape[0]), np.argmax(out, axis=1)], np.nan)
    figures = None
    if step is not None:
        m = step_metrics(t, chans[:, 0], t_step=step.t_step, y_from=step.tau_from,
                         y_to=step.tau_to)  # fmt: skip
        tail = t >= 0.9 * t[:, -1:]
        with np.errstate(invalid="ignore"):
            err = np.max(np.where(tail, np.abs(chans[:, 0] - np.broadcast_to(
                step.tau_to, (t.shape[0],))[:, None]), 0.0), axis=1)  # fmt: skip
        figures = {**{k: getattr(m, k) for k in m.__dataclass_fields__}, "tail_error": err}
    fund = None
    if fundamentals is not None:
        fund = {c: fundamental(t, chans[:, CHANNELS.index(c)], fundamentals.freq_hz,
                               t_start=fundamentals.t_start)
                for c in fundamentals.channels}  # fmt: skip
    with np.errstate(invalid="ignore"):
        saturated = np.any(np.abs(chans[:, 5]) >= limits[:, None] * (1 - 1e-9), axis=1)
        v_bus = np.array([getattr(m.drive, "V_bus", np.inf) for m in models])
        volts = np.any(
            np.abs(chans[:, CHANNELS.index("voltage")]) >= v_bus[:, None] * (1 - 1e-9), axis=1
        )
    return SimulationResult(
        t=t, records={c: chans[:, CHANNELS.index(c)] for c in record}, dt=dt,
        n_steps=int(steps[-1]), hit_range_limit=hit, t_range_limit=first,
        nonfinite=np.isfinite(t_fail), t_nonfinite=t_fail, saturated=saturated,
        voltage_limited=volts,
        alpha_range=np.stack([np.nanmin(alpha, axis=1), np.nanmax(alpha, axis=1)], axis=1),
        labels=tuple(labels), method="solve_ivp", step=figures, fundamentals=fund,
    )  # fmt: skip
