"""Exports: the C header compiles warning-free and equals Python; atomic output folders."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nsea_control import Config, fit_schedule
from nsea_control._io import OutputDir, atomic_write_text, csv_text, json_text
from nsea_control.design.export import schedule_header

K_PROBE = [10.0, 30.0, 31.7, 77.7, 150.0, 299.99, 300.0, 450.0]

MAIN_C = """
#include <stdio.h>
#include "schedule.h"
int main(void)
{
    const double ks[] = {%s};
    unsigned j;
    printf("%%.17g %%.17g\\n", NSEA_N1, NSEA_N_FF);
    for (j = 0; j < sizeof ks / sizeof ks[0]; ++j) {
        printf("%%.17g %%.17g\\n", nsea_N2(ks[j]), nsea_N2_lut(ks[j]));
    }
    return 0;
}
"""


def compile_and_run(gcc, tmp_path, header: str) -> np.ndarray:
    (tmp_path / "schedule.h").write_text(header)
    (tmp_path / "main.c").write_text(MAIN_C % ", ".join(repr(k) for k in K_PROBE))
    exe = tmp_path / "probe"
    build = subprocess.run(
        [
            gcc,
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-o",
            str(exe),
            str(tmp_path / "main.c"),
            "-lm",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert build.returncode == 0, build.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    return np.array([[float(v) for v in line.split()] for line in out.splitlines()])


@pytest.mark.parametrize("form", ["power", "rational", "rational2", "exact", "lut"])
def test_c_header_compiles_warning_free_and_equals_python(gcc, tmp_path, paper_sweep, form):
    fit = fit_schedule(paper_sweep, form, lut_points=33)
    values = compile_and_run(gcc, tmp_path, schedule_header(fit, config_name="paper_sim"))
    assert values[0, 0] == pytest.approx(fit.N1, rel=1e-15)
    assert values[0, 1] == pytest.approx(fit.N_FF, rel=1e-15)
    np.testing.assert_allclose(values[1:, 0], fit(np.array(K_PROBE)), rtol=1e-12)
    np.testing.assert_allclose(values[1:, 1], fit.lut(np.array(K_PROBE)), rtol=1e-12)


def test_c_header_alone_compiles_with_no_unused_warnings(gcc, tmp_path, paper_sweep):
    (tmp_path / "schedule.h").write_text(schedule_header(fit_schedule(paper_sweep)))
    (tmp_path / "only.c").write_text(
        '#include "schedule.h"\nint nothing(void);\nint nothing(void) { return 0; }\n'
    )
    build = subprocess.run(
        [
            gcc,
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-c",
            "-o",
            str(tmp_path / "only.o"),
            str(tmp_path / "only.c"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert build.returncode == 0, build.stderr


def test_output_dir_publishes_only_when_the_run_succeeds(tmp_path):
    out = tmp_path / "out"
    with OutputDir(out) as o:
        o.write_text("a.txt", "first")

    def failing_run():
        with OutputDir(out) as o:
            o.write_text("a.txt", "second")
            o.write_text("b.txt", "partial")
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        failing_run()
    assert (out / "a.txt").read_text() == "first"
    assert not (out / "b.txt").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no staging left behind


def test_atomic_write_replaces_the_file_whole(tmp_path):
    path = tmp_path / "x.json"
    atomic_write_text(path, "old")
    atomic_write_text(path, "new")
    assert path.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.json"]


def test_json_text_converts_numpy_and_non_finite_values():
    data = json.loads(
        json_text({"a": np.float64(1.5), "b": np.arange(3), "c": float("nan"), "d": float("inf")})
    )
    assert data == {"a": 1.5, "b": [0, 1, 2], "c": None, "d": "inf"}


def test_json_text_keeps_every_value_of_arrays_records_and_non_finite_entries():
    data = {"records": [{"f_hz": np.geomspace(0.5, 60.0, 30), "ok": np.bool_(True),
                         "n": np.int64(3), "flags": np.array([True, False])},
                        {"f_hz": np.array([1 / 3, np.nan, -np.inf]), "status": "range limit"}],
            "nested": [[1, 2], (3,)], "empty": {}, "runtime_s": None}  # fmt: skip
    back = json.loads(json_text(data))
    assert back["records"][0] == {"f_hz": np.geomspace(0.5, 60.0, 30).tolist(), "ok": True,
                                  "n": 3, "flags": [True, False]}  # fmt: skip
    assert back["records"][1] == {"f_hz": [1 / 3, None, "-inf"], "status": "range limit"}
    assert back["nested"] == [[1, 2], [3]]
    assert back["empty"] == {}
    assert back["runtime_s"] is None


def test_csv_text_keeps_full_precision():
    text = csv_text({"x": np.array([1 / 3]), "y": np.array([2.0])})
    assert text.splitlines() == ["x,y", f"{1 / 3!r},2.0"]


def test_a_missing_compiler_skips_locally_and_fails_under_ci(tmp_path):
    """Without gcc on PATH the C tests skip with their reason, unless CI=true: then they fail."""
    venv_bin = Path(sys.executable).parent
    test = f"{Path(__file__)}::test_c_header_alone_compiles_with_no_unused_warnings"
    for ci, status, word in (("", 0, "skipped"), ("true", 1, "error")):  # a fixture fails: error
        env = {**os.environ, "PATH": str(venv_bin), "CI": ci}
        result = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
             "-p", "no:hypothesispytest", test],
            capture_output=True, text=True, env=env, cwd=tmp_path, check=False,
        )  # fmt: skip
        assert result.returncode == status, result.stdout[-2000:]
        assert f"1 {word}" in result.stdout
        assert "gcc not installed" in result.stdout


# --- the discrete (sampled-data) schedule header ---------------------------------------------

DISCRETE_MAIN_C = """
#include <stdio.h>
#include <string.h>
#include "discrete_schedule.h"
int main(void)
{
    const double ks[] = {%s};
    unsigned j;
    printf("%%.17g %%.17g %%d %%d %%.17g\\n", NSEA_D_RATE_HZ, NSEA_D_TS, NSEA_D_DELAY_SAMPLES,
           strcmp(NSEA_D_METHOD, "%s") == 0, NSEA_D_N_FF_OFFSET);
    for (j = 0; j < sizeof ks / sizeof ks[0]; ++j) {
        printf("%%.17g %%.17g %%.17g %%.17g %%.17g %%.17g %%.17g %%.17g\\n",
               nsea_N1d(ks[j]), nsea_N1d_lut(ks[j]), nsea_N2d(ks[j]), nsea_N2d_lut(ks[j]),
               %s, %s, nsea_N_FFd(ks[j]), nsea_N_FFd_lut(ks[j]));
    }
    return 0;
}
"""


def _compile(cc, tmp_path, main: str, *extra: str) -> Path:
    (tmp_path / "main.c").write_text(main)
    exe = tmp_path / "probe"
    build = subprocess.run(
        [cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", *extra, "-o", str(exe),
         str(tmp_path / "main.c"), "-lm"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert build.returncode == 0, build.stderr
    return exe


@pytest.fixture(scope="module")
def discrete_designs():
    from nsea_control.design import discrete_schedule_design

    cfg = Config()
    return {
        (form, delay, method): discrete_schedule_design(
            cfg, Ts=1 / 200, method=method, delay=delay, form=form
        )
        for form in ("power", "rational", "rational2", "lut")
        for delay in (False, True)
        for method in ("lqrd", "dlqr")
        if method == "lqrd" or form == "rational2"
    }


@pytest.mark.parametrize("delay", [False, True])
@pytest.mark.parametrize(
    ("form", "method"),
    [("power", "lqrd"), ("rational", "lqrd"), ("rational2", "lqrd"), ("lut", "lqrd"),
     ("rational2", "dlqr")],
)  # fmt: skip
def test_discrete_c_header_compiles_with_cc_pedantic_and_equals_python(
    cc, tmp_path, discrete_designs, form, delay, method
):
    from nsea_control.design.export import discrete_schedule_header

    design = discrete_designs[form, delay, method]
    header = discrete_schedule_header(design, config_name="paper_sim")
    (tmp_path / "discrete_schedule.h").write_text(header)
    ud = ("nsea_N_ud(ks[j])", "nsea_N_ud_lut(ks[j])") if delay else ("0.0", "0.0")
    ks = ", ".join(repr(k) for k in K_PROBE)
    exe = _compile(cc, tmp_path, DISCRETE_MAIN_C % (ks, method, *ud))
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    head, *rows = out.splitlines()
    rate, Ts, delay_samples, same_method, offset = (float(v) for v in head.split())
    assert (rate, Ts, delay_samples, same_method) == (200.0, 0.005, int(delay), 1)
    assert offset == pytest.approx(design.N_FF_offset, rel=1e-15)
    got = np.array([[float(v) for v in row.split()] for row in rows])
    k = np.array(K_PROBE)
    fits = design.fits
    for col, gain in ((0, "N1d"), (2, "N2d"), (4, "N_ud")):
        if gain not in fits:
            continue
        np.testing.assert_allclose(got[:, col], fits[gain](k), rtol=1e-12)
        np.testing.assert_allclose(got[:, col + 1], fits[gain].lut(k), rtol=1e-12)
    np.testing.assert_allclose(got[:, 6], design.N_FFd_fit(k), rtol=1e-12)
    # the feed-forward is eq 9 of the laws, and equals the design's N_FFd to the laws' error
    inside = (k >= 30.0) & (k <= 300.0)
    s = discrete_designs[form, delay, method].sweep
    want = np.interp(k[inside], s.k, s.N_FFd)
    err = max(f.max_rel_error for f in fits.values())
    np.testing.assert_allclose(got[inside, 6], want, rtol=2 * err + 2e-3)
    # what the embedded engineer reads: rate, method, delay, units in the comment
    comment = " ".join(header[: header.index("*/")].replace("\n *", " ").split())
    assert "200 Hz (Ts = 0.005 s)" in comment
    assert f"'{method}'" in comment
    assert ("one sample of computation delay" in comment) == delay
    assert "[A/Nm]" in comment
    assert "[A s/Nm]" in comment


def test_both_headers_compile_into_one_translation_unit(cc, tmp_path, paper_sweep,
                                                        discrete_designs):  # fmt: skip
    from nsea_control.design.export import discrete_schedule_header

    (tmp_path / "schedule.h").write_text(schedule_header(fit_schedule(paper_sweep)))
    (tmp_path / "discrete_schedule.h").write_text(
        discrete_schedule_header(discrete_designs["power", True, "lqrd"])
    )
    main = (
        '#include <stdio.h>\n#include "schedule.h"\n#include "discrete_schedule.h"\n'
        "int main(void)\n{\n"
        '    printf("%.17g %.17g\\n", nsea_N2(100.0), nsea_N2d(100.0));\n'
        "    return 0;\n}\n"
    )
    exe = _compile(cc, tmp_path, main)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    a, b = (float(v) for v in out.split())
    assert b != a  # two schedules, no clash of names
