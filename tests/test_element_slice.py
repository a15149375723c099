"""Slice model (eqs 4-6): symmetry, stiffness, trends, arc coefficient, 3-D agreement."""

from __future__ import annotations

import math

import numpy as np
import pytest

import nsea_control
from nsea_control import ElementParams, load_config, profile_from_config
from nsea_control.element import (
    ARC_COEFFICIENT,
    ElementProfile,
    element_profile,
)
from nsea_control.element.design_space import beta_max_study, n_study, r2_study
from nsea_control.element.field3d import element_torque_3d, slice_vs_3d

PROTO = {"a_mm": 12.0, "b_mm": 30.0, "h_mm": 12.0}


@pytest.fixture(autouse=True)
def _tmp_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("NSEA_CACHE_DIR", str(tmp_path / "cache"))


@pytest.fixture
def proto():
    return element_profile(ElementParams(**PROTO, quoted_max_force_N=90.0))


def test_net_torque_is_odd_and_zero_at_rest(proto):
    a = np.linspace(0, proto.alpha_max, 57)
    assert float(proto.tau(0.0)) == 0.0
    assert np.allclose(proto.tau(-a), -proto.tau(a), atol=1e-12)
    assert np.allclose(proto.k(-a), proto.k(a))
    assert np.all(np.diff(proto.tau(a)) > 0)


def test_stiffness_is_the_derivative_of_the_torque(proto):
    a = np.radians(np.linspace(-9.4, 9.4, 25))
    h = 1e-6
    fd = (proto.tau(a + h) - proto.tau(a - h)) / (2 * h)
    assert np.allclose(proto.k(a), fd, rtol=1e-5)


def test_prototype_meets_the_requirement_with_the_quoted_force(proto):
    m = proto.metrics()
    assert m.peak_torque >= 10.0
    assert m.k0 >= 20.0
    assert m.alpha_max_deg == pytest.approx(10.0)
    assert m.k_max == pytest.approx(float(proto.k(math.radians(9.5))))
    assert m.stiffness_ratio == pytest.approx(m.k_max / m.k0)
    assert m.torque_density == pytest.approx(m.peak_torque / (math.pi * 0.06**2 * 0.012))


def test_torque_is_proportional_to_the_force_scale():
    raw = element_profile(ElementParams(**PROTO))
    scaled = element_profile(ElementParams(**PROTO, quoted_max_force_N=90.0))
    a = np.radians([1.0, 5.0, 9.0])
    assert np.allclose(scaled.tau(a) / raw.tau(a), scaled.force.scale)


@pytest.mark.parametrize("shape", ["box", "arc"])
def test_torque_grows_linearly_with_height_for_tall_magnets(shape):
    kw = PROTO if shape == "box" else {"R1_mm": 24.0, "R2_mm": 40.0}
    kw = {k: v for k, v in kw.items() if k != "h_mm"}
    a = np.radians([2.0, 5.0, 9.0])
    hs = (30.0, 60.0, 90.0, 120.0)
    tau = np.array([element_profile(ElementParams(shape=shape, h_mm=h, **kw)).tau(a) for h in hs])
    steps = np.diff(tau, axis=0)
    assert np.allclose(steps, steps[-1], rtol=0.02)  # equal increments: affine in h
    assert np.all((tau[-1] / tau[0] > 2.5) & (tau[-1] / tau[0] < 4.0))  # 4x height: 2.5-4x


def test_more_segments_raise_torque_and_stiffness_but_shrink_the_range():
    study = n_study()
    peak = [m.peak_torque for m in study.metrics]
    k0 = [m.k0 for m in study.metrics]
    kmax = [m.k_max for m in study.metrics]
    rng = [m.alpha_max_deg for m in study.metrics]
    for series in (peak, k0, kmax):
        assert np.all(np.diff(series) > 0)
    assert np.all(np.diff(rng) < 0)
    assert rng == pytest.approx([50.0, 26.0, 12.5, 8.0, 2.0])


def test_torque_and_stiffness_grow_with_R2_for_box_and_arc():
    study = r2_study((50.0, 100.0, 150.0))
    for table in (study.box, study.arc):
        for col in ("magnet_volume_mm3", "tau_max_Nm", "k0_Nm_per_rad", "tau_density_Nm_per_mm3"):
            assert np.all(np.diff(table[col]) > 0), col
    # arc magnets use the area better than boxes
    assert np.all(study.arc["tau_max_Nm"] > study.box["tau_max_Nm"])


