"""``nsea design``: the requirement-driven design search over a magnet catalogue.

The search runs here on a slice of the catalogue (a few sizes, N and alpha_max values) so that
the whole file stays within seconds; the full catalogue is timed by
``benchmarks/bench_design_search.py`` (BENCHMARKS.md).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from nsea_control import load_config
from nsea_control.analysis.loop import bandwidth_rad_s, closed_loop, frequency_response
from nsea_control.build import actuator_model, element_profile_from_config, scheduled_controller
from nsea_control.cli import main
from nsea_control.element import GRADES, element_profile
from nsea_control.exceptions import ConfigError
from nsea_control.model import ImposedMotion
from nsea_control.params import ElementParams
from nsea_control.studies.design_search import (
    BoxBatch,
    design_config,
    design_search,
    load_requirements,
    loop_metrics,
    loop_metrics_general,
    pareto_front,
    read_catalog,
    shipped_catalog,
)

SLICE = """\
# a slice of the shipped catalogue, for the tests
length_mm,width_mm,thickness_mm,grades
30,12,12,N42 N52
20,10,5,N42 N52
15,15,8,N52
40,10,5,N52
"""
SPACE = ["search.N_values=[3, 5]", "search.alpha_max_deg_values=[10, 12]", "search.R2_steps=3"]


@pytest.fixture(scope="module")
def slice_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("catalog") / "slice.csv"
    path.write_text(SLICE)
    return path


@pytest.fixture(scope="module")
def prototype_search(slice_csv):
    """The paper's prototype requirements over the catalogue slice."""
    config = load_requirements("prototype", SPACE)
    return design_search(config, read_catalog(slice_csv), top=3, check=False, progress=False)


@pytest.fixture(scope="module")
def prototype_box():
    cfg = load_config("prototype_box")
    return cfg, element_profile_from_config(cfg).metrics()


def test_the_shipped_catalogue_states_its_source_and_lists_the_prototype_magnet():
    text = shipped_catalog().read_text()
    assert "# Source: typical catalogue sizes" in text
    assert "not a copy of any one supplier's list" in text
    cat = read_catalog()
    labels = [cat.label(i) for i in range(len(cat))]
    assert len(cat) >= 30
    assert "N52" in cat.grades[labels.index("30x12x12")]


@pytest.mark.parametrize(
    ("size", "problem"),
    [
        ("1e300", "is out of range"),
        ("-5", "is not a positive size"),
        ("0", "is not a positive size"),
    ],
)
def test_a_catalogue_size_out_of_range_names_its_line(tmp_path, size, problem):
    path = tmp_path / "cat.csv"
    path.write_text(f"length_mm,width_mm,thickness_mm,grades\n30,12,12,N52\n{size},12,12,N52\n")
    with pytest.raises(ConfigError) as err:
        read_catalog(path)
    assert str(err.value) == (f"{path}: line 3: length_mm '{size}' {problem} "
                              "(allowed: 0 < value <= 10000 mm)")  # fmt: skip


def test_the_batch_slice_model_equals_the_element_profile():
    geoms = [(12, 30, 12, 3, 10.0, 60.0), (5, 20, 10, 5, 12.0, 55.0), (8, 15, 15, 8, 6.0, 90.0)]
    a, b, h, N, am, R2 = (np.array(v, dtype=float) for v in zip(*geoms, strict=True))
    batch = BoxBatch(a * 1e-3, b * 1e-3, h * 1e-3, N.astype(int), np.radians(am), R2 * 1e-3,
                     use_cache=False)  # fmt: skip
    nodes = batch.nodes()
    _, tau, k = nodes
    J2 = GRADES["N52"] ** 2  # the batch is at J = 1 T; the pair force scales with J^2
    for j, (aj, bj, hj, Nj, amj, R2j) in enumerate(geoms):
        params = ElementParams(a_mm=aj, b_mm=bj, h_mm=hj, N=Nj, alpha_max_deg=amj, R2_mm=R2j)
        profile = element_profile(params, use_cache=False)
        m = profile.metrics()
        assert tau[j, -1] * J2 == pytest.approx(m.peak_torque, rel=1e-7)
        assert k[j, 0] * J2 == pytest.approx(m.k0, rel=1e-7)
        _, k_max = batch.torque_stiffness(np.array([[math.radians(amj - 0.5)]]), [j])
        assert k_max[0, 0] * J2 == pytest.approx(m.k_max, rel=1e-7)
        target = 0.6 * m.peak_torque
        a0, k0 = batch.alpha_at_torque(np.array([target / J2]), np.array([j]), nodes=nodes)
        want = float(profile.alpha_of_tau(target))
        assert a0[0] == pytest.approx(want, rel=1e-6)
        assert k0[0] * J2 == pytest.approx(float(profile.torque_stiffness(want)[1]), rel=1e-6)


