"""Tests of the whole-study report: outcomes, summary, self-contained page, CLI, browser check."""

from __future__ import annotations

import base64
import json
import math
import re
import shutil
import subprocess
from html.parser import HTMLParser

import pytest
from _tools import missing_tool

import nsea_control
import nsea_control.report as report_mod
from nsea_control import STUDIES, ConfigError, SimulationError, build_report, load_config
from nsea_control.cli import main
from nsea_control.report import ReportTable, _records_tables, report_html

# Small grids keep the simulation studies quick; the report takes grids from the config.
QUICK = [
    "experiments.tracking.n_freqs=4",
    "experiments.transparency.n_freqs=4",
    "experiments.step.duration_s=0.3",
]
SIM = {"step": "step_study", "bode": "tracking_study", "transparency": "transparency_study"}
RECORD_KEYS = {
    "step": {"controller", "tau_from_Nm", "tau_to_Nm", "rise_time_s", "settling_time_s"},
    "bode": {"plant", "offset_Nm", "bandwidth_hz"},
    "transparency": {"plant", "tau_ref_Nm", "freq_hz", "error_amp_Nm"},
}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick_config():
    return load_config("paper_sim", overrides=QUICK)


@pytest.fixture(scope="module")
def quick_report(quick_config):
    return build_report(quick_config, progress=False, background=("certify",))


@pytest.fixture(scope="module")
def quick_page(quick_report):
    return quick_report.to_html()


