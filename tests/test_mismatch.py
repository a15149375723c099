"""Model mismatch (issue 9): the ``[plant]`` section makes the simulated spring differ from the
``[profile]`` the controllers believe. The step response of a softer plant differs from the
matched one in the expected direction, by the steady state derived here, and equals a run built
by hand with the replaced spring; every study simulates the replaced plant; the shipped
``prototype_mismatch`` config runs; bad input is one line naming the field."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nsea_control import ConfigError, SinhProfile, TableProfile, load_config
from nsea_control.build import (
    actuator_model,
    controllers_from_config,
    plant_profile,
    profile_from_config,
)
from nsea_control.cli import main
from nsea_control.experiments import comparison_plants, step_study
from nsea_control.model import ActuatorModel
from nsea_control.sim import StepSignal, simulate

SCALE = 0.5
SCALED = ["plant.profile='scaled'", f"plant.stiffness_scale={SCALE}"]
LEVELS = [(0.0, 1.0), (4.0, 5.0), (-2.0, 3.0)]


def _study(over):
    cfg = load_config("paper_sim", [*over, "experiments.step.duration_s=0.3"])
    return cfg, step_study(cfg, levels=LEVELS, controllers=["gs", "low"], progress=False)


def test_the_plant_section_replaces_the_plants_spring_and_keeps_the_controllers():
    cfg = load_config("paper_sim", SCALED)
    assert actuator_model(cfg).spring.describe()["k0"] == pytest.approx(30.0 * SCALE)
    for ctrl in controllers_from_config(cfg).values():
        assert ctrl.profile.describe()["k0"] == 30.0
    plants = comparison_plants(cfg)  # bode and transparency: the non-linear plant is replaced,
    assert plants[0].model.spring.describe()["k0"] == pytest.approx(30.0 * SCALE)
    assert plants[0].controller.profile.describe()["k0"] == 30.0
    for p in plants[1:]:  # the linear comparison SEAs keep their own springs
        assert p.model.spring is p.controller.profile
    assert not load_config("paper_sim").plant.on
    base = load_config("paper_sim")
    assert plant_profile(base).describe() == profile_from_config(base).describe()


def test_a_softer_plant_settles_where_the_fooled_controller_puts_it_and_equals_a_hand_run():
    """The controllers read the deflection through their belief ``tau_c = tau_p / s``: at rest
    ``g_m (N_FF r - N1 tau_p/s) = tau_p/n``, so the plant's torque settles at
    ``tau_p = g_m N_FF r / (1/n + g_m N1/s)``, below a positive reference for ``s < 1`` (the
    matched loop settles at ``r``). The study's trajectories equal a simulation built here with
    ``SinhProfile(s k0, lam, alpha_max)`` as the plant's spring."""
    _, matched = _study([])
    cfg, soft = _study(SCALED)
    act = cfg.actuator
    ctrls = controllers_from_config(cfg, ["gs", "low"])
    tau_to = soft.tau_to
    for j, name in enumerate(soft.controller):
        c = ctrls[name]
        want = act.g_m * c.N_FF * tau_to[j] / (1 / act.n + act.g_m * c.N1 / SCALE)
        assert soft.simulation.tau[j, -1] == pytest.approx(want, rel=1e-4, abs=1e-6)
        assert matched.simulation.tau[j, -1] == pytest.approx(tau_to[j], abs=1e-4)
        if tau_to[j] > 0:
            assert soft.simulation.tau[j, -1] < 0.75 * tau_to[j]  # a factor 2 softer: far off

    # the softer plant is slower: more time to 90 % of its own final change
    def t90(sim, j):
        y = sim.tau[j]
        y0, y1 = y[0], y[-1]
        return sim.t[j][np.argmax((y - y0) / (y1 - y0) >= 0.9)]

    for j in range(len(soft.controller)):
        assert t90(soft.simulation, j) > t90(matched.simulation, j)

    p = cfg.profile
    plant = ActuatorModel.paper(act, SinhProfile(p.k0 * SCALE, p.lam, p.alpha_max))
    batch = [ctrls[n] for n in soft.controller]
    sim = soft.simulation
    dt = float(sim.t[0, 1] - sim.t[0, 0])
    n_steps = round(float(sim.t[0, -1]) / dt)
    t_step = round(cfg.step.t_step_s / dt) * dt
    hand = simulate(plant, batch, StepSignal(soft.tau_from, soft.tau_to, t_step), dt=dt,
                    n_steps=n_steps, n_scenarios=len(batch), record=("tau",))  # fmt: skip
    np.testing.assert_allclose(hand.tau, sim.tau, rtol=0, atol=1e-12)


def test_a_measured_style_plant_table_is_read_with_line_numbered_errors(tmp_path):
    good = tmp_path / "plant.csv"
    good.write_text("# a measured-style table\nalpha_deg,tau_Nm\n0,0\n5,2.5\n10,6.0\n")
    cfg = load_config("paper_sim", ["plant.profile='csv'", f"plant.profile_csv='{good}'"])
    spring = actuator_model(cfg).spring
    assert isinstance(spring, TableProfile)
    assert float(spring.tau(np.radians(5.0))) == pytest.approx(2.5)
    bad = tmp_path / "bad.csv"
    bad.write_text("alpha_deg,tau_Nm\n0,0\n5,2.5\n6,2.0\n")
    cfg = load_config("paper_sim", ["plant.profile='csv'", f"plant.profile_csv='{bad}'"])
    with pytest.raises(ConfigError, match=r"bad\.csv: line 4: tau not strictly increasing"):
        actuator_model(cfg)
    with pytest.raises(ConfigError, match=r"plant\.profile_csv: no such file"):
        load_config("paper_sim", ["plant.profile='csv'", f"plant.profile_csv='{tmp_path}/x.csv'"])
    with pytest.raises(ConfigError, match=r"plant\.profile_csv: is required for profile = 'csv'"):
        load_config("paper_sim", ["plant.profile='csv'"])
    with pytest.raises(ConfigError, match=r"plant\.stiffness_scale: 0\.5 is used by profile = "
                       "'scaled' only"):  # fmt: skip
        load_config("paper_sim", ["plant.stiffness_scale=0.5"])
    with pytest.raises(ConfigError, match=r"plant\.profile: unknown value 'measured'"):
        load_config("paper_sim", ["plant.profile='measured'"])


def test_the_shipped_mismatch_config_puts_the_generated_table_under_the_model(tmp_path, capsys):
    """``prototype_mismatch``: the controllers believe the prototype's element, the plant is the
    table beside the config (regenerated by its script to the byte), softer at the top."""
    import importlib.util
    from pathlib import Path

    script = Path(__file__).parent / "data" / "make_prototype_measured_csv.py"
    spec = importlib.util.spec_from_file_location("make_csv", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    cfg = load_config("prototype_mismatch")
    assert Path(cfg.plant.profile_csv).read_text() == mod.text()
    assert "GENERATED, not measured" in Path(cfg.plant.profile_csv).read_text()
    belief, plant = profile_from_config(cfg), actuator_model(cfg).spring
    assert isinstance(plant, TableProfile)
    a = np.radians(9.5)
    assert float(plant.k(a)) < 0.7 * float(belief.k(a))
    assert float(plant.k(0.0)) == pytest.approx(float(belief.k(0.0)), rel=0.05)
    out = tmp_path / "s"
    assert main(["step", "prototype_mismatch", "--out", str(out)]) == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    results = summary["results"]
    assert {r["controller"] for r in results} == {"gs", "low", "high"}