def test_the_closed_form_loop_equals_analysis_loop_of_the_design_config(prototype_box):
    cfg, _ = prototype_box
    profile = element_profile_from_config(cfg)
    model, gs = actuator_model(cfg, spring=profile), scheduled_controller(cfg, profile=profile)
    w = 2 * math.pi * 5.0
    for tau0 in (0.0, 4.0, 9.0):
        k = float(profile.k(profile.alpha_of_tau(tau0)))
        closed = loop_metrics(cfg, np.array([k]), omega_t=w, velocity=0.5)
        general = loop_metrics_general(cfg, np.array([k]), np.array([tau0]), omega_t=w,
                                       velocity=0.5)  # fmt: skip
        bw = bandwidth_rad_s(closed_loop(model, gs, tau0)) / (2 * math.pi)
        moved = closed_loop(model.replace(output=ImposedMotion()), gs, tau0, inputs=("q_dot",))
        err = 0.5 * abs(complex(frequency_response(moved, [w])[0]))
        for got in (closed, general):
            assert got["bandwidth_hz"][0] == pytest.approx(bw, rel=1e-6)
            assert got["transparency_error_Nm"][0] == pytest.approx(err, rel=1e-6)


def test_the_prototype_requirements_find_designs_at_least_as_good_as_the_paper(
    prototype_search, prototype_box
):
    s = prototype_search
    _, proto = prototype_box
    c = s.columns
    assert s.success
    best = s.designs[0]
    assert best.feasible
    assert best.misses == ()
    req = s.requirements
    assert best.row["peak_torque_Nm"] >= req.torque_range_Nm
    assert best.row["k0_Nm_per_rad"] >= req.min_base_stiffness_Nm_per_rad
    assert best.row["alpha_max_deg"] >= req.min_deflection_deg
    # the paper's own geometry is a candidate, judged exactly as the shipped prototype_box
    mine = np.flatnonzero((c["a_mm"] == 12) & (c["b_mm"] == 30) & (c["h_mm"] == 12)
                          & (c["grade"] == "N52") & (c["N"] == 3) & (c["alpha_max_deg"] == 10)
                          & (c["R2_mm"] == 60))  # fmt: skip
    assert mine.size == 1
    assert c["peak_torque_Nm"][mine[0]] == pytest.approx(proto.peak_torque, rel=1e-6)
    assert c["k0_Nm_per_rad"][mine[0]] == pytest.approx(proto.k0, rel=1e-6)
    assert c["feasible"][mine[0]] == 1
    # the best uses no more magnet than the paper's, and some design is at least as good on
    # every stated requirement (torque, base stiffness, deflection) with no more magnet
    volume = 12 * 3 * 12 * 30 * 12  # 4N boxes of 30 x 12 x 12 mm
    assert best.row["magnet_volume_total_mm3"] <= volume
    as_good = ((c["feasible"] == 1) & (c["peak_torque_Nm"] >= proto.peak_torque)
               & (c["k0_Nm_per_rad"] >= proto.k0) & (c["alpha_max_deg"] >= 10)
               & (c["magnet_volume_total_mm3"] <= volume))  # fmt: skip
    assert np.sum(as_good) >= 2  # the paper's geometry and at least one other