class _PageParser(HTMLParser):
    """Collects images, external references and the rows of every table."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[str] = []
        self.external: list[str] = []
        self.tables: list[int] = []
        self._depth = 0
        self._in_body = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("src", "href"):
            v = a.get(key) or ""
            if re.match(r"^(https?:)?//", v):
                self.external.append(v)
        if tag == "link":
            self.external.append(a.get("href") or "<link>")
        if tag == "img":
            self.images.append(a.get("src") or "")
        if tag == "table":
            self.tables.append(0)
        if tag == "tbody":
            self._in_body = True
        if tag == "tr" and self._in_body:
            self.tables[-1] += 1

    def handle_endtag(self, tag):
        if tag == "tbody":
            self._in_body = False


def test_outcomes_cover_every_study(quick_report):
    assert tuple(o.name for o in quick_report.outcomes) == STUDIES
    assert quick_report["gains"].status == "ran"
    # paper_sim has no [element] section: skipped, with the reason
    element = quick_report["element"]
    assert element.status == "skipped"
    assert "[element]" in element.reason
    assert quick_report.success


@pytest.mark.parametrize("study", sorted(SIM))
def test_simulation_studies_run_with_their_records_and_tables(quick_report, study):
    outcome = quick_report[study]
    assert outcome.status == "ran", outcome.reason
    records = outcome.summary["results"]
    assert records
    assert RECORD_KEYS[study] <= set(records[0])
    assert outcome.tables
    assert all(t.rows for t in outcome.tables)


CERTIFY_TABLES = ("certify", "certify_physical", "certify_assumptions")


def test_certificate_section_has_verdicts_tables_figures_and_summary(quick_report):
    outcome = quick_report["certify"]
    assert outcome.status == "ran", outcome.reason
    # headline: the verdict per mode, every loop named under its verdict
    head = outcome.headline
    assert head.startswith("continuous 7/7 certified for every motion (any rate: gs-exact, "
                           "gs-fit, gs-lut, low, pid, dob; to 15.1 rad/s: high); "
                           "200 Hz 1/8")  # fmt: skip
    assert "frozen-unstable: gs-exact from k = 275.1 Nm/rad" in head
    assert "low from k = 158.7 Nm/rad" in head
    assert "to 3.76 rad/s: dob; any rate: gs_d" in head  # the DOB and gs_d are stable at 200 Hz
    assert "|alpha_dot| = 11.1 rad/s" in head
    tables = {t.name: t for t in outcome.tables}
    assert tuple(tables) == CERTIFY_TABLES
    verdicts = tables["certify"]
    assert [(r[0], r[1]) for r in verdicts.rows] == [
        (c, m) for c in ("gs-exact", "gs-fit", "gs-lut", "low", "high", "pid", "dob")
        for m in ("continuous", "200 Hz")
    ] + [("gs_d", "200 Hz")]  # fmt: skip
    row = dict(zip(verdicts.headers, verdicts.rows[8], strict=True))  # high, continuous
    assert row["nu* [Nm/(rad s)]"] == pytest.approx(6.0e4, rel=0.05)  # bisection to 5 %
    assert row["alpha_dot* [rad/s]"] == pytest.approx(15.07, rel=0.01)
    assert row["certified every motion"] is True
    assert verdicts.rows[0][6:8] == ("any", "any")  # gs-exact continuous: a common P
    assert verdicts.rows[1][6:8] == (None, None)  # gs-exact 200 Hz: frozen-unstable
    assert verdicts.rows[1][-1].startswith("not certified: frozen-time unstable")
    physical = dict((r[0], r[1]) for r in tables["certify_physical"].rows)
    assert physical["stiffness rate bound nu_max [Nm/(rad s)]"] == pytest.approx(8.045e4, rel=1e-3)
    assert any("k_hat = k" in r[0] for r in tables["certify_assumptions"].rows)
    # summary: what `nsea certify` writes to summary.json (inf as "inf")
    s = outcome.summary
    assert set(s) == {"physical", "assumptions", "results", "all_certified_every_motion",
                      "certify_runtime_s", "left_out"}  # fmt: skip
    assert s["left_out"] == {}
    assert s["all_certified_every_motion"] is False
    assert s["results"][0]["nu_star_Nm_per_rad_s"] == "inf"
    assert s["results"][0]["verdict"].startswith("certified for every motion")
    figures = outcome.figures()
    assert len(figures) == 2  # spectral abscissa / radius over k, certified rate
    assert figures[0].axes[0].get_ylabel() == "spectral abscissa [1/s]"


def test_a_config_the_sampled_data_design_refuses_leaves_gs_d_out_of_the_certificate():
    """At 10 Hz (below the pathological rate of k = 300 Nm/rad) gs_d cannot be designed; the
    other fourteen loops are certified and the section says why gs_d is not among them."""
    from nsea_control.studies.certificate import certificate_page

    page = certificate_page(load_config("paper_sim", overrides=["controller.rate_hz=10"]))
    reason = page.summary()["left_out"]["gs_d"]
    assert reason.startswith("--set: controller.rate_hz: 10 Hz samples the stiffest grid point")
    assert page.headline().endswith(f"gs_d left out: {reason}")
    verdicts, _, assumptions = page.tables()
    assert len(verdicts.rows) == 14
    assert "gs_d" not in {row[0] for row in verdicts.rows}
    assert assumptions.rows[0] == (f"gs_d left out: {reason}",)


def test_summary_merges_studies(quick_report):
    d = quick_report.to_dict()
    for key in STUDIES:
        assert key in d
        assert d["studies"][key]["status"] in report_mod.STATUSES
    assert d["element"] is None
    assert "element" in d["skipped"]
    assert d["gains"]["N_FF"] == pytest.approx(4.494, rel=1e-3)
    assert set(d["gains"]["fit_errors"]) >= {"power", "exact", "lut"}
    assert d["version"] == nsea_control.__version__
    assert d["config_name"] == "paper_sim"
    json.dumps(d, allow_nan=False)


def test_page_is_self_contained(quick_report, quick_page):
    parser = _PageParser()
    parser.feed(quick_page)
    assert parser.external == []
    assert "<script src" not in quick_page
    ran = [o for o in quick_report.outcomes if o.ran]
    assert len(parser.images) >= len(ran)
    for src in parser.images:
        prefix = "data:image/png;base64,"
        assert src.startswith(prefix)
        assert base64.b64decode(src[len(prefix) :]).startswith(PNG_MAGIC)
    assert parser.tables
    assert all(n > 0 for n in parser.tables), parser.tables


def test_page_shows_config_version_runtime_and_skips(quick_report, quick_page):
    assert "[experiments.tracking]" in quick_page
    assert "n_freqs = 4" in quick_page
    assert f"nsea-control {nsea_control.__version__}" in quick_page
    assert re.search(r"run time</th><td>[0-9.]+ s", quick_page)
    assert "Not run (skipped)" in quick_page
    assert "no [element] section" in quick_page
    for o in quick_report.outcomes:
        assert f'id="{o.name}" data-status="{o.status}"' in quick_page


ELEMENT_TOML = """
[element]
shape = "box"
N = 3
alpha_max_deg = 10.0
R1_mm = 30.0
R2_mm = 60.0
a_mm = 12.0
b_mm = 30.0
h_mm = 12.0
grade = "N52"
quoted_max_force_N = 90.0

