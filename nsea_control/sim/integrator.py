"""The compiled batch integrator: fixed-step RK4 of plant and controller, all cores.

Every scenario of a batch is one row of the packed arrays (:class:`Batch`): plant, controller and
signal parameters, step ``dt`` and initial state. Scenarios run in parallel on every core
(threads over slices of the batch; the compiled kernel releases the GIL); each
integrates its own steps with its state, parameters and running figures held as tuples of floats
(values in registers, no reference counting), so nothing is kept per step except what is asked
for (:class:`Outputs`): recorded channels every ``record_every`` steps, online step figures and
fundamental sums, and the flags.

One step from ``t_j = j dt``: a sampled controller first takes its sample when ``j`` is a
multiple of its ``sample_every`` steps (the command is held over the sample: zero-order hold),
then a sampled current loop (:class:`~nsea_control.model.motor.CurrentLoopDrive`) takes its
sample on that command when ``j`` is a multiple of its ``drive_every`` steps (the voltage is
held in turn); then the four RK4 stages evaluate the closed loop at ``t_j``, ``t_j + dt/2``
(twice) and ``t_j + dt (1 - 1e-6)`` (so that a step in a signal at ``t_(j+1)`` acts from
``t_(j+1)`` on). The first stage's values are the sample at ``t_j`` that is recorded, analysed
and flagged. A state that becomes NaN or infinite stops the scenario: later samples are NaN.

One kernel per size of the state tuple (4, 8, 16 floats). The smallest is the paper's kernel
(:data:`PAPER_KERNEL_SIZE`, :func:`kernel_size`): the same code specialised, at compile time, to the
paper's composition under a continuous LQR law (:data:`PAPER_PLANT`, :data:`PAPER_LAW`). Its
row slots that select a component (spring family, friction law, drive, gear losses, backlash,
sensors, output side) or a law (kind, sampling, the belief's family, the N1 form, the scheduled
feed-forward), and the current limits of drive and controller (none, as in the paper), are
constants, or one of two constants (the spring families sinh and linear, the
output fixed or imposed), so the compiler removes every branch not taken and the sample hooks
with them; what it keeps varying per scenario are the numbers, the signals, the N2 law and
whether the controller believes the plant's spring. Every other batch
runs on the next size up, whose code is generic: one right-hand side, two specialisations, the
same numbers bit for bit (tested). On the paper's step batch the paper's kernel is about 15 %
faster than the generic code (``BENCHMARKS.md``, "Model core"): the branches it removes are
never taken there, but their code (calls, other component's arithmetic) limits what the compiler
does with the hot path.
"""

from __future__ import annotations

import itertools
import math
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._jit import (
    ROW16,
    ROW48,
    ROW56,
    add,
    axpy,
    njit,
    njit_inline,
    padded_tuple,
    rk4_combine,
    row_tuple,
    tables_address,
    tuple_setitem,
    zeros_like,
)
from .._machine import usable_cores
from ..controllers.estimator import belief
from ..controllers.kernels import control_sample, control_start
from ..controllers.laws import GAIN_CONST
from ..controllers.layout import (
    CF_KIND,
    CF_LIMIT,
    CF_SAME_SPRING,
    CF_SAMPLED,
    CF_SPRING,
    D_TAU_NOISE,
    D_TAU_PREV,
    KIND_LQR,
)
from ..controllers.lqr import LQR_FF_SCHEDULED, LQR_N1_FORM
from ..model.friction import FRICTION_VISCOUS
from ..model.gearbox import deflection
from ..model.layout import (
    PF_ALPHA_MAX,
    PF_ALPHA_MIN,
    PF_BACKLASH_HALF,
    PF_DRIVE,
    PF_DRIVE_LIMIT,
    PF_FRICTION,
    PF_GEAR_LOSS_1,
    PF_N_X,
    PF_OUTPUT,
    PF_SENSORS,
    PF_SPRING,
    PF_V_BUS,
    X_DELTA,
    X_OMEGA,
    Y_ALPHA,
)
from ..model.motor import DRIVE_IDEAL, drive_sample
from ..model.output import OUTPUT_FIXED, OUTPUT_IMPOSED, output_motion
from ..model.sensors import BUFFER_ZERO, sense, sensor_sample, sensor_start
from ..model.spring import SPRING_POLY, SPRING_SINH
from .channels import (
    CH_ALPHA,
    CH_ALPHA_SENSED,
    CH_COMMAND,
    CH_Q,
    CH_Q_DOT,
    CH_TAU,
    CH_TAU_SENSED,
    CH_VOLTAGE,
)
from .closed_loop import closed_loop_derivative, loop_command
from .online import FUND_START, STEP_START, fundamental_update, step_update
from .signals import motion_value, reference_value

