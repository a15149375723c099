"""The energy identity of a run (issue 9): with the ideal current source the drive's electrical
power is the motor's mechanical power ``g_m i omega`` (no copper-loss state), and over a run

    integral (g_m i omega + tau_d q_dot) dt
        = integral (tau_f(omega) omega + b_L q_dot^2) dt
          + Delta (I_m omega^2 / 2 + J_L q_dot^2 / 2 + E_spring(alpha) + k_env q^2 / 2)

to 1e-6 relative. The run is the batch integrator's (fine step, every sample recorded, Simpson's
rule over the records); the friction law, the spring energy ``E = k0 lam^2 (cosh(alpha/lam) - 1)``
and the powers are written out here, so a wrong sign or a missing term anywhere in the model's
right-hand side breaks the balance."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import simpson

from nsea_control import load_config
from nsea_control.build import actuator_model, controllers_from_config
from nsea_control.sim import StepSignal, simulate

FRICTION = ["friction.tau_c_Nm=0.02", "friction.tau_s_Nm=0.03", "friction.w_s_rad_s=1",
            "friction.w_eps_rad_s=0.02"]  # fmt: skip
LOAD = ["load.J_L=0.01", "load.b_L=0.05", "load.k_env=200", "load.tau_d_Nm=0.5"]
RECORD = ("current", "omega", "alpha", "q", "q_dot")


def _balance(cfg, levels, *, dt=1e-5, n_steps=20_000):
    """Per scenario: the input energy, the residual of the identity and the size of its terms."""
    act, p, fr, ld = cfg.actuator, cfg.profile, cfg.friction, cfg.load
    model = actuator_model(cfg)
    ctrls = list(controllers_from_config(cfg).values())
    levels = np.asarray(levels, dtype=float)
    batch = [c for c in ctrls for _ in levels]
    lv = np.tile(levels, (len(ctrls), 1))
    res = simulate(model, batch, StepSignal(lv[:, 0], lv[:, 1], 0.01), n_steps=n_steps, dt=dt,
                   record=RECORD)  # fmt: skip
    i, w, alpha, q, qd = (res.records[c] for c in RECORD)
    t = res.t[0]
    loaded = np.isfinite(ld.J_L)
    J_L, b_L, k_env, tau_d = (ld.J_L, ld.b_L, ld.k_env, ld.tau_d_Nm) if loaded else (0, 0, 0, 0)
    if fr.on:
        static = fr.tau_c_Nm + (fr.tau_s_Nm - fr.tau_c_Nm) * np.exp(-((w / fr.w_s_rad_s) ** 2))
        tau_f = static * np.tanh(w / fr.w_eps_rad_s) + act.R_m * w
    else:
        tau_f = act.R_m * w
    p_in = act.g_m * i * w + tau_d * qd
    p_loss = tau_f * w + b_L * qd**2
    stored = (0.5 * act.I_m * w**2 + 0.5 * J_L * qd**2 + 0.5 * k_env * q**2
              + p.k0 * p.lam**2 * (np.cosh(alpha / p.lam) - 1.0))  # fmt: skip
    e_in = simpson(p_in, x=t, axis=1)
    e_loss = simpson(p_loss, x=t, axis=1)
    delta = stored[:, -1] - stored[:, 0]
    scale = simpson(np.abs(p_in), x=t, axis=1)
    return e_in, e_in - e_loss - delta, scale, e_loss, delta


@pytest.mark.parametrize("extensions", ["friction", "load", "friction+load"])
def test_energy_in_is_losses_plus_the_change_of_stored_energy(extensions):
    """Steps up and down of gs, low and high, each composition: to 1e-6 of the input energy."""
    over = (FRICTION if "friction" in extensions else []) + (LOAD if "load" in extensions else [])
    cfg = load_config("paper_sim", over)
    _e_in, residual, scale, e_loss, delta = _balance(cfg, [[0.0, 5.0], [9.0, 1.0], [-2.0, 3.0]])
    assert np.all(scale > 0.05)  # joules moved: a meaningful balance
    assert np.all(e_loss > 1e-3 * scale)  # losses and stored energy both take part
    assert np.all(np.abs(delta) > 1e-3 * scale)
    np.testing.assert_array_less(np.abs(residual), 1e-6 * scale)
