"""A hand-written, single-purpose compiled kernel of the paper's step batch: the baseline that
the generic integrator is measured against (issue 8, "Speed").

Eq 7 with the sinh spring, the gain-scheduled exact law or a fixed N2, continuous control, fixed
output, a torque step; classical RK4 at a fixed step, the same stage times as the toolbox
(``t + dt/2`` twice, ``t + dt (1 - 1e-6)``). Everything a general simulator carries is left out:
no state arrays (the two states live in registers), no dispatch, no records, no flags; the gains
are folded into a few constants per scenario. Scenarios run in parallel on all cores. Two layouts
are timed and the faster kept: one scenario per loop iteration (``prange`` over scenarios), and
lanes of 8 scenarios advanced in lockstep (so that LLVM may vectorise across scenarios).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

STAGE4 = 1.0 - 1e-6


@njit(inline="always")
def _omega_dot(alpha, alpha_dot, omega, ref, p):
    """Closed-loop motor acceleration; p = (inv_lam, c_tau, c_k, gmI_NFF, A_tau, exact, N2_gm_I,
    two_N1, c, beta, q2r, R_I)."""
    e = math.exp(alpha * p[0])
    ie = 1.0 / e
    tau = p[1] * (e - ie)
    k = p[2] * (e + ie)
    if p[5] > 0.0:
        bk = p[9] * k
        y = bk * (p[7] + bk * p[10])
        n2k = y / (math.sqrt(p[8] * p[8] + y) + p[8]) / p[9] * p[6]
    else:
        n2k = p[6] * k
    return p[3] * ref - p[4] * tau - n2k * alpha_dot - p[11] * omega


@njit(parallel=True, cache=True)
def step_batch_scalar(theta0, before, after, t_step, params, inv_n, dt, n_steps, out):
    """Final torque of every scenario (one scenario per iteration)."""
    for b in prange(theta0.size):
        p = params[b]
        th, w = theta0[b], 0.0
        h2, h6 = 0.5 * dt, dt / 6.0
        for j in range(n_steps):
            t1, t2, t4 = j * dt, (j + 0.5) * dt, (j + STAGE4) * dt
            r1 = after[b] if t1 >= t_step - 1e-12 else before[b]
            r2 = after[b] if t2 >= t_step - 1e-12 else before[b]
            r4 = after[b] if t4 >= t_step - 1e-12 else before[b]
            k1 = _omega_dot(th * inv_n, w * inv_n, w, r1, p)
            w2 = w + h2 * k1
            k2 = _omega_dot((th + h2 * w) * inv_n, w2 * inv_n, w2, r2, p)
            w3 = w + h2 * k2
            k3 = _omega_dot((th + h2 * w2) * inv_n, w3 * inv_n, w3, r2, p)
            w4 = w + dt * k3
            k4 = _omega_dot((th + dt * w3) * inv_n, w4 * inv_n, w4, r4, p)
            th = th + h6 * (w + 2.0 * (w2 + w3) + w4)
            w = w + h6 * (k1 + 2.0 * (k2 + k3) + k4)
        out[b] = params[b, 1] * (math.exp(th * inv_n * p[0]) - math.exp(-th * inv_n * p[0]))


@njit(parallel=True, cache=True)
def step_batch_lanes(theta0, before, after, t_step, params, inv_n, dt, n_steps, out):
    """Final torque of every scenario, 8 scenarios advanced in lockstep per iteration."""
    L = 8
    n_blocks = (theta0.size + L - 1) // L
    for blk in prange(n_blocks):
        lo = blk * L
        m = min(L, theta0.size - lo)
        th = np.empty(L)
        w = np.zeros(L)
        for i in range(m):
            th[i] = theta0[lo + i]
        h2, h6 = 0.5 * dt, dt / 6.0
        for j in range(n_steps):
            t1, t2, t4 = j * dt, (j + 0.5) * dt, (j + STAGE4) * dt
            for i in range(m):
                b = lo + i
                p = params[b]
                r1 = after[b] if t1 >= t_step - 1e-12 else before[b]
                r2 = after[b] if t2 >= t_step - 1e-12 else before[b]
                r4 = after[b] if t4 >= t_step - 1e-12 else before[b]
                x, v = th[i], w[i]
                k1 = _omega_dot(x * inv_n, v * inv_n, v, r1, p)
                w2 = v + h2 * k1
                k2 = _omega_dot((x + h2 * v) * inv_n, w2 * inv_n, w2, r2, p)
                w3 = v + h2 * k2
                k3 = _omega_dot((x + h2 * w2) * inv_n, w3 * inv_n, w3, r2, p)
                w4 = v + dt * k3
                k4 = _omega_dot((x + dt * w3) * inv_n, w4 * inv_n, w4, r4, p)
                th[i] = x + h6 * (v + 2.0 * (w2 + w3) + w4)
                w[i] = v + h6 * (k1 + 2.0 * (k2 + k3) + k4)
        for i in range(m):
            b = lo + i
            a = th[i] * inv_n * params[b, 0]
            out[b] = params[b, 1] * (math.exp(a) - math.exp(-a))


def fold_params(config, controllers: list) -> np.ndarray:
    """Per-scenario constants of :func:`_omega_dot` for GainScheduledLQR / FixedGainLQR."""
    act = config.actuator
    p = config.profile
    gm_I, inv_nI, R_I = act.g_m / act.I_m, 1.0 / (act.n * act.I_m), act.R_m / act.I_m
    rows = []
    for c in controllers:
        exact = getattr(c, "schedule", None) is not None
        row = [1.0 / p.lam, 0.5 * p.k0 * p.lam, 0.5 * p.k0, gm_I * c.N_FF, gm_I * c.N1 + inv_nI]
        if exact:
            q = c.schedule.params
            row += [1.0, gm_I, 2.0 * q["N1"], q["c"], q["beta"], q["q2_over_R"], R_I]
        else:
            row += [0.0, gm_I * c.N2_fixed, 0.0, 0.0, 1.0, 0.0, R_I]
        rows.append(row)
    return np.array(rows)