__all__ = [
    "FL_DRIVE_LIMIT",
    "FL_RANGE",
    "FL_SATURATED",
    "FL_STOP",
    "FL_T_RANGE",
    "FL_VOLTAGE",
    "N_FLAGS",
    "PAPER_KERNEL_SIZE",
    "PAPER_LAW",
    "PAPER_PLANT",
    "STAGE4",
    "Batch",
    "Outputs",
    "expect_compiled",
    "integrate",
    "kernel_is_cached",
    "kernel_size",
    "paper_composition",
]

STAGE4 = 1.0 - 1e-6
_STAGE_AT = (0.0, 0.5, 0.5, STAGE4)  # the RK4 stages' times, in steps from t_j
STATE4 = (0.0,) * 4
STATE8 = (0.0,) * 8
STATE16 = (0.0,) * 16
FL_RANGE = 0  # the deflection left the spring's range (1.0) at some sample
FL_T_RANGE = 1  # first time it did [s]
FL_STOP = 2  # step whose update became non-finite (-1: none)
FL_SATURATED = 3  # the command reached the controller's current limit at some sample
FL_ALPHA_MIN = 4  # smallest deflection [rad]
FL_ALPHA_MAX = 5  # largest deflection [rad]
FL_VOLTAGE = 6  # the current loop's voltage reached +-V_bus at some sample
FL_DRIVE_LIMIT = 7  # the command reached the drive's current limit at some sample
N_FLAGS = 8
_RANGE_TOL = 1e-12

PAPER_PLANT = (
    (PF_SPRING, (SPRING_SINH, SPRING_POLY)),  # eq 1's sinh spring, or a linear one (poly)
    (PF_FRICTION, (FRICTION_VISCOUS,)),  # eq 7's viscous friction only
    (PF_DRIVE, (DRIVE_IDEAL,)),  # an ideal current source
    (PF_DRIVE_LIMIT, (math.inf,)),  # without a current limit
    (PF_GEAR_LOSS_1, (0.0,)),  # a lossless gearbox
    (PF_BACKLASH_HALF, (0.0,)),  # without backlash
    (PF_SENSORS, (0.0,)),  # exact sensing
    (PF_OUTPUT, (OUTPUT_FIXED, OUTPUT_IMPOSED)),  # no load
)
"""``(slot, values)`` of the plant row that the paper's kernel accepts: its code knows that the
slot holds one of these (a constant, or a choice of two)."""
PAPER_LAW = (
    (CF_KIND, (KIND_LQR,)),
    (CF_SAMPLED, (0.0,)),  # continuous
    (CF_LIMIT, (math.inf,)),  # without a current limit
    (CF_SPRING, (SPRING_SINH, SPRING_POLY)),  # a sinh or linear belief of the spring
    (LQR_N1_FORM, (GAIN_CONST,)),  # a constant N1 (the continuous design)
    (LQR_FF_SCHEDULED, (0.0,)),  # a constant N_FF
)
"""``(slot, values)`` of the controller row that the paper's kernel accepts."""
_SPRINGS = (float(SPRING_SINH), float(SPRING_POLY))
_OUTPUTS = (float(OUTPUT_FIXED), float(OUTPUT_IMPOSED))