def test_the_ranking_and_the_pareto_front(prototype_search):
    s = prototype_search
    c = s.columns
    feasible = np.flatnonzero(c["feasible"] == 1)
    assert sorted(c["rank"][feasible]) == list(range(1, feasible.size + 1))
    assert np.all(c["rank"][c["feasible"] == 0] == 0)
    front = s.pareto
    assert front.size >= 1
    assert np.all(c["feasible"][front] == 1)
    obj = np.stack([c["magnet_volume_total_mm3"], -c[s.bandwidth_column],
                    c["transparency_error_Nm"]], axis=1)[feasible]  # fmt: skip
    assert set(feasible[pareto_front(obj)]) == set(front)
    # nothing feasible dominates a front member
    for i in front:
        better = np.all(obj <= obj[feasible == i], axis=1) & np.any(obj < obj[feasible == i],
                                                                     axis=1)  # fmt: skip
        assert not np.any(better)
    volume_only = load_requirements("prototype", [*SPACE, "requirements.volume_weight=1"])
    s1 = design_search(volume_only, s.catalog, top=1, check=False, progress=False)
    least = np.min(c["magnet_volume_total_mm3"][feasible])
    assert s1.designs[0].row["magnet_volume_total_mm3"] == least


def test_every_requirement_is_judged_with_its_margin(prototype_search):
    c = prototype_search.columns
    m = c["margin_torque_range_Nm"]
    assert np.allclose(m, (c["peak_torque_Nm"] - 10.0) / 10.0)
    assert np.array_equal(c["pass_torque_range_Nm"], (m >= 0).astype(int))
    pruned = c["stage_element_pass"] == 0
    assert np.all(c["loop_evaluated"][~pruned] == 1)


@pytest.fixture(scope="module")
def cli_run(slice_csv, tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "out"
    argv = ["design", "prototype", "--catalog", str(slice_csv), "--out", str(out), "--top",
            "1", "--no-progress", *(x for s in SPACE for x in ("--set", s))]  # fmt: skip
    return main(argv), out


def test_nsea_design_writes_the_results_and_a_config_every_command_loads(cli_run, tmp_path,
                                                                         capsys):  # fmt: skip
    status, out = cli_run
    assert status == 0
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "designs.csv", "pareto.csv", "pareto.png", "design_1.toml",
            "manifest.json"} <= names  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is True
    assert summary["best_config"] == "design_1.toml"
    assert summary["n_candidates"] == len((out / "designs.csv").read_text().splitlines()) - 1
    d = summary["designs"][0]
    assert d["model_rel_diff"] < 1e-6  # the written config's own element is the searched one
    assert all(r["status"] == "ok" for r in d["step"])
    for p in ("0", "9"):  # the non-linear loop's bandwidth against the linearised one
        lin = d["bandwidth_min_hz"] if p == "0" else None
        if lin is not None:
            assert d["bandwidth_nonlinear_hz"][p] == pytest.approx(lin, rel=0.05)
    header = (out / "designs.csv").read_text().splitlines()[0].split(",")
    for key in ("torque_range_Nm", "min_base_stiffness_Nm_per_rad", "min_deflection_deg"):
        assert f"pass_{key}" in header
        assert f"margin_{key}" in header
    design = out / "design_1.toml"
    cfg = load_config(design)
    assert cfg.profile.kind == "element"
    assert cfg.requirements is None
    assert main(["gains", str(design), "--out", str(tmp_path / "g")]) == 0
    assert main(["step", str(design), "--out", str(tmp_path / "s"), "--set",
                 "experiments.step.controllers=['gs']"]) == 0  # fmt: skip
    printed = capsys.readouterr().out
    assert "results in" in printed


