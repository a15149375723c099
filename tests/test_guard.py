"""The RK4 step guard's poles: many (model, controller) pairs linearised together give each
pair's own poles, and the 2 x 2 spectral radius in closed form is LAPACK's."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nsea_control import load_config
from nsea_control.build import actuator_model, controllers_from_config
from nsea_control.profile import scaled_profile
from nsea_control.sim.guard import (
    _largest_eigenvalues,
    _spectral_radius_2x2,
    _window,
    fastest_poles,
    fastest_poles_many,
    loop_jacobians,
)


def _poles_one_by_one(model, controller, spans):
    """The guard's poles as written before the batching: every window's Jacobians from
    :func:`loop_jacobians`, their eigenvalues from LAPACK."""
    alpha, inside = _window(model.spring, np.atleast_1d(np.asarray(spans, dtype=float)))
    J = loop_jacobians(model, controller, alpha, held=controller.sampled)
    mags = np.max(np.abs(np.linalg.eigvals(J)), axis=1)
    return np.max(np.where(inside, mags[None, :], 0.0), axis=1)


@pytest.fixture(scope="module")
def pairs():
    """Loops on four paper plants (the inertia, the gearbox ratio or the spring changed, as a
    Monte Carlo does) under three laws and a sampled one, and a 4-state actuator, each pair with
    spans of its own."""
    cfg = load_config("paper_sim")
    base = actuator_model(cfg)
    lighter = dataclasses.replace(base.motor, I_m=base.motor.I_m * 0.8)
    geared = dataclasses.replace(base.gearbox, n=base.gearbox.n * 1.1)
    models = [base, base.replace(motor=lighter), base.replace(gearbox=geared),  # one spring
              base.replace(spring=scaled_profile(base.spring, 1.3))]  # fmt: skip
    ctrls = list(controllers_from_config(cfg, ["gs", "low", "high"]).values())
    ctrls.append(controllers_from_config(load_config("paper_sim", ["controller.sampled=true"]),
                                         ["gs"])["gs"])  # fmt: skip
    out = []
    for i, m in enumerate(models):
        for j, c in enumerate(ctrls):
            out.append((m, c, [2.0 + i + j, 12.0, np.inf][: 1 + (i + j) % 3]))
    proto = load_config("prototype_200hz")  # a 4-state actuator: Jacobians of another size
    out.insert(5, (actuator_model(proto), controllers_from_config(proto, ["gs"])["gs"], [5.0]))
    return out


def test_many_pairs_linearised_together_have_each_pairs_own_poles(pairs):
    together = fastest_poles_many([(m, c) for m, c, _ in pairs], [s for *_, s in pairs])
    assert len(together) == len(pairs)
    for (m, c, spans), poles in zip(pairs, together, strict=True):
        expected = _poles_one_by_one(m, c, spans)
        assert poles.shape == expected.shape
        np.testing.assert_allclose(poles, expected, rtol=1e-12)
        np.testing.assert_array_equal(poles, fastest_poles(m, c, spans))  # not its neighbours'


def test_the_poles_move_with_the_plant_and_the_law(pairs):
    """A net for the batching: a pair that took another pair's model or law would not move
    (rows: plant, inertia, gearbox, spring; columns: gs, low, high, sampled gs)."""
    paper = [(m, c) for m, c, _ in pairs if m.n_states == 2]
    poles = fastest_poles_many(paper, [[np.inf]] * len(paper))
    values = np.array([float(p[0]) for p in poles]).reshape(4, 4)
    assert np.all(np.abs(np.diff(values, axis=0)) > 1e-6 * values[1:])  # I_m changes them
    assert np.all(np.abs(np.diff(values[:, :3], axis=1)) > 1e-6 * values[:, 1:3])  # laws too


def test_the_spectral_radius_of_2x2_matrices_in_closed_form_is_lapacks():
    rng = np.random.default_rng(3)
    J = rng.standard_normal((4000, 2, 2))
    J[:1000] *= 10.0 ** rng.uniform(-200, 200, (1000, 1, 1))  # any scale, squares overflowing
    J[1000:1500, 0, 1] = 0.0  # triangular: real eigenvalues on the diagonal
    J[1500:2000, 1, 0] = -np.abs(J[1500:2000, 0, 1]) * 5.0  # complex pairs
    J[2000:2001] = 0.0
    J[2001:2002] = [[-3.0, 1.0], [0.0, -3.0]]  # a repeated eigenvalue
    J[2002:2003] = [[0.0, 1.0], [-1e4, -2.0e2]]  # a stiff loop: well-damped pair
    expected = np.max(np.abs(np.linalg.eigvals(J)), axis=1)
    scale = np.max(np.abs(J.reshape(len(J), 4)), axis=1)
    got = _spectral_radius_2x2(J)
    assert np.all(np.abs(got - expected) <= 1e-12 * np.maximum(scale, 1e-300))
    assert got[2000] == 0.0
    assert got[2001] == pytest.approx(3.0, rel=1e-15)


def test_non_finite_jacobians_go_to_lapack_which_refuses_them_as_before():
    J = [np.array([[[0.0, 1.0], [np.nan, -2.0]]]), np.eye(2)[None] * 4.0]
    with pytest.raises(np.linalg.LinAlgError):
        _largest_eigenvalues(J)
    np.testing.assert_array_equal(_largest_eigenvalues(J[1:])[0], [4.0])


def test_pairs_checked_in_blocks_have_the_poles_of_each_pair_alone(pairs, monkeypatch):
    from nsea_control.sim import guard

    monkeypatch.setattr(guard, "GUARD_BLOCK", 3)  # blocks of 3, the last one short
    loops, spans = [(m, c) for m, c, _ in pairs], [s for *_, s in pairs]
    got = list(guard.iter_fastest_poles(loops, spans))
    assert len(got) == len(pairs)
    for (m, c), s, poles in zip(loops, spans, got, strict=True):
        np.testing.assert_array_equal(poles, fastest_poles(m, c, s))


def test_a_block_lapack_refuses_is_redone_pair_by_pair_so_the_refusal_comes_at_its_pair(
    pairs, monkeypatch
):
    from nsea_control.sim import guard

    loops, spans = [(m, c) for m, c, _ in pairs[:3]], [s for *_, s in pairs[:3]]
    first = fastest_poles(*loops[0], spans[0])
    many = guard.fastest_poles_many

    def refused(*args):
        raise np.linalg.LinAlgError("Array must not contain infs or NaNs")

    def one(model, controller, s):  # the second pair's Jacobian is the non-finite one
        if (model, controller) == loops[1]:
            refused()
        return many([(model, controller)], [s])[0]

    monkeypatch.setattr(guard, "fastest_poles_many", refused)
    monkeypatch.setattr(guard, "fastest_poles", one)
    poles = guard.iter_fastest_poles(loops, spans)
    np.testing.assert_array_equal(next(poles), first)  # the pair before it is still checked
    with pytest.raises(np.linalg.LinAlgError):
        next(poles)


def test_a_sampled_controllers_step_guard_sees_the_plant_alone_with_its_command_held():
    """Between samples the command is held, so the guard's poles are the plant's own
    (:meth:`ActuatorModel.linearize` with the command fixed), not the continuous law's loop."""
    from nsea_control.sim.guard import _window, fastest_pole

    cfg = load_config("paper_sim")
    model = actuator_model(cfg)
    gs = controllers_from_config(cfg)["gs"]
    sampled = gs.sampled_at(1000.0)
    alpha = _window(model.spring, np.array([np.inf]))[0]
    plant_alone = 0.0
    for a in alpha:
        x0 = np.zeros(model.n_states)
        x0[0] = model.gearbox.n * model.gearbox.input_deflection(a)
        A = np.asarray(model.linearize(x0, 0.0).A)
        plant_alone = max(plant_alone, float(np.max(np.abs(np.linalg.eigvals(A)))))
    assert fastest_pole(model, sampled) == pytest.approx(plant_alone, rel=1e-6)
    assert abs(fastest_pole(model, gs) / plant_alone - 1.0) > 1e-3  # the law's loop differs