class Batch(NamedTuple):
    """Packed inputs of a batch (one row per scenario)."""

    pf: np.ndarray
    """Plant rows, shape (B, N_PF)."""
    cf: np.ndarray
    """Controller rows, shape (B, N_CF)."""
    sf: np.ndarray
    """Signal rows, shape (B, N_SF)."""
    blob: np.ndarray
    """The shared tables."""
    dt: np.ndarray
    """Steps [s], shape (B,)."""
    x0: np.ndarray
    """Initial plant states, shape (B, N_X_MAX)."""
    sample_every: np.ndarray
    """Integration steps per controller sample (0: continuous), shape (B,)."""
    drive_every: np.ndarray
    """Integration steps per current-loop sample (0: no sampled current loop), shape (B,)."""


class Outputs(NamedTuple):
    """What a batch keeps: records, online figures, flags (arrays filled by the kernel)."""

    record_every: int
    rec_channels: np.ndarray
    rec: np.ndarray
    step_spec: np.ndarray
    step_acc: np.ndarray
    fund_channels: np.ndarray
    fund_spec: np.ndarray
    fund_acc: np.ndarray
    flags: np.ndarray


@njit_inline
def _channels(tau, r, i, u, q, q_dot, omega, alpha, v):
    """The channel values (:data:`~nsea_control.sim.channels.CHANNELS`), ``alpha`` the
    physical deflection, ``v`` the winding voltage; the readings are set by :func:`_readings`
    when asked for."""
    return (tau, r, i, alpha, tau - r, u, q, q_dot, omega, 0.0, 0.0, v)


@njit_inline
def _readings(p, c, blob, ch, s, sampled, d):
    """``ch`` with what the controller read: the sensed deflection now, and the torque at the
    last sample (sampled: noise and delay included), else its estimate from the sensed
    deflection now. (Only at recorded instants: a held command does not need the sensors
    between samples.)"""
    alpha = sense(p, s, ch[CH_Q], ch[CH_Q_DOT])[Y_ALPHA]
    if sampled:
        v = d[D_TAU_PREV]
    elif c[CF_SAME_SPRING] > 0.0:
        v = ch[CH_TAU]
    else:
        v = belief(c, blob, alpha)[0]
    return tuple_setitem(tuple_setitem(ch, CH_TAU_SENSED, v), CH_ALPHA_SENSED, alpha)


@njit_inline
def _stage(p, c, blob, sig, s, t, hold):
    """``(ds, channels)`` of the closed loop at time ``t``."""
    r = reference_value(sig, blob, t)
    q, q_dot = motion_value(sig, t)
    ds, tau, i, u, _, q, q_dot, v = closed_loop_derivative(p, c, blob, s, r, q, q_dot, hold)
    return ds, _channels(tau, r, i, u, q, q_dot, s[X_OMEGA], deflection(p, s[X_DELTA]), v)


@njit_inline
def _flags(fl, ch, t, p, limit):
    """The flags tuple ``(range, t_range, saturated, alpha_min, alpha_max, voltage, drive
    limit)`` after a sample."""
    alpha = ch[CH_ALPHA]
    hit, t_hit = fl[0], fl[1]
    out = alpha < p[PF_ALPHA_MIN] - _RANGE_TOL or alpha > p[PF_ALPHA_MAX] + _RANGE_TOL
    if hit == 0.0 and out:
        hit, t_hit = 1.0, t
    u = abs(ch[CH_COMMAND])
    sat = 1.0 if u >= limit * (1.0 - 1e-9) else fl[2]
    volt = 1.0 if abs(ch[CH_VOLTAGE]) >= p[PF_V_BUS] * (1.0 - 1e-9) else fl[5]
    drive = 1.0 if u >= p[PF_DRIVE_LIMIT] * (1.0 - 1e-9) else fl[6]
    return (hit, t_hit, sat, min(fl[3], alpha), max(fl[4], alpha), volt, drive)


