"""Exports: the C header compiles warning-free and equals Python; atomic output folders."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nsea_control import fit_schedule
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
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", test],
            capture_output=True, text=True, env=env, cwd=tmp_path, check=False,
        )  # fmt: skip
        assert result.returncode == status, result.stdout[-2000:]
        assert f"1 {word}" in result.stdout
        assert "gcc not installed" in result.stdout