[profile]
kind = "element"
"""


def test_element_study_runs_on_a_config_with_a_magnet_element(tmp_path):
    path = tmp_path / "proto.toml"
    path.write_text(ELEMENT_TOML)
    rep = build_report(load_config(path), studies=["element", "gains"], progress=False)
    outcome = rep["element"]
    assert outcome.status == "ran", outcome.reason
    s = outcome.summary
    # the prototype of SPEC section 2: about +-10 Nm, k0 >= 20 Nm/rad, 10 deg; at contact the
    # closing pairs carry the quoted 90 N at every radius: N F0 (R1 + R2)/2 = 12.15 Nm, less what
    # the opening side takes back (a factor 2 error fails)
    closing = 3 * 90.0 * (0.030 + 0.060) / 2
    assert 0.9 * closing < s["peak_torque_Nm"] < closing
    assert s["peak_torque_Nm"] == pytest.approx(11.30, rel=0.005)
    assert s["k0_Nm_per_rad"] == pytest.approx(32.09, rel=0.01)
    assert s["alpha_max_deg"] == pytest.approx(10.0)
    assert s["k_max_Nm_per_rad"] > s["k0_Nm_per_rad"]
    profile = next(t for t in outcome.tables if t.name == "element_profile")
    assert all(math.isfinite(v) for row in profile.rows for v in row)
    assert len(outcome.figures()) >= 1
    assert rep["gains"].status == "ran"


def test_config_usable_by_some_studies_runs_those_and_says_why(tmp_path):
    # a step level beyond the profile's torque range (+-42 Nm): the step study refuses it
    cfg = load_config("paper_sim", overrides=[*QUICK, "experiments.step.levels_Nm=[[0, 50]]"])
    rep = build_report(cfg, studies=["gains", "step"], progress=False)
    assert rep["gains"].status == "ran"
    assert rep["step"].status == "skipped"
    assert "50" in rep["step"].reason
    assert "step" in rep.to_dict()["skipped"]


def test_study_errors_skip_or_fail_without_hiding_others(monkeypatch, quick_config):
    def bad_level(config, progress):
        raise SimulationError("step level 0 -> 99 Nm is beyond the profile's range")

    def crash(config, progress):
        raise RuntimeError("boom")

    registered = report_mod._runner
    replaced = {"step": bad_level, "bode": crash}
    monkeypatch.setattr(report_mod, "_runner", lambda name: replaced.get(name) or registered(name))
    rep = build_report(quick_config, studies=["gains", "step", "bode"], progress=False)
    assert [o.status for o in rep.outcomes] == ["ran", "skipped", "failed"]
    assert "99 Nm" in rep["step"].reason
    assert rep["bode"].reason == "internal error: RuntimeError: boom"
    assert not rep.success
    assert "step skipped" in rep.message
    page = report_html(rep, {})
    assert "internal error: RuntimeError: boom" in page


def test_a_study_run_in_a_forked_child_gives_the_outcome_run_here(quick_config):
    """``background``: the same summary, tables, headline and figure bytes as in-process; the
    certificate (run aside in every report of this module) travels back whole."""
    from functools import partial

    from nsea_control.background import ForkedCall, can_fork
    from nsea_control.plotting.base import render_pngs

    call = ForkedCall(partial(report_mod._run_one, "gains", quick_config, False))
    aside = call.result()
    assert call.from_child == can_fork()
    here = report_mod._run_one("gains", quick_config, False)
    assert (aside.status, aside.headline, aside.summary) == (here.status, here.headline,
                                                             here.summary)  # fmt: skip
    assert aside.tables == here.tables
    assert render_pngs(aside.figures) == render_pngs(here.figures)
    rep = build_report(quick_config, studies=["gains"], progress=False, background=["gains"])
    assert rep["gains"].summary == here.summary


def test_the_certificate_outcome_pickles_so_it_can_run_aside(quick_report):
    import pickle

    outcome = quick_report["certify"]
    back = pickle.loads(pickle.dumps(outcome))
    assert back.summary == outcome.summary
    assert len(back.figures()) == 2


def test_unknown_study_is_a_config_error(quick_config):
    with pytest.raises(ConfigError, match="unknown study 'steps'"):
        build_report(quick_config, studies=["gains", "steps"], progress=False)


def test_records_pivot_lists_per_frequency():
    records = [
        {
            "plant": "nonlinear",
            "tau_ref_Nm": 0.0,
            "freq_hz": [1.0, 2.0],
            "error_amp_Nm": [0.1, 0.2],
        },
        {
            "plant": "linear_k30",
            "tau_ref_Nm": 9.0,
            "freq_hz": [1.0, 2.0],
            "error_amp_Nm": [0.3, 0.4],
        },
    ]
    main_table, per_freq = _records_tables("transparency", "T", records)
    assert main_table.headers == ("plant", "tau_ref_Nm")
    assert per_freq.headers[0] == "freq_hz"
    assert per_freq.rows == ((1, 0.1, 0.3), (2, 0.2, 0.4))
    assert "nonlinear 0 Nm: error_amp_Nm" in per_freq.headers


def test_headline_survives_missing_values_and_flags_scenarios():
    from nsea_control.report import _sim_headline

    records = [
        {"plant": "nonlinear", "offset_Nm": 0.0, "bandwidth_hz": None, "stable": False},
        {"plant": "nonlinear", "offset_Nm": 9.0, "bandwidth_hz": 15.7, "hit_range_limit": True},
    ]
    text = _sim_headline("bode", records)
    assert "nonlinear n/a/15.7 Hz" in text
    assert "1 scenario(s) reached the end of the spring's range" in text
    assert "1 scenario(s) unstable or non-finite" in text


def test_headline_reports_the_studies_own_scenario_status():
    from nsea_control.report import _records_tables, _sim_headline

    records = [
        {"plant": "nonlinear", "offset_Nm": 0.0, "bandwidth_hz": 7.3, "status": "ok"},
        {"plant": "nonlinear", "offset_Nm": 9.0, "bandwidth_hz": None, "status": "range limit"},
    ]
    assert _sim_headline("bode", records).endswith("; not ok: 1 range limit")
    lists = [dict(r, freq_hz=[1, 2], gain=[1.0, 0.5]) for r in records]
    per_freq = _records_tables("bode", "B", lists)[1]
    assert per_freq.headers[1] == "nonlinear 0 Nm: gain"  # the status is no part of the label


def test_table_columns():
    t = ReportTable("x", "X", ("a", "b"), ((1, "u"), (2, "v")))
    assert t.columns() == {"a": [1, 2], "b": ["u", "v"]}


def test_cli_writes_page_summary_and_data(tmp_path, capsys):
    out = tmp_path / "rep"
    args = [
        "report",
        "paper_sim",
        "--out",
        str(out),
        "--only",
        "element,gains,certify",
        "--no-progress",
    ]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "element      skipped" in text
    assert "gains        ran" in text
    assert f"{(out / 'report.html').resolve()}" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["studies"]["element"]["status"] == "skipped"
    assert "element" in summary["skipped"]
    assert summary["gains"]["n_points"] == 100
    for name in summary["files"]:
        assert (out / name).is_file(), name
    assert (out / "gains.csv").read_text().startswith("k [Nm/rad],")
    assert (out / "gains_1.png").read_bytes().startswith(PNG_MAGIC)
    assert "certify      ran" in text
    assert summary["certify"]["results"][0]["controller"] == "gs-exact"
    assert (out / "certify.csv").read_text().startswith("controller,mode,frozen stable,")
    for i in (1, 2):
        assert (out / f"certify_{i}.png").read_bytes().startswith(PNG_MAGIC)


def test_cli_failed_study_exits_1_and_still_writes_the_page(tmp_path, capsys, monkeypatch):
    def crash(config, progress):
        raise RuntimeError("boom")

    registered = report_mod._runner
    monkeypatch.setattr(report_mod, "_runner", lambda n: crash if n == "element" else registered(n))
    out = tmp_path / "rep"
    assert main(["report", "paper_sim", "--out", str(out), "--only", "element,gains"]) == 1
    captured = capsys.readouterr()
    assert "element      failed" in captured.out
    assert "error: a study failed" in captured.err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is False
    assert summary["studies"]["element"]["reason"] == "internal error: RuntimeError: boom"
    assert (out / "report.html").is_file()


def test_cli_lists_report():
    from nsea_control.cli import build_parser

    assert "report" in build_parser().format_help()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--only", "gains,bogus"], "error: --only: bogus: unknown study (allowed: "),
        (["--set", "lqr.R=-1"], "lqr.R"),
    ],
)
def test_cli_user_errors_exit_2_and_write_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "rep"
    assert main(["report", "paper_sim", "--out", str(out), "--no-progress", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("error: ")
    assert message in err[0]
    assert not out.exists()


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def test_page_renders_in_headless_browser(tmp_path, quick_report, quick_page):
    browser = _chromium()
    if browser is None:
        missing_tool(
            "no chromium on PATH: install it with `make browser` (Debian package chromium) "
            "to check the page in a headless browser"
        )
    page = tmp_path / "report.html"
    page.write_text(quick_page, encoding="utf-8")
    cmd = [
        browser,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-extensions",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--virtual-time-budget=5000",
        "--dump-dom",
        page.resolve().as_uri(),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    body = re.search(r"<body([^>]*)>", proc.stdout)
    assert body, proc.stdout[:500]
    attrs = dict(re.findall(r'(data-[a-z-]+)="([^"]*)"', body.group(1)))
    assert attrs.get("data-check") == "done", attrs
    n_images = quick_page.count("<img ")
    assert int(attrs["data-images-total"]) == n_images > 0
    assert attrs["data-images-loaded"] == attrs["data-images-total"]
    n_tables = 2 + sum(len(o.tables) for o in quick_report.outcomes)  # + meta, overview
    assert int(attrs["data-tables-total"]) == n_tables
    assert attrs["data-tables-empty"] == "0"
    rows = [int(n) for n in re.findall(r'<table[^>]*data-rows="(\d+)"', proc.stdout)]
    assert len(rows) == n_tables
    assert min(rows) > 0
    assert 'data-loaded="0"' not in proc.stdout


def test_a_failed_sine_study_headline_names_its_failed_scenarios():
    """Frequency studies have no message of their own: the headline lists the records that are
    not "ok" (it said "not all scenarios succeeded ()" before)."""
    from nsea_control.report import _failures

    records = [{"plant": "nonlinear", "offset_Nm": 9.0, "status": "current limit"},
               {"plant": "linear_k30", "offset_Nm": 0.0, "status": "ok"},
               {"plant": "linear_k300", "tau_ref_Nm": 0.0, "status": "unstable"}]  # fmt: skip
    assert (
        _failures({}, records) == "nonlinear at 9 Nm: current limit; linear_k300 at 0 Nm: unstable"
    )
    assert _failures({"message": "gs 0->1 Nm: range limit"}, records) == "gs 0->1 Nm: range limit"