@njit_inline
def _analyse(spec, t, ch, step, fund, fund_ch, has_step):
    """The running step figures and fundamental sums after a sample; ``spec = (t_step, y_from,
    y_to, t_tail, f, t_start)``, ``fund_ch = (channel, channel, count)``."""
    if has_step:
        step = step_update(step, t, ch[CH_TAU], (spec[0], spec[1], spec[2], spec[3]))
    if fund_ch[2] > 0:
        fund = (fundamental_update(fund[0], t, ch[fund_ch[0]], spec[4], spec[5]),
                fundamental_update(fund[1], t, ch[fund_ch[1]], spec[4], spec[5]))  # fmt: skip
    return step, fund


@njit
def _specs(out, b):
    """The scenario's analysis specification as plain values (no arrays in the step loop)."""
    has_step = out.step_spec.shape[0] > 0
    nf = out.fund_channels.size
    fund_ch = (out.fund_channels[0] if nf else 0, out.fund_channels[nf - 1] if nf else 0, nf)
    sp = (0.0, 0.0, 0.0, 0.0)
    if has_step:
        row = out.step_spec[b]
        sp = (row[0], row[1], row[2], row[3])
    spec = (sp[0], sp[1], sp[2], sp[3], out.fund_spec[b, 0], out.fund_spec[b, 1])
    return has_step, spec, fund_ch


@njit
def _store(out, b, fl, stop, step, fund):
    """Write a scenario's flags and running figures into ``out``."""
    row = out.flags[b]
    row[FL_RANGE], row[FL_T_RANGE], row[FL_SATURATED] = fl[0], fl[1], fl[2]
    row[4], row[5], row[FL_STOP] = fl[3], fl[4], stop
    row[FL_VOLTAGE], row[FL_DRIVE_LIMIT] = fl[5], fl[6]
    if out.step_spec.shape[0] > 0:
        for k in range(len(step)):
            out.step_acc[b, k] = step[k]
    for c in range(out.fund_channels.size):
        acc = fund[min(c, 1)]
        for k in range(len(acc)):
            out.fund_acc[b, c, k] = acc[k]


@njit
def _wants(rec_ch, fund_ch, code):
    """Whether the channel ``code`` is recorded or analysed."""
    want = fund_ch[2] > 0 and (fund_ch[0] == code or fund_ch[1] == code)
    for kk in range(rec_ch.size):
        want = want or rec_ch[kk] == code
    return want


@njit_inline
def _rec_index(j, every, n_steps):
    """Record slot of step ``j`` (-1: not recorded)."""
    if every > 0 and (j % every == 0 or j == n_steps):
        return j // every + (1 if j == n_steps and j % every else 0)
    return -1


@njit
def _finite(s):
    ok = True
    for m in range(len(s)):
        ok = ok and math.isfinite(s[m])
    return ok


@njit
def _start(bt, b, state):
    """Tuples of a scenario: parameters, signals, initial state, controller states, the
    sensors' delay line."""
    p, c, sig = row_tuple(bt.pf[b], ROW56), row_tuple(bt.cf[b], ROW48), row_tuple(bt.sf[b], ROW16)
    s = padded_tuple(bt.x0[b], int(p[PF_N_X]), state)
    q0, qd0 = motion_value(sig, 0.0)
    q0, qd0 = output_motion(p, s, q0, qd0)
    y = sense(p, s, q0, qd0)
    tables = tables_address(bt.blob)
    z, d = control_start(c, tables, y, reference_value(sig, tables, 0.0))
    return p, c, sig, tuple_setitem(s, len(s) - 2, z), d, sensor_start(p, y, BUFFER_ZERO)


