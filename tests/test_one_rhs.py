"""No physics equation of the model is written twice: a change of one component's term in its
own module changes every path that evaluates the model (issue 8, item 1).

The friction term is replaced in ``nsea_control.model.friction`` (three times the viscous term
plus a constant 1 mNm) in a fresh interpreter with numba's JIT disabled (so that the compiled
functions run as Python and see the replacement), and then each path is asked what it sees:
the batch integrator, the scipy reference, the linearisation, the equilibrium solver and the
step guard. Every one of them must see the new term.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

BIAS = 1e-3
SCRIPT = textwrap.dedent(
    f"""
    import json
    import numpy as np
    import nsea_control.model.friction as friction
    viscous = friction.friction_torque
    friction.friction_torque = lambda pf, omega: 3.0 * viscous(pf, omega) + {BIAS}

    from nsea_control import Config
    from nsea_control.build import actuator_model, scheduled_controller
    from nsea_control.sim import StepSignal, fastest_pole, simulate
    from nsea_control.sim.equilibrium import equilibrium_state
    from nsea_control.sim.guard import loop_jacobians

    cfg = Config()
    model, gs = actuator_model(cfg), scheduled_controller(cfg)
    ref = StepSignal(1.0, 2.0, 0.01)
    kw = dict(n_steps=300, dt=1e-4)
    rk4 = simulate(model, gs, ref, **kw)
    ivp = simulate(model, gs, ref, method="solve_ivp", **kw)
    x = model.state_at_rest(1.0)
    print(json.dumps({{
        "rk4_tau": rk4.tau[0].tolist(),
        "ivp_tau": ivp.tau[0].tolist(),
        "A11": float(model.linearize(x).A[1, 1]),
        "x_rest": equilibrium_state(model, gs, 1.0).tolist(),
        "pole": fastest_pole(model, gs, tau_span=4.0),
        "guard_jacobian": loop_jacobians(model, gs, [0.05], held=False)[0].tolist(),
    }}))
    """
)


@pytest.fixture(scope="module")
def patched():
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True,
                         check=True, timeout=600)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def unpatched():
    from nsea_control import Config
    from nsea_control.build import actuator_model, scheduled_controller
    from nsea_control.sim import StepSignal, simulate
    from nsea_control.sim.guard import loop_jacobians

    cfg = Config()
    model, gs = actuator_model(cfg), scheduled_controller(cfg)
    res = simulate(model, gs, StepSignal(1.0, 2.0, 0.01), n_steps=300, dt=1e-4)
    return {"cfg": cfg, "tau": res.tau[0], "gs": gs,
            "guard_jacobian": loop_jacobians(model, gs, [0.05], held=False)[0]}  # fmt: skip


def test_the_batch_integrator_and_the_scipy_reference_see_the_new_friction(patched, unpatched):
    rk4, ivp = np.array(patched["rk4_tau"]), np.array(patched["ivp_tau"])
    np.testing.assert_allclose(rk4, ivp, atol=1e-8)
    assert np.abs(rk4 - unpatched["tau"]).max() > 1e-3


def test_the_linearisation_sees_the_new_friction(patched, unpatched):
    act = unpatched["cfg"].actuator
    assert patched["A11"] == pytest.approx(-3.0 * act.R_m / act.I_m, rel=1e-9)


def test_the_equilibrium_solver_sees_the_new_friction(patched, unpatched):
    """At rest the bias needs holding current: g_m i = tau/n + c with i = N_FF r - N1 tau,
    so the torque settles at r - c / (g_m N1 + 1/n)."""
    act, gs = unpatched["cfg"].actuator, unpatched["gs"]
    tau_rest = float(gs.profile.tau(patched["x_rest"][0] / act.n))
    expected = 1.0 - BIAS / (act.g_m * gs.N1 + 1.0 / act.n)
    assert tau_rest == pytest.approx(expected, abs=1e-10)
    assert patched["rk4_tau"][0] == pytest.approx(expected, abs=1e-10)  # the run starts there


def test_the_step_guard_sees_the_new_friction(patched, unpatched):
    """The guard's closed-loop Jacobian carries the extra damping -2 R_m / I_m (the pole
    magnitude of this underdamped loop is its natural frequency, which friction does not move)."""
    act = unpatched["cfg"].actuator
    J_new, J_old = np.array(patched["guard_jacobian"]), unpatched["guard_jacobian"]
    assert J_new[1, 1] - J_old[1, 1] == pytest.approx(-2.0 * act.R_m / act.I_m, rel=1e-6)
    np.testing.assert_allclose(J_new[:, 0], J_old[:, 0], rtol=1e-9)
    assert patched["pole"] > 0


DAMP, PUSH = 0.3, 0.2
LOAD = ["load.J_L=0.01", "load.b_L=0.05", "load.k_env=200"]
LOAD_SCRIPT = textwrap.dedent(
    f"""
    import json
    import nsea_control.model.output as output
    load = output.load_acceleration
    output.load_acceleration = lambda p, tau, q, qd: (load(p, tau, q, qd)
                                                       + ({PUSH} - {DAMP} * qd) * p[21])

    from nsea_control import load_config
    from nsea_control.build import actuator_model, scheduled_controller
    from nsea_control.sim import StepSignal, simulate
    from nsea_control.sim.equilibrium import equilibrium_state
    from nsea_control.sim.guard import loop_jacobians

    cfg = load_config("paper_sim", {LOAD!r})
    model, gs = actuator_model(cfg), scheduled_controller(cfg)
    ref = StepSignal(1.0, 2.0, 0.01)
    kw = dict(n_steps=300, dt=1e-4, record=("tau", "q"))
    rk4 = simulate(model, gs, ref, **kw)
    ivp = simulate(model, gs, ref, method="solve_ivp", **kw)
    print(json.dumps({{
        "rk4_q": rk4.records["q"][0].tolist(),
        "ivp_q": ivp.records["q"][0].tolist(),
        "A33": float(model.linearize(model.state_at_rest(1.0)).A[3, 3]),
        "x_rest": equilibrium_state(model, gs, 1.0).tolist(),
        "guard_jacobian": loop_jacobians(model, gs, [0.05], held=False)[0].tolist(),
    }}))
    """
)


def test_the_load_equation_is_written_once():
    """The same proof for the load: extra damping and a push in ``output.load_acceleration``
    reach the batch integrator, the scipy reference, the linearisation, the equilibrium solver
    and the step guard (the PF slot 21 read by the patch is 1/J_L)."""
    from nsea_control import load_config
    from nsea_control.build import actuator_model, scheduled_controller
    from nsea_control.model.layout import PF_INV_J_L
    from nsea_control.sim import StepSignal, simulate
    from nsea_control.sim.guard import loop_jacobians

    assert PF_INV_J_L == 21
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", LOAD_SCRIPT], env=env, capture_output=True,
                         text=True, check=True, timeout=600)  # fmt: skip
    got = json.loads(out.stdout.strip().splitlines()[-1])
    cfg = load_config("paper_sim", LOAD)
    model, gs = actuator_model(cfg), scheduled_controller(cfg)
    plain = simulate(model, gs, StepSignal(1.0, 2.0, 0.01), n_steps=300, dt=1e-4,
                     record=("q",)).records["q"][0]  # fmt: skip
    rk4, ivp = np.array(got["rk4_q"]), np.array(got["ivp_q"])
    np.testing.assert_allclose(rk4, ivp, atol=1e-10)
    assert np.abs(rk4 - plain).max() > 1e-4
    J_L, b_L, k_env = 0.01, 0.05, 200.0
    assert got["A33"] == pytest.approx(-(b_L + DAMP) / J_L, rel=1e-8)
    tau_rest = float(gs.profile.tau(got["x_rest"][0] / cfg.actuator.n))
    assert got["x_rest"][2] == pytest.approx((tau_rest + PUSH) / k_env, rel=1e-9)
    J_old = loop_jacobians(model, gs, [0.05], held=False)[0]
    assert np.array(got["guard_jacobian"])[3, 3] - J_old[3, 3] == pytest.approx(
        -DAMP / J_L, rel=1e-6
    )