def test_beta_max_study_is_eq_1():
    s = beta_max_study((3, 10), n=11, alpha_max_deg_max=20)
    assert np.allclose(np.degrees(s.beta_max[0]), 60 - np.linspace(0, 20, 11))
    assert np.isnan(s.beta_max[1, -1])  # 18 - 20 < 0: no magnet fits


def test_the_shipped_arc_coefficient_is_pinned_by_the_3d_model():
    """The arc profile a config gets (no coefficient passed: the shipped ARC_COEFFICIENT) agrees
    with the full 3-D model; the printed c = 4 would be 2x off. A wrong constant fails this."""
    config = load_config("arc_r40")
    shipped = profile_from_config(config)  # what nsea gains / step / report use
    assert shipped.arc_coefficient == ARC_COEFFICIENT == 2.0
    g = shipped.geometry
    a = np.radians([2.0, 5.0, 8.0])
    tau3d = element_torque_3d(g, a) * shipped.force.scale
    ratio = shipped.tau(a) / tau3d
    assert np.all(np.abs(ratio - 1) < 0.10), ratio
    default = element_profile(ElementParams(shape="arc", R1_mm=24, R2_mm=40))  # unscaled
    ratio = default.tau(a) / element_torque_3d(default.geometry, a)
    assert np.all(np.abs(ratio - 1) < 0.10), ratio
    printed = ElementProfile(g, shipped.force, arc_coefficient=4.0).tau(a) / tau3d
    assert np.allclose(printed, 2.0, rtol=0.1)  # the test tells 2 from 4


def test_slice_and_3d_agree_within_10_percent_on_the_prototype():
    prof = element_profile(ElementParams(**PROTO, quoted_max_force_N=90.0))
    res = slice_vs_3d(prof, n_alpha=41)
    assert res.max_rel_diff < 0.10
    assert res.peak_torque_3d == pytest.approx(prof.tau_max, rel=0.10)
    assert res.k0_3d == pytest.approx(float(prof.k(0.0)), rel=0.10)
    assert np.allclose(res.tau_3d, -res.tau_3d[::-1], atol=1e-6 * prof.tau_max)


def test_element_config_gives_a_profile_usable_by_controller_and_simulator():
    """The element profile of a config drives the scheduled and a fixed-gain controller on the
    non-linear simulator (the public step study): the loop settles where the element says."""
    config = load_config("prototype_box", overrides=["experiments.step.duration_s=0.4"])
    prof = profile_from_config(config)
    assert isinstance(prof, ElementProfile)
    tau = np.linspace(-10.0, 10.0, 21)
    alpha = prof.alpha_of_tau(tau)
    assert np.allclose(prof.tau(alpha), tau, atol=1e-9)
    assert np.all(prof.k_of_tau(tau) >= prof.k(0.0))
    levels = [(0.0, 4.0), (4.0, 9.0)]
    study = nsea_control.step_study(config, levels=levels, controllers=["gs", "low"])
    assert study.controller == ("gs", "gs", "low", "low")
    assert study.status == ("ok",) * 4, study.status
    target = np.array([4.0, 9.0, 4.0, 9.0])
    np.testing.assert_allclose(study.tau_to, target)
    sim = study.simulation
    # the simulated spring is the element: the final deflection is the element's, and the
    # controller's torque estimate (its own element model) equals the physical torque
    np.testing.assert_allclose(sim.alpha[:, -1], prof.alpha_of_tau(target), rtol=1e-4)
    np.testing.assert_allclose(sim.tau[:, -1], target, atol=1e-4)
    assert np.all(np.abs(study.metrics.steady_state_error) < 1e-4)
    # scheduled on the element's stiffness (41 -> 190 Nm/rad over the steps): at 4 -> 9 Nm the
    # GS loop is faster than the fixed low-k design (overdamped on the stiff spring)
    rise = study.metrics.rise_time_s
    assert rise[1] < 0.75 * rise[3], rise
    for name in ("arc_r40", "arc_r63"):
        p = profile_from_config(load_config(name))
        assert p.geometry.shape == "arc"
        assert p.tau_max > 10.0


def test_profile_table_matches_the_slice_model(proto):
    a = np.random.default_rng(0).uniform(-proto.alpha_max, proto.alpha_max, 2000)
    tau, k = proto.torque_stiffness(a)
    assert np.max(np.abs(proto.tau(a) - tau)) < 1e-7 * proto.tau_max
    inside = np.abs(a) < proto.alpha_max - np.radians(0.05)
    assert np.allclose(proto.k(a)[inside], k[inside], rtol=1e-6)
    beyond = np.array([1.05 * proto.alpha_max])
    assert proto.tau(beyond, extrapolate=True) == pytest.approx(proto.torque_stiffness(beyond)[0])