@njit
def _sample(p, c, blob, sig, s, t, d, buf, k):
    """A sampled controller's sample ``k`` at ``t``: ``(held command, next sampled states, next
    delay line)``; the controller reads through the sensors
    (:func:`~nsea_control.model.sensors.sensor_sample`)."""
    q, q_dot = motion_value(sig, t)
    q, q_dot = output_motion(p, s, q, q_dot)
    y, noise, buf = sensor_sample(p, sense(p, s, q, q_dot), k, buf)
    d = tuple_setitem(d, D_TAU_NOISE, noise)
    u, d = control_sample(c, blob, y, reference_value(sig, blob, t), d)
    return u, d, buf


@njit
def _drive_sample(p, c, blob, sig, s, t, hold):
    """A sampled current loop's sample at ``t`` on the controller's command now: ``(held
    voltage, state with the loop's integral advanced)``."""
    q, q_dot = motion_value(sig, t)
    u = loop_command(p, c, blob, s, reference_value(sig, blob, t), q, q_dot, hold)[0]
    return drive_sample(p, s, u)


@njit_inline
def _rk4_step(p, c, blob, sig, s, step, hold):
    """``(state after the step, channels at its start)`` of the RK4 step ``step = (j, dt,
    last)`` from the state ``s`` at ``t_j = j dt`` (``last``: the sample at the end of the run,
    the first stage only)."""
    j, dt, last = step
    h2 = 0.5 * dt
    k = zeros_like(s)
    k1, k23 = k, zeros_like(s, -0.0)
    sm = s
    ch1 = _channels(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    # The four stages share one call site of the (inlined) closed loop, and the stage index
    # selects only numbers (a time, a step): a loop whose body branches on it to pick a state
    # and a slot for its derivative ran about 15 % slower (BENCHMARKS.md, "Model core"), since
    # the processor could not start one stage while the last one still ran. Unrolled, the
    # kernel compiles for four times as long.
    for m in range(1 if last else 4):
        k, ch = _stage(p, c, blob, sig, sm, (j + _STAGE_AT[m]) * dt, hold)
        if m == 0:
            k1, ch1 = k, ch
        elif m < 3:
            k23 = add(k23, k)  # -0 + k2, then + k3: k2 + k3 to the last bit
        sm = axpy(s, (h2, h2, dt, 0.0)[m], k)
    if last:  # no step after the last sample: nothing it could make non-finite
        return s, ch1
    return rk4_combine(s, dt / 6.0, k1, k23, k), ch1


@njit_inline
def _one_of(x, values):
    """``x``, known to the compiler as one of two constants (``x`` is the first or else the
    second): every branch on another value is dead code."""
    return values[0] if x == values[0] else values[1]


@njit_inline
def _paper_rows(p, c):
    """The rows with the values of :data:`PAPER_PLANT` and :data:`PAPER_LAW` as the compiler's
    knowledge (slot by slot with constant indices: a loop over the slots would leave the tuples
    in memory, folding nothing). Rows of the paper's composition are unchanged."""
    p = tuple_setitem(p, PF_SPRING, _one_of(p[PF_SPRING], _SPRINGS))
    p = tuple_setitem(p, PF_FRICTION, float(FRICTION_VISCOUS))
    p = tuple_setitem(p, PF_DRIVE, float(DRIVE_IDEAL))
    p = tuple_setitem(p, PF_DRIVE_LIMIT, math.inf)
    p = tuple_setitem(p, PF_GEAR_LOSS_1, 0.0)
    p = tuple_setitem(p, PF_BACKLASH_HALF, 0.0)
    p = tuple_setitem(p, PF_SENSORS, 0.0)
    p = tuple_setitem(p, PF_OUTPUT, _one_of(p[PF_OUTPUT], _OUTPUTS))
    c = tuple_setitem(c, CF_KIND, float(KIND_LQR))
    c = tuple_setitem(c, CF_SAMPLED, 0.0)
    c = tuple_setitem(c, CF_LIMIT, math.inf)
    c = tuple_setitem(c, CF_SPRING, _one_of(c[CF_SPRING], _SPRINGS))
    c = tuple_setitem(c, LQR_N1_FORM, float(GAIN_CONST))
    return p, tuple_setitem(c, LQR_FF_SCHEDULED, 0.0)


@njit
def paper_rows_eval(pf, cf):
    """Array form of the paper's kernel's fold, in place (the test that it sets exactly
    :data:`PAPER_PLANT` and :data:`PAPER_LAW`)."""
    p, c = _paper_rows(row_tuple(pf, ROW56), row_tuple(cf, ROW48))
    for k in range(len(p)):
        pf[k] = p[k]
    for k in range(len(c)):
        cf[k] = c[k]


@njit
def _run_one(bt, out, b, n_steps, state, general):
    """One scenario; ``general=None``: the paper's kernel (the rows' switches folded to
    :data:`PAPER_PLANT` and :data:`PAPER_LAW`, the sample hooks pruned)."""
    p, c, sig, s, d, buf = _start(bt, b, state)
    if general is None:
        p, c = _paper_rows(p, c)
    blob, dt, every = tables_address(bt.blob), bt.dt[b], bt.sample_every[b]
    sampled = every > 0
    drive_every = bt.drive_every[b]
    limit = c[CF_LIMIT]
    has_step, spec, fund_ch = _specs(out, b)
    rec, rec_ch, rec_every = out.rec, out.rec_channels, out.record_every
    want_reading = _wants(rec_ch, fund_ch, CH_TAU_SENSED) or _wants(rec_ch, fund_ch,
                                                                     CH_ALPHA_SENSED)  # fmt: skip
    fl = (0.0, np.nan, 0.0, np.inf, -np.inf, 0.0, 0.0)
    stop = -1.0
    step, fund = STEP_START, (FUND_START, FUND_START)
    held, volts = 0.0, 0.0
    nan = _channels(np.nan, np.nan, np.nan, np.nan, np.nan, np.nan, np.nan, np.nan, np.nan)
    nan = tuple_setitem(tuple_setitem(nan, CH_TAU_SENSED, np.nan), CH_ALPHA_SENSED, np.nan)
    for j in range(n_steps + 1):
        t = j * dt
        if stop >= 0.0:  # the state became non-finite: every later sample is NaN
            ch1 = nan
        else:
            if general is not None:  # pruned, with the hooks it calls, from the paper's kernel
                if sampled and j % every == 0:
                    held, d, buf = _sample(p, c, blob, sig, s, t, d, buf, j // every)
                if drive_every > 0 and j % drive_every == 0:
                    volts, s = _drive_sample(p, c, blob, sig, s, t, (sampled, held, False, 0.0))
            hold = (sampled, held, drive_every > 0, volts)
            s_new, ch1 = _rk4_step(p, c, blob, sig, s, (j, dt, j == n_steps), hold)
            if want_reading:
                ch1 = _readings(p, c, blob, ch1, s, sampled, d)
            fl = _flags(fl, ch1, t, p, limit)
            if _finite(s_new):
                s = s_new
            else:
                stop = j + 1.0
        r = _rec_index(j, rec_every, n_steps)
        for kk in range(rec_ch.size if r >= 0 else 0):
            rec[b, kk, r] = ch1[rec_ch[kk]]
        step, fund = _analyse(spec, t, ch1, step, fund, fund_ch, has_step)
    _store(out, b, fl, stop, step, fund)


@njit(nogil=True)
def _integrate4(bt, out, n_steps, lo, hi):
    """The paper's composition under a continuous LQR law only (:func:`paper_composition`)."""
    for b in range(lo, hi):
        _run_one(bt, out, b, n_steps, STATE4, None)


@njit(nogil=True)
def _integrate8(bt, out, n_steps, lo, hi):
    for b in range(lo, hi):
        _run_one(bt, out, b, n_steps, STATE8, True)


@njit(nogil=True)
def _integrate16(bt, out, n_steps, lo, hi):
    for b in range(lo, hi):
        _run_one(bt, out, b, n_steps, STATE16, True)


_KERNELS = {4: _integrate4, 8: _integrate8, 16: _integrate16}
PAPER_KERNEL_SIZE = 4
"""The state size of the paper's kernel: the two states of eq 7 under a continuous LQR law, the
composition folded into its code (:data:`PAPER_PLANT`, :data:`PAPER_LAW`), no sample hooks. It
compiles in about half the time of the others, which is most of a first run's wait. Any other
batch of that size runs on the next size up, whose padding slots are zeros that no equation
reads: the same numbers (tested)."""


def paper_composition(bt: Batch) -> bool:
    """Whether every scenario of ``bt`` is the paper's composition under a continuous LQR law:
    the rows' switches at :data:`PAPER_PLANT` and :data:`PAPER_LAW` (what the paper's kernel
    takes as constants). The rows say whether a scenario samples: a sampled controller packs
    ``CF_SAMPLED = 1``, a sampled current loop ``PF_DRIVE`` of its own."""
    return all(np.isin(rows[:, slot], values).all()
               for rows, spec in ((bt.pf, PAPER_PLANT), (bt.cf, PAPER_LAW))
               for slot, values in spec)  # fmt: skip


def kernel_size(bt: Batch, state_size: int) -> int:
    """The state size of the kernel that integrates ``bt``: ``state_size`` (that of its largest
    model, :func:`nsea_control._jit.state_template`), or the next one up when that is the
    paper's kernel (:data:`PAPER_KERNEL_SIZE`) and ``bt`` is not its composition
    (:func:`paper_composition`)."""
    if state_size == PAPER_KERNEL_SIZE and not paper_composition(bt):
        return 8
    return state_size


_AHEAD: dict[int, Any] = {}


def expect_compiled(state_size: int, call: Any) -> None:
    """Make the next integration on the kernel of ``state_size`` first wait for
    ``call.result()``: a child compiling that kernel into the disk cache
    (:func:`~nsea_control.sim.ahead.compile_ahead`), so that this process loads it instead of
    compiling it a second time."""
    _AHEAD[state_size] = call


def integrate(bt: Batch, out: Outputs, n_steps: int, state_size: int, workers: int = 0) -> None:
    """Integrate every scenario of the batch ``bt`` over ``n_steps`` steps into ``out``, with
    a stacked state of ``state_size`` floats (:func:`nsea_control._jit.state_template`).

    The kernel is that of :func:`kernel_size`. The scenarios are shared among ``workers``
    threads (default: one per core); the compiled kernel releases the GIL, so the threads run
    in parallel."""
    size = kernel_size(bt, state_size)
    ahead = _AHEAD.pop(size, None)
    if ahead is not None:  # a child compiles this kernel into the disk cache: load it from there
        ahead.result()
    kern = _KERNELS[size]
    B = bt.dt.size
    workers = workers or usable_cores()
    workers = max(1, min(workers, B))
    if workers == 1:
        kern(bt, out, n_steps, 0, B)
        return
    edges = np.linspace(0, B, 4 * workers + 1).astype(int)  # several slices per thread
    with ThreadPoolExecutor(max_workers=workers) as pool:
        jobs = [pool.submit(kern, bt, out, n_steps, int(lo), int(hi))
                for lo, hi in itertools.pairwise(edges) if hi > lo]  # fmt: skip
        for job in jobs:
            job.result()


def kernel_is_cached(state_size: int) -> bool:
    """Whether the kernel of ``state_size`` is compiled in this process or in the disk cache
    (numba's index file of it exists)."""
    import numba

    kern = _KERNELS[state_size]
    if kern.signatures:
        return True
    name = kern.py_func.__name__
    return any(Path(numba.config.CACHE_DIR).glob(f"sim_*/integrator.{name}-*.nbi"))


def kernel(state_size: int):
    """The compiled kernel of a state size (for cache and timing checks). It does not apply
    :func:`kernel_size`: the 4-slot kernel runs any batch as the paper's composition."""
    return _KERNELS[state_size]