def test_requirements_no_design_meets_end_with_the_closest_and_what_they_miss(
    slice_csv, tmp_path, capsys
):
    out = tmp_path / "out"
    argv = [
        "design",
        "prototype",
        "--catalog",
        str(slice_csv),
        "--out",
        str(out),
        "--top",
        "2",
        "--no-check",
        "--no-progress",
        "--set",
        "requirements.max_R2_mm=40",
        "--set",
        "requirements.min_bandwidth_hz=30",
        *(x for s in SPACE for x in ("--set", s)),
    ]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "no design meets the requirements" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is False
    assert summary["n_feasible"] == 0
    closest = summary["closest"]
    assert len(closest) == 2
    assert (out / "closest_1.toml").is_file()
    for d in closest:
        missed = {m["requirement"]: m for m in d["misses"]}
        assert "min_bandwidth_hz" in missed  # 30 Hz is beyond any of these
        bw = missed["min_bandwidth_hz"]
        assert bw["shortfall"] == pytest.approx(30.0 - bw["value"])
        assert bw["shortfall_pct"] == pytest.approx(100 * bw["shortfall"] / 30.0)
        if d["R2_mm"] > 40:
            assert missed["max_R2_mm"]["shortfall"] == pytest.approx(d["R2_mm"] - 40)
    assert "misses by" in printed


def test_the_search_needs_requirements_and_refuses_bad_ones(slice_csv, tmp_path):
    with pytest.raises(ConfigError, match=r"requirements: the config has no \[requirements\]"):
        load_requirements(load_config("paper_sim").file)
    with pytest.raises(ConfigError, match=r"search.grades: \['N35'\] leave no size"):
        design_search(load_requirements("prototype", ["search.grades=['N35']"]),
                      read_catalog(slice_csv), progress=False)  # fmt: skip
    with pytest.raises(ConfigError, match=r"requirements.volume_weight: 2 is out of range"):
        load_requirements("prototype", ["requirements.volume_weight=2"])


def test_a_design_config_carries_the_force_scale_and_the_stiffness_range(prototype_search):
    d = prototype_search.designs[0]
    cfg = design_config(prototype_search.config, d.row, force_scale=0.5)
    profile = element_profile_from_config(cfg)
    assert profile.force.scale == pytest.approx(0.5, rel=1e-12)
    lo, hi = cfg.schedule.k_min, cfg.schedule.k_max
    assert lo <= d.row["k0_Nm_per_rad"]
    assert hi <= d.row["k_max_Nm_per_rad"]
    assert hi > lo
    assert cfg.controller.k_low == int(cfg.controller.k_low)  # "linear_k<k>" names: no '.'


def test_with_extensions_on_the_loops_are_python_controls_of_the_design_config(slice_csv):
    space = ["search.N_values=[3]", "search.alpha_max_deg_values=[10]", "search.R2_steps=2",
             "search.grades=['N52']", "drive.kind='current_loop'"]  # fmt: skip
    config = load_requirements("prototype", space)
    s = design_search(config, read_catalog(slice_csv), top=1, check=False, progress=False)
    assert s.loop_engine.startswith("python-control")
    d = s.designs[0]
    cfg = d.config
    assert cfg.drive.kind == "current_loop"
    profile = element_profile_from_config(cfg)
    model, gs = actuator_model(cfg, spring=profile), scheduled_controller(cfg, profile=profile)
    for tau0 in (0.0, 9.0):
        bw = bandwidth_rad_s(closed_loop(model, gs, tau0)) / (2 * math.pi)
        assert d.row[f"bandwidth_at_{tau0:g}Nm_hz"] == pytest.approx(bw, rel=1e-5)
    closed = loop_metrics(cfg, np.array([d.row["k_at_0Nm_Nm_per_rad"]]), omega_t=1.0, velocity=1)
    assert closed["bandwidth_hz"][0] != pytest.approx(d.row["bandwidth_at_0Nm_hz"], rel=1e-3)


def test_an_axial_height_requirement_keeps_the_blocks_of_that_side(slice_csv):
    space = ["search.N_values=[3]", "search.alpha_max_deg_values=[10]", "search.R2_steps=1"]
    config = load_requirements("prototype", [*space, "requirements.h_mm=12"])
    s = design_search(config, read_catalog(slice_csv), top=1, check=False, progress=False)
    c = s.columns
    assert set(c["h_mm"][c["pass_h_mm"] == 1]) == {12.0}
    assert np.all(c["pass_h_mm"][c["h_mm"] != 12.0] == 0)
    off = np.flatnonzero(c["h_mm"] == 10.0)[0]
    assert c["margin_h_mm"][off] == pytest.approx(-2.0 / 12.0)
