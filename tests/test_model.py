"""The actuator model: components composed into one state layout and one compiled right-hand
side, checked against eq 7 written out here, against hand-derived state-space models of the
composition, and against the design model of eq 8."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from nsea_control import ActuatorParams, SinhProfile, linear_plant, load_config
from nsea_control.build import actuator_model, linear_profile, profile_from_config
from nsea_control.model import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    ActuatorModel,
    ImposedMotion,
    ViscousFriction,
)
from nsea_control.profile import PolynomialProfile, TableProfile

ACT = ActuatorParams()
SINH = SinhProfile(30.0, 0.0413, np.radians(10))


def _springs():
    return {
        "sinh": SINH,
        "polynomial": PolynomialProfile([30.0, 4000.0, 2e5], 0.17),
        "table": TableProfile(np.linspace(0, 0.17, 12), 30 * np.sinh(np.linspace(0, 0.17, 12))),
        "element": profile_from_config(load_config("prototype_box")),
    }


def eq7(x, i, q_dot, spring):
    """Eq 7 with the relative angle delta = theta - n q, written out independently."""
    delta, omega = x
    alpha = delta / ACT.n
    tau = float(spring.tau(alpha, extrapolate=True))
    return [omega - ACT.n * q_dot, (ACT.g_m * i - tau / ACT.n - ACT.R_m * omega) / ACT.I_m]


@pytest.mark.parametrize("kind", ["sinh", "polynomial", "table", "element"])
def test_the_compiled_right_hand_side_is_eq_7_for_every_spring_family(kind):
    spring = _springs()[kind]
    model = ActuatorModel.paper(ACT, spring)
    rng = np.random.default_rng(3)
    for _ in range(20):
        alpha = rng.uniform(spring.alpha_min, spring.alpha_max) * 0.95
        x = [ACT.n * alpha, rng.normal() * 20.0]
        i, q_dot = rng.normal() * 3.0, rng.normal()
        got = model.rhs(x, i, [0.0, q_dot])
        np.testing.assert_allclose(got, eq7(x, i, q_dot, spring), rtol=1e-12, atol=1e-9)


def test_outputs_are_the_spring_torque_and_the_exact_sensed_signals():
    model = ActuatorModel.paper(ACT, SINH, output="imposed")
    x, w = [4.3 * 0.05, 12.0], [0.2, 0.5]
    out = dict(zip(OUTPUT_NAMES, model.outputs(x, w), strict=True))
    alpha = x[0] / ACT.n
    assert out["tau"] == pytest.approx(float(SINH.tau(alpha)), rel=1e-14)
    assert out["y_alpha"] == pytest.approx(alpha, rel=1e-15)
    assert out["y_alpha_dot"] == pytest.approx(x[1] / ACT.n - w[1], rel=1e-14)
    assert out["y_omega"] == x[1]
    assert out["y_theta"] == pytest.approx(x[0] + ACT.n * w[0], rel=1e-15)
    assert (out["y_q"], out["y_q_dot"]) == (0.2, 0.5)


def _hand_derived(k: float) -> ct.StateSpace:
    """The paper's composition linearised by hand at a rest state of stiffness k, in (delta,
    omega): motor (g_m/I_m), friction (-R_m/I_m), gearbox (1/n twice), spring (k), output
    (delta' = omega - n q'), exact sensing."""
    I_m, R_m, g_m, n = ACT.I_m, ACT.R_m, ACT.g_m, ACT.n
    A = [[0.0, 1.0], [-k / (n * n * I_m), -R_m / I_m]]
    B = [[0.0, 0.0, -n], [g_m / I_m, 0.0, 0.0]]
    C = [[k / n, 0], [1 / n, 0], [0, 1 / n], [0, 1], [1, 0], [0, 0], [0, 0]]
    D = np.zeros((7, 3))
    D[2, 2], D[4, 1], D[5, 1], D[6, 2] = -1.0, n, 1.0, 1.0
    return ct.ss(A, B, C, D)


@pytest.mark.parametrize("tau0", [0.0, 4.0, 9.0])
def test_linearize_equals_the_hand_derived_state_space_of_the_composition(tau0):
    model = ActuatorModel.paper(ACT, SINH, output="imposed")
    sys = model.linearize(model.state_at_rest(tau0), tau0 / (ACT.g_m * ACT.n))
    ref = _hand_derived(float(SINH.k_of_tau(tau0)))
    assert sys.input_labels == list(INPUT_NAMES)
    assert sys.output_labels == list(OUTPUT_NAMES)
    for got, want in zip((sys.A, sys.B, sys.C, sys.D), (ref.A, ref.B, ref.C, ref.D), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-9)


def test_a_component_change_reaches_the_linearisation():
    """Friction is one component: ten times R_m is ten times the damping entry."""
    model = ActuatorModel.paper(ACT, SINH)
    heavy = model.replace(friction=ViscousFriction(R_m=10 * ACT.R_m))
    x = model.state_at_rest(3.0)
    assert heavy.linearize(x).A[1, 1] == pytest.approx(10 * model.linearize(x).A[1, 1], rel=1e-9)


@pytest.mark.parametrize("tau0", [1.0, 8.0])
def test_linearised_model_in_torque_coordinates_is_the_design_model_eq_8(tau0):
    """At rest, tau = k alpha and tau_dot = k omega / n: the similarity T = diag(k/n, k/n)."""
    model = ActuatorModel.paper(ACT, SINH)
    k = float(SINH.k_of_tau(tau0))
    lin = model.linearize(model.state_at_rest(tau0))
    T = np.eye(2) * k / ACT.n
    ref = linear_plant(ACT, k)
    np.testing.assert_allclose(T @ lin.A @ np.linalg.inv(T), ref.A, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(T @ lin.B[:, :1], ref.B, rtol=1e-8)


def test_linear_spring_model_is_exactly_linear_and_its_dc_gain_is_g_m_n():
    model = actuator_model(load_config("paper_sim"), spring=linear_profile(80.0, 0.5))
    lin = model.linearize(model.state_at_rest(0.0))
    tau_per_amp = ct.dcgain(ct.ss(lin.A, lin.B[:, :1], lin.C[:1], lin.D[:1, :1]))
    assert float(tau_per_amp) == pytest.approx(ACT.g_m * ACT.n, rel=1e-9)


def test_iosystem_runs_the_compiled_rhs_in_python_control():
    model = ActuatorModel.paper(ACT, SINH)
    sys = model.iosystem()
    x0 = model.state_at_rest(2.0)
    i0 = 2.0 / (ACT.g_m * ACT.n)
    np.testing.assert_allclose(sys.updfcn(0.0, x0, [i0, 0.0, 0.0], {}), [0.0, 0.0], atol=1e-9)
    U = np.vstack([np.full(11, 1.1 * i0), np.zeros((2, 11))])
    resp = ct.input_output_response(sys, np.linspace(0, 0.01, 11), U, x0)
    assert resp.outputs[0, -1] > 2.0  # more current, more torque


def test_model_describes_its_components():
    d = ActuatorModel.paper(ACT, SINH).describe()
    assert set(d) == {"motor", "drive", "friction", "gearbox", "spring", "output", "sensors"}
    assert d["friction"] == {"component": "ViscousFriction", "R_m": ACT.R_m}
    assert d["spring"]["kind"] == "sinh"
    assert ActuatorModel.paper(ACT, SINH, output="imposed").output == ImposedMotion()
