"""The generated C controller: what it promises and what checks it.

The C code computes what the simulator computes for its Python twin, sample by sample (every
law: GS exact / fit / LUT, fixed LQR, the sampled-data design, PID+FF, DOB; double and float);
it compiles warning-free under the strict flags; the LUT law calls no library function; the
golden vectors replay through the generated test program, and a wrong vector fails it.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

from nsea_control import Config
from nsea_control.cli import main
from nsea_control.codegen import (
    c_controller,
    compiled_controller,
    compilers,
    config_encoders,
    deployable_controller,
    golden_vectors,
    table_error,
    target_controller,
)
from nsea_control.codegen.check import check_generated
from nsea_control.codegen.compiler import CompileError, compile_objects
from nsea_control.codegen.vectors import vectors_csv, vectors_header, vectors_test_program
from nsea_control.config import load_config
from nsea_control.exceptions import ConfigError
from nsea_control.profile import HermiteProfile, SinhProfile

pytestmark = pytest.mark.skipif(not compilers(), reason="no C compiler (gcc or clang) found")

PAPER = Config()


def _twin(name, config=PAPER, law=None):
    c = config.controller
    ctrl = target_controller(config, name, law=law)
    return deployable_controller(
        ctrl, rate_hz=c.rate_hz, derivative_filter_hz=c.derivative_filter_hz
    )


def _inputs(twin, rng, n=60):
    p = twin.profile
    alpha = rng.uniform(0.9 * p.alpha_min, 0.9 * p.alpha_max, n)
    return (
        alpha,
        rng.normal(0.0, 0.5, n),
        rng.normal(0.0, 20.0, n),
        rng.uniform(p.tau_min, p.tau_max, n),
    )


@pytest.mark.parametrize(
    ("name", "law"),
    [("gs", "exact"), ("gs", "fit"), ("gs", "lut"), ("low", None), ("high", None),
     ("gs_d", "lut"), ("gs_d", "fit"), ("pid", None), ("dob", None)],
)  # fmt: skip
def test_c_sample_equals_the_python_twin_for_every_law_in_double(name, law):
    twin = _twin(name, law=law)
    c = compiled_controller(twin)
    rng = np.random.default_rng(3)
    alpha, adot, omega, ref = _inputs(twin, rng)
    y0 = [alpha[0], adot[0], omega[0], 0, 0, 0]
    zp, zc = twin.initial_state(y0, ref[0]), c.initial_state(y0, ref[0])
    np.testing.assert_allclose(zc, zp, rtol=0, atol=1e-12)
    for j in range(alpha.size):
        y = [alpha[j], adot[j], omega[j], 0, 0, 0]
        up, zp = twin.sample(y, ref[j], zp)
        uc, zc = c.sample(y, ref[j], zc)
        assert abs(uc - up) <= 1e-9 * (1 + abs(up)), (j, uc, up)
        np.testing.assert_allclose(zc[:3], zp[:3], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", ["gs", "pid", "dob"])
def test_c_sample_in_float_stays_within_single_precision_of_python(name):
    twin = _twin(name, law="lut")
    c = compiled_controller(twin, real="float")
    rng = np.random.default_rng(4)
    alpha, adot, omega, ref = _inputs(twin, rng)
    zp = zc = None
    worst = 0.0
    for j in range(alpha.size):
        y = [alpha[j], adot[j], omega[j], 0, 0, 0]
        zp = twin.initial_state(y, ref[j]) if zp is None else zp
        zc = c.initial_state(y, ref[j]) if zc is None else zc
        up, zp = twin.sample(y, ref[j], zp)
        uc, zc = c.sample(y, ref[j], zc)
        worst = max(worst, abs(uc - up) / (1 + abs(up)))
    assert 1e-10 < worst < 1e-4  # float rounding shows, and stays small


def test_the_c_current_limit_and_pid_anti_windup_act_like_python():
    config = load_config("paper_sim", overrides=["controller.current_limit_A=2.0"])
    for name in ("gs", "pid"):
        twin = _twin(name, config)
        c = compiled_controller(twin)
        y = [float(twin.profile.alpha_of_tau(0.0)), 0.0, 0.0, 0, 0, 0]
        zp, zc = twin.initial_state(y, 0.0), c.initial_state(y, 0.0)
        for _ in range(30):  # a reference far above what 2 A can hold
            up, zp = twin.sample(y, 8.0, zp)
            uc, zc = c.sample(y, 8.0, zc)
        assert uc == pytest.approx(2.0, abs=1e-12)
        assert up == pytest.approx(2.0, abs=1e-12)
        np.testing.assert_allclose(zc[:3], zp[:3], atol=1e-12)


def test_the_deflection_from_encoder_counts_is_the_simulators_reading():
    config = load_config("prototype_200hz")
    enc = config_encoders(config)
    twin = _twin("gs", config)
    gen = c_controller(twin, encoders=enc)
    lib = compiled_controller(twin, encoders=enc).library
    fn = lib.handle.nsea_deflection
    import ctypes

    fn.restype = ctypes.c_double
    fn.argtypes = [ctypes.c_int32, ctypes.c_int32]
    for mc, oc in [(0, 0), (1234, -7), (-90000, 55), (2**20, 2**10)]:
        theta, q = mc * enc.motor_step, oc * enc.output_step
        assert fn(mc, oc) == theta * (1.0 / enc.n) - q
    assert "nsea_deflection(int32_t motor_counts, int32_t output_counts)" in gen.header


def test_the_generated_files_compile_warning_free_and_pass_their_vectors(tmp_path):
    for real in ("double", "float"):
        twin = _twin("gs", law="lut")
        gen = c_controller(twin, real=real)
        v = golden_vectors(twin, gen, gear_ratio=PAPER.actuator.n)
        files = {
            "nsea_controller.h": gen.header,
            "nsea_controller.c": gen.source,
            "nsea_vectors.h": vectors_header(v),
            "test_nsea_controller.c": vectors_test_program(),
        }
        checks = check_generated(files)
        assert {c.compiler for c in checks} == set(compilers())
        assert all(c.warnings_free and c.vectors_passed for c in checks)


@pytest.mark.skipif(shutil.which("clang") is None, reason="clang not installed on this machine")
def test_clang_compiles_the_generated_controller_warning_free():
    gen = c_controller(_twin("dob"))
    checks = check_generated(
        {
            "nsea_controller.h": gen.header,
            "nsea_controller.c": gen.source,
            "nsea_vectors.h": vectors_header(golden_vectors(_twin("dob"), gen)),
            "test_nsea_controller.c": vectors_test_program(),
        }
    )
    assert "clang" in {c.compiler for c in checks}


def test_a_wrong_vector_fails_the_generated_test_program():
    twin = _twin("gs")
    gen = c_controller(twin)
    v = golden_vectors(twin, gen)
    v.current_A[200] += 10 * v.tolerance_A
    files = {
        "nsea_controller.h": gen.header,
        "nsea_controller.c": gen.source,
        "nsea_vectors.h": vectors_header(v),
        "test_nsea_controller.c": vectors_test_program(),
    }
    with pytest.raises(CompileError, match="fails its vectors"):
        check_generated(files)


def test_the_lut_law_calls_no_library_function_in_the_controller(tmp_path):
    for real in ("double", "float"):
        gen = c_controller(_twin("gs", law="lut"), real=real)
        assert gen.libm == ()
        assert "#include <math.h>" not in gen.source
        (tmp_path / "nsea_controller.h").write_text(gen.header)
        src = tmp_path / "nsea_controller.c"
        src.write_text(gen.source)
        compile_objects([src])
        undefined = subprocess.run(["nm", "-u", str(src.with_suffix(".o"))], capture_output=True,
                                   text=True, check=True).stdout.split()  # fmt: skip
        assert not [s for s in undefined if s.strip("_").rstrip("f") in ("sqrt", "pow", "exp")]
        assert "malloc" not in undefined
    exact = c_controller(_twin("gs", law="exact"))
    assert exact.libm == ("sqrt",)


def test_the_c_code_has_no_state_outside_the_callers_struct():
    src = c_controller(_twin("dob")).source
    globals_ = [line for line in src.splitlines() if line.startswith("static ") and "(" not in line]
    assert globals_
    assert all(line.startswith("static const nsea_real") for line in globals_)


def test_a_closed_form_spring_is_tabulated_and_its_error_stated():
    sinh = SinhProfile(30.0, 0.0413, np.radians(10.0))
    table = HermiteProfile.tabulated(sinh, 257)
    err = table_error(sinh, table)
    assert 1e-9 < err.tau_Nm < 1e-6  # h^4 tau''''/384 of the sinh at 257 nodes is about 1e-7 Nm
    coarse = table_error(sinh, HermiteProfile.tabulated(sinh, 33))
    assert coarse.tau_Nm > 100 * err.tau_Nm  # fourth order: 8x nodes -> ~4096x smaller


def test_an_element_profile_is_used_as_its_own_table_so_the_twin_is_the_controller():
    config = load_config("prototype_200hz")
    ctrl = target_controller(config, "gs")
    twin = deployable_controller(ctrl)
    assert twin.profile is ctrl.profile


def test_a_continuous_controller_without_a_rate_is_refused_with_its_name():
    from nsea_control.build import scheduled_controller

    with pytest.raises(ConfigError, match="'gs' is continuous"):
        deployable_controller(scheduled_controller(PAPER))
    with pytest.raises(ConfigError, match="not sampled: no C form"):
        c_controller(scheduled_controller(PAPER))


def test_nsea_codegen_writes_the_files_and_reports_the_check(tmp_path, capsys):
    out = tmp_path / "cg"
    assert main(["codegen", "paper_sim", "--out", str(out), "--law", "lut", "--real", "float"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {
        "nsea_controller.h",
        "nsea_controller.c",
        "nsea_vectors.csv",
        "nsea_vectors.h",
        "test_nsea_controller.c",
        "summary.json",
    } <= names
    s = json.loads((out / "summary.json").read_text())
    assert s["real"] == "float"
    assert s["libm"] == []
    assert s["gain_forms"]["N2"] == "lut(64)"
    assert s["compile_checks"]
    assert all(c["vectors_passed"] for c in s["compile_checks"])
    rows = (out / "nsea_vectors.csv").read_text().splitlines()
    assert rows[1].startswith("sequence,sample,tau_ref_Nm,alpha_rad")
    assert len(rows) == 2 + 480
    assert "library calls  none" in capsys.readouterr().out


def test_nsea_codegen_refuses_an_unknown_controller_in_one_line(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["codegen", "paper_sim", "--controller", "mpc", "--no-compile"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "--controller: 'mpc'" in err
    assert "'gs_d', 'pid', 'dob'" in err


@pytest.mark.parametrize("points", ["1", "100000000"])
def test_nsea_codegen_refuses_a_spring_table_out_of_range_in_one_line(tmp_path, capsys, points):
    status = main(["codegen", "paper_sim", "--table-points", points, "--no-compile", "--out",
                   str(tmp_path / "c")])  # fmt: skip
    assert status == 2
    err = capsys.readouterr().err
    assert err == f"error: --table-points: {points} is out of range (allowed: integer 2 to 65536)\n"
    assert not (tmp_path / "c").exists()


def test_a_compiler_error_is_shown_not_swallowed(tmp_path):
    bad = tmp_path / "bad.c"
    bad.write_text("int f(void) { return undefined_name; }\n")
    with pytest.raises(CompileError, match="undefined_name"):
        compile_objects([bad])


def test_with_encoders_the_vectors_carry_counts_and_the_c_test_reads_them():
    config = load_config("prototype_200hz")
    enc = config_encoders(config)
    twin = _twin("gs", config)
    gen = c_controller(twin, encoders=enc)
    v = golden_vectors(twin, gen, gear_ratio=config.actuator.n)
    assert v.motor_counts is not None
    assert np.array_equal(v.motor_counts, np.round(v.motor_counts))
    header = vectors_header(v)
    assert "#define NSEA_VECTORS_HAVE_COUNTS 1" in header
    assert "motor_counts,output_counts" in vectors_csv(v)
    checks = check_generated({"nsea_controller.h": gen.header, "nsea_controller.c": gen.source,
                              "nsea_vectors.h": header,
                              "test_nsea_controller.c": vectors_test_program()})  # fmt: skip
    assert all(c.vectors_passed for c in checks)
