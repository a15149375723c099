"""Bad input: every kind tried, what it gets, and the test that pins it.

Every user error is one line, ``error: <file or --set or --flag>: <key>: <problem> (allowed:
...)``, exit status 2, and nothing written (earlier results in ``--out`` are left as they were).
The case ids below are the ids of ``test_bad_cli_input`` (``CLI``) and ``test_bad_api_input``
(``API``); a test checks that every id of those tables is listed here.

=========================  ==================================================  =================
input                      what it gets                                        test (case id)
=========================  ==================================================  =================
``element.h_mm = 1e-6``    ``<file> (with --set ...): element: is not a        CLI element-not-a-spring
(k0 < 0 before)            spring: stiffness -0.000165 Nm/rad at alpha = 0``
table CSV, degrees under   ``p.csv: line 3: deflection 5 rad is beyond         CLI table-degrees-as-rad
``alpha_rad``              +-3.14159 rad (degrees written under ...?)``
table CSV ``alpha_deg``    ``p.csv: line 4: deflection 200 deg is beyond       CLI table-deg-beyond-180
= 200                      +-180 deg``
table CSV, alpha falls     ``p.csv: line 4: alpha not strictly increasing      CLI table-not-increasing
                           (0.1 rad then 0.05 rad)`` (a file line, not a
                           point index)
``--measured``: 4 rows at  ``m.csv: alpha_deg: 1 distinct non-zero            CLI measured-one-angle
one angle (1e12 coeffs     |deflection| in 4 rows; degree 7 has 4
before)                    coefficients``
``--degree 4``             ``--degree: 4: is not a positive odd number``       CLI degree-even
``--degree x``             ``--degree: 'x': not an integer``                   CLI degree-not-int
``--measured`` missing     ``m.csv: cannot read: No such file or directory``   CLI measured-missing
``--n-alpha 2``            ``--n-alpha: 2: is too few deflections``            CLI n-alpha-small
config names a missing     ``c.toml: profile.csv: no such file: .../gone.csv``  CLI config-data-file-missing
table CSV
``nsea config``: named     ``c.toml: profile.csv: no such file`` (also when    CLI config-cmd-unused-file
file missing               the file is not used)
``nsea config``: named     ``p.csv: line 3: deflection 5 rad is beyond ...``    CLI config-cmd-parses-table
table does not parse
polynomial, not monotonic  ``--set: profile.coeffs: polynomial is not          CLI polynomial-not-monotonic
                           monotonic``
vendor table, 2 rows       ``v.csv: has 2 data rows (allowed: >= 3 rows)``     CLI vendor-too-short
vendor table too short     ``v.csv: table covers gaps up to 1 mm but the       CLI vendor-gap-reach
for the element            element reaches ...``
``element.b_mm = 70`` by   ``--set: element.b_mm: radial length 70 mm          CLI geometry-set
``--set``                  reaches the axis``
``a_mm = 20`` in a file    ``c.toml: element.a_mm: the two boxes of a segment  CLI geometry-file
                           overlap``
kind element, no section   ``--set: profile.kind: the config has no [element]  CLI kind-element-no-section
                           section``
``nsea element paper_sim`` ``<file>: element: the config has no [element]``    CLI element-no-section
unknown config             ``nope.toml: no such config file or shipped config  CLI config-missing
                           (allowed: ... paper_sim ...)``
config is a folder         ``<dir>: is a folder, not a config file``           CLI config-is-folder
config ``""``              ``'': is empty, not a config file``                 CLI config-empty
invalid TOML               ``c.toml: invalid TOML: ...``                       CLI invalid-toml
``--set lqr``              ``--set: lqr: expected section.key=value``          CLI set-no-equals
``--set lqr.R=0``          ``--set: lqr.R: 0 is out of range``                 CLI set-out-of-range
``--only foo``             ``--only: foo: unknown study``                      CLI only-unknown
``--only ,``               ``--only: ',': names no study``                     CLI only-empty
``--engine slycot``        ``--engine: 'slycot': invalid choice``              CLI engine-choice
unknown command            ``COMMAND: 'nosuch': invalid choice``               CLI unknown-command
``--discrete``, rate 10    ``--set: controller.rate_hz: 10 Hz samples the      CLI discrete-rate-pathological
Hz by ``--set``            stiffest grid point ... pathological period``
``--discrete``, rate 12    ``c.toml: controller.rate_hz: 12 Hz samples ...``   CLI discrete-rate-file
Hz in a file
``nsea certify``, rate 10  the same line, before any loop is certified (it     CLI certify-rate-pathological
Hz by ``--set``            came after all of them, with NumPy warnings)
``--discrete``, 200 Hz,    ``<file>: controller.rate_hz: 200 Hz samples the    CLI discrete-stiff-grid
``schedule.k_max = 1e5``   stiffest grid point (k = 100000 Nm/rad) ...
                           (allowed: rate_hz > 256.6 Hz, or a lower
                           schedule.k_max)``
``--discrete``, 20 Hz      ``--set: controller.rate_hz: at 20 Hz the discrete  CLI discrete-gain-sign
(a design exists, N1d      gain N1d (-0.205 to 0.7 A/Nm) changes sign ...
changes sign)              (allowed: rate_hz >= 35.1 Hz, ...)``
``controller.design =      ``--set: controller.design: unknown value 'lqdr'    CLI discrete-design-typo
lqdr``                     (allowed: one of 'continuous', 'lqrd', 'dlqr')``
``delay_samples = 2``      ``--set: controller.delay_samples: 2 is out of      CLI discrete-delay-samples
                           range (allowed: 0 <= value <= 1 samples)``
``--discrete --fit exact`` ``--fit: 'exact': is the continuous N2 law only``   CLI discrete-fit-exact
``--discrete``, fit exact  ``--set: schedule.fit: 'exact' is the continuous    CLI discrete-config-fit-exact
in the config              N2 law only``
``--delay`` alone          ``--delay: needs --discrete``                       CLI delay-without-discrete
``nsea design``: a typo   ``r.toml: requirements.torque_rang_Nm: unknown      CLI design-requirements-typo
in ``[requirements]``      key (did you mean 'torque_range_Nm'?)``
``min_deflection_deg =     ``r.toml: requirements.min_deflection_deg: 100 is   CLI design-requirements-range
100``                      out of range (allowed: 0 < value <= 90 deg)``
``[requirements]`` with    ``r.toml: requirements: states no requirement       CLI design-requirements-empty
no requirement             (allowed: at least one of ...)``
``nsea design`` on a       ``c.toml: requirements: the config has no           CLI design-no-requirements
config without them        [requirements] section``
catalogue, unknown grade   ``cat.csv: line 3: unknown grade 'N99'``            CLI design-catalog-grade
``--set requirements.      ``--set: requirements.max_R2_mm: -5 is out of       CLI design-set-range
max_R2_mm=-5``             range``
``nsea design --top 0``    ``--top: 0: is not a positive number of designs``   CLI design-top-zero
``--out`` is a file        ``--out: f.txt: is not a directory``                tests/test_output_dir.py
``--out ''``               ``--out: '': is empty``                             tests/test_output_dir.py
``--out`` holds own files  ``--out: d: holds files nsea did not write``        tests/test_output_dir.py
``--out .``                ``is the current folder or contains it``            tests/test_output_dir.py
full disk, file not        ``out/b.csv: cannot write: No space left ...``;     tests/test_output_dir.py
replaceable, killed        earlier run intact (every publish step, SIGTERM/
                           SIGINT/SIGKILL)
``nsea analyze``: time      ``log.csv: line 7: t_s = 0.003 s is before the      tests/test_analyze.py
not monotonic              previous sample's 0.004 s (line 6)``
``nsea analyze``: required ``log.csv: tau_Nm: required column missing``        tests/test_analyze.py
column missing
``nsea analyze``: NaN,     ``log.csv: line 9: non-finite value (tau_Nm =       tests/test_analyze.py
text, empty field          nan)``; ``line 12: tau_ref_Nm: 'zero' is not a
                           number``
``nsea analyze``: time in  ``t_ms: ... looks like milliseconds, convert to     tests/test_analyze.py
ms (header or values)      seconds``; ``t_s: median sample interval 1 s``
``nsea analyze``: torque   ``tau_ref_Nm (line 52): 1000 Nm: looks like Nmm,    tests/test_analyze.py
in Nmm (values, header,    convert to Nm`` (with a config: beyond twice its
against the reference)     profile's range)
``nsea analyze``: no test  ``log.csv: tau_ref_Nm: no test found in the log``   tests/test_analyze.py
``nsea analyze``: a gap of ``log.csv: line 122: 0.801 s without a sample``     tests/test_analyze.py
800 samples
TOML with a BOM            read as if it had none                              test_a_toml_file_with_a_bom_is_read
``overrides="lqr.R=0.1"``  one item (not 9 letters)                            API overrides-string-is-one-item
``overrides=5``            ``argument: overrides: expected a list of ...``     API overrides-not-a-list
``overrides=[5]``          ``argument: overrides: expected ... strings``       API overrides-item-not-str
``load_config(5)``         ``argument: config: expected a .toml path ...``     API config-not-a-path
``lqr_sweep("paper_sim")`` ``argument: config: expected a Config, got str``    API numerics-take-a-config
``lqr_sweep(c, k="30")``   ``argument: k: expected numbers, got the string``   API grid-string
``fit_measured_profile(    ``argument: alpha: expected an array of numbers,    API fit-alpha-string
alpha="0.1", ...)``        got the string``
fit, 4 points, 1 angle     ``argument: alpha: 1 distinct non-zero ...``        API fit-one-angle
fit, ``degree=4``          ``argument: degree: 4 is not a positive odd ...``   API fit-even-degree
``TableProfile("0,1",..)`` ``argument: alpha: expected an array of numbers``   API table-string
table points beyond pi     ``argument: point 2: deflection 10 rad is beyond``  API table-beyond-pi
``PolynomialProfile("30")`` ``argument: coeffs: expected an array of numbers`` API polynomial-string
``SinhProfile(k0="30")``   ``argument: k0: expected a number, got '30'``       API sinh-string
``n_study("35")``          ``argument: N_values: expected numbers, got the     API n-study-string
                           string`` (``beta_max_study(5)``: one item)
``OutputDir``: file name   ``ValueError: not a plain file name``               API output-name
``../x``
``linear_plant(k <= 0)``   not in this branch: ``plant.py`` belongs to the     (reported to the lead)
                           model-core rewrite (issue 8)
=========================  ==================================================  =================
"""

from __future__ import annotations

import re

import pytest

from nsea_control import (
    Config,
    ConfigError,
    PolynomialProfile,
    SinhProfile,
    TableProfile,
    fit_measured_profile,
    load_config,
    lqr_sweep,
)
from nsea_control._io import OutputDir
from nsea_control.cli import main
from nsea_control.element.design_space import beta_max_study, n_study

FILES = {
    "deg_as_rad.csv": "alpha_rad,tau_Nm\n0,0\n5,1\n10,3\n",
    "deg_big.csv": "alpha_deg,tau_Nm\n0,0\n5,1\n200,3\n",
    "falls.csv": "alpha_rad,tau_Nm\n0,0\n0.1,2\n0.05,3\n",
    "one_angle.csv": "alpha_deg,tau_Nm\n5,1\n5,1.1\n5,0.9\n5,1.05\n",
    "measured.csv": "alpha_deg,tau_Nm\n1,0.5\n2,1.1\n3,1.8\n4,2.6\n5,3.5\n6,4.6\n",
    "v2.csv": "gap_mm,force_N\n0,90\n1,50\n",
    "v_short.csv": "gap_mm,force_N\n0,90\n0.5,70\n1,50\n",
    "missing_csv.toml": '[profile]\nkind = "table"\ncsv = "gone.csv"\n',
    "unused_missing.toml": '[profile]\nkind = "sinh"\ncsv = "gone.csv"\n',
    "table_bad.toml": '[profile]\nkind = "table"\ncsv = "deg_as_rad.csv"\n',
    "overlap.toml": "[element]\na_mm = 20\nb_mm = 30\nquoted_max_force_N = 90\n",
    "broken.toml": "[lqr\nR = 1\n",
    "slow.toml": "[controller]\nrate_hz = 12\n",
    "req_typo.toml": "[requirements]\ntorque_rang_Nm = 10\n",
    "req_range.toml": "[requirements]\nmin_deflection_deg = 100\n",
    "req_empty.toml": "[requirements]\nvolume_weight = 0.5\n",
    "plain.toml": "[lqr]\nR = 0.1\n",
    "cat_grade.csv": "length_mm,width_mm,thickness_mm,grades\n30,12,12,N52\n20,10,5,N99\n",
}

# id: (argv, regex the one error line must match after "error: "); {d} is the data folder
CLI = {
    "element-not-a-spring": (
        ["gains", "prototype_box", "--set", "element.h_mm=1e-6"],
        r".*prototype_box\.toml \(with --set element\.h_mm=1e-6\): element: is not a spring: "
        r"stiffness -\d.*Nm/rad at alpha = 0 deg .*\(allowed: .*k\(alpha\) > 0",
    ),
    "table-degrees-as-rad": (
        ["gains", "--set", "profile.kind=table", "--set", "profile.csv={d}/deg_as_rad.csv"],
        r"{d}/deg_as_rad\.csv: line 3: deflection 5 rad is beyond \+-3\.14159 rad \(degrees",
    ),
    "table-deg-beyond-180": (
        ["gains", "--set", "profile.kind=table", "--set", "profile.csv={d}/deg_big.csv"],
        r"{d}/deg_big\.csv: line 4: deflection 200 deg is beyond \+-180 deg \(allowed: "
        r"\|alpha_deg\| <= 180\)",
    ),
    "table-not-increasing": (
        ["gains", "--set", "profile.kind=table", "--set", "profile.csv={d}/falls.csv"],
        r"{d}/falls\.csv: line 4: alpha not strictly increasing \(0\.1 rad then 0\.05 rad\)",
    ),
    "measured-one-angle": (
        ["element", "--measured", "{d}/one_angle.csv"],
        r"{d}/one_angle\.csv: alpha_deg: 1 distinct non-zero \|deflection\| in 4 rows; degree 7 "
        r"has 4 coefficients and needs at least 4 \(allowed: >= 4 distinct",
    ),
    "degree-even": (
        ["element", "--measured", "{d}/measured.csv", "--degree", "4"],
        r"--degree: 4: is not a positive odd number \(allowed: 1, 3, 5, \.\.\.\)",
    ),
    "degree-not-int": (["element", "--degree", "x"], r"--degree: 'x': not an integer"),
    "measured-missing": (
        ["element", "--measured", "{d}/nope.csv"],
        r"{d}/nope\.csv: cannot read: No such file or directory",
    ),
    "n-alpha-small": (
        ["element", "--n-alpha", "2"],
        r"--n-alpha: 2: is too few deflections \(allowed: >= 3\)",
    ),
    "config-data-file-missing": (
        ["gains", "{d}/missing_csv.toml"],
        r"{d}/missing_csv\.toml: profile\.csv: no such file: {d}/gone\.csv \(allowed: ",
    ),
    "config-cmd-unused-file": (
        ["config", "{d}/unused_missing.toml"],
        r"{d}/unused_missing\.toml: profile\.csv: no such file: {d}/gone\.csv",
    ),
    "config-cmd-parses-table": (
        ["config", "{d}/table_bad.toml"],
        r"{d}/deg_as_rad\.csv: line 3: deflection 5 rad is beyond",
    ),
    "polynomial-not-monotonic": (
        ["gains", "--set", "profile.kind=polynomial", "--set", "profile.coeffs=[30, -5000]"],
        r"--set: profile\.coeffs: polynomial is not monotonic: stiffness -0\.0622 Nm/rad",
    ),
    "vendor-too-short": (
        [
            "element",
            "--set",
            "element.force_source=vendor",
            "--set",
            "element.vendor_csv={d}/v2.csv",
        ],
        r"{d}/v2\.csv: has 2 data rows \(allowed: >= 3 rows\)",
    ),
    "vendor-gap-reach": (
        [
            "element",
            "--set",
            "element.force_source=vendor",
            "--set",
            "element.vendor_csv={d}/v_short.csv",
        ],
        r"{d}/v_short\.csv: table covers gaps up to 1 mm but the element reaches 2\d\.\d+ mm",
    ),
    "geometry-set": (
        ["gains", "prototype_box", "--set", "element.b_mm=70"],
        r"--set: element\.b_mm: radial length 70 mm reaches the axis \(allowed: b < R2 = 60 mm\)",
    ),
    "geometry-file": (
        ["element", "{d}/overlap.toml"],
        r"{d}/overlap\.toml: element\.a_mm: the two boxes of a segment overlap: a = 20 mm",
    ),
    "kind-element-no-section": (
        ["gains", "--set", "profile.kind=element"],
        r"--set: profile\.kind: the config has no \[element\] section",
    ),
    "element-no-section": (
        ["element", "paper_sim"],
        r".*paper_sim\.toml: element: the config has no \[element\] section \(allowed: ",
    ),
    "config-missing": (
        ["gains", "nope.toml"],
        r"nope\.toml: no such config file or shipped config \(allowed: .*paper_sim",
    ),
    "config-is-folder": (["gains", "{d}"], r"{d}: is a folder, not a config file"),
    "config-empty": (["gains", ""], r"'': is empty, not a config file"),
    "invalid-toml": (["gains", "{d}/broken.toml"], r"{d}/broken\.toml: invalid TOML: "),
    "set-no-equals": (["gains", "--set", "lqr"], r"--set: lqr: expected section\.key=value"),
    "set-out-of-range": (["gains", "--set", "lqr.R=0"], r"--set: lqr\.R: 0 is out of range"),
    "only-unknown": (["report", "--only", "foo"], r"--only: foo: unknown study \(allowed: "),
    "only-empty": (["report", "--only", ","], r"--only: ',': names no study"),
    "engine-choice": (
        ["gains", "--engine", "slycot"],
        r"--engine: 'slycot': invalid choice \(allowed: 'closed-form', 'python-control'\)",
    ),
    "unknown-command": (["nosuch"], r"COMMAND: 'nosuch': invalid choice \(allowed: 'gains'"),
    "discrete-rate-pathological": (
        ["gains", "--discrete", "--set", "controller.rate_hz=10"],
        r"--set: controller\.rate_hz: 10 Hz samples the stiffest grid point \(k = 300 Nm/rad\) "
        r"at or beyond its first pathological period pi/omega_d = 0\.07116 s, where zero-order "
        r"hold loses controllability \(allowed: rate_hz > 14\.05 Hz, or a lower schedule\.k_max\)$",
    ),
    "certify-rate-pathological": (
        ["certify", "paper_sim", "--set", "controller.rate_hz=10"],
        r"--set: controller\.rate_hz: 10 Hz samples the stiffest grid point \(k = 300 Nm/rad\) "
        r"at or beyond its first pathological period",
    ),
    "discrete-rate-file": (
        ["gains", "{d}/slow.toml", "--discrete"],
        r"{d}/slow\.toml: controller\.rate_hz: 12 Hz samples the stiffest grid point .*"
        r"\(allowed: rate_hz > 14\.05 Hz",
    ),
    "discrete-stiff-grid": (
        ["gains", "--discrete", "--set", "schedule.k_max=1e5"],
        r".*paper_sim\.toml: controller\.rate_hz: 200 Hz samples the stiffest grid point "
        r"\(k = 100000 Nm/rad\) .* \(allowed: rate_hz > 256\.6 Hz, or a lower schedule\.k_max\)$",
    ),
    "discrete-gain-sign": (
        ["gains", "--discrete", "--set", "controller.rate_hz=20"],
        r"--set: controller\.rate_hz: at 20 Hz the discrete gain N1d \(-0\.205 to 0\.7 A/Nm\) "
        r"changes sign over the grid: .* \(allowed: rate_hz >= 35\.1 Hz, where every gain keeps "
        r"one sign over \[30, 300\] Nm/rad\)$",
    ),
    "discrete-design-typo": (
        ["gains", "--discrete", "--set", "controller.design=lqdr"],
        r"--set: controller\.design: unknown value 'lqdr' \(allowed: one of 'continuous', "
        r"'lqrd', 'dlqr'\)$",
    ),
    "discrete-delay-samples": (
        ["gains", "--discrete", "--set", "controller.delay_samples=2"],
        r"--set: controller\.delay_samples: 2 is out of range \(allowed: 0 <= value <= 1 "
        r"samples\)$",
    ),
    "discrete-fit-exact": (
        ["gains", "--discrete", "--fit", "exact"],
        r"--fit: 'exact': is the continuous N2 law only; the discrete gains have no closed form "
        r"\(allowed: power, rational, rational2, lut with --discrete\)$",
    ),
    "discrete-config-fit-exact": (
        ["gains", "--discrete", "--set", "schedule.fit=exact"],
        r"--set: schedule\.fit: 'exact' is the continuous N2 law only; .*\(allowed: power, ",
    ),
    "design-requirements-typo": (
        ["design", "{d}/req_typo.toml"],
        r"{d}/req_typo\.toml: requirements\.torque_rang_Nm: unknown key \(did you mean "
        r"'torque_range_Nm'\?\) \(allowed: keys of \[requirements\]: torque_range_Nm, ",
    ),
    "design-requirements-range": (
        ["design", "{d}/req_range.toml"],
        r"{d}/req_range\.toml: requirements\.min_deflection_deg: 100 is out of range "
        r"\(allowed: 0 < value <= 90 deg\)$",
    ),
    "design-requirements-empty": (
        ["design", "{d}/req_empty.toml"],
        r"{d}/req_empty\.toml: requirements: states no requirement \(allowed: at least one of "
        r"torque_range_Nm, ",
    ),
    "design-no-requirements": (
        ["design", "{d}/plain.toml"],
        r"{d}/plain\.toml: requirements: the config has no \[requirements\] section \(allowed: ",
    ),
    "design-catalog-grade": (
        ["design", "--catalog", "{d}/cat_grade.csv"],
        r"{d}/cat_grade\.csv: line 3: unknown grade 'N99' \(allowed: one of N35 ",
    ),
    "design-set-range": (
        ["design", "--set", "requirements.max_R2_mm=-5"],
        r"--set: requirements\.max_R2_mm: -5 is out of range \(allowed: 0 < value <= 10000 mm\)$",
    ),
    "design-top-zero": (
        ["design", "--top", "0"],
        r"--top: 0: is not a positive number of designs \(allowed: >= 1\)$",
    ),
    "delay-without-discrete": (
        ["gains", "--delay"],
        r"--delay: needs --discrete \(the continuous design has no delay\) \(allowed: ",
    ),
}


@pytest.fixture
def data(tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    for name, text in FILES.items():
        (folder / name).write_text(text)
    return folder


def run_main(argv):
    try:
        return main(argv)
    except SystemExit as exc:  # argparse errors
        return exc.code


@pytest.mark.parametrize("case", list(CLI))
def test_bad_cli_input(case, data, tmp_path, capsys):
    argv, pattern = CLI[case]
    argv = [a.format(d=data) for a in argv]
    out = tmp_path / "out"
    if argv[0] not in ("config", "nosuch"):
        argv += ["--out", str(out)]
    status = run_main(argv)
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1, err
    assert "Traceback" not in err
    assert re.match("error: " + pattern.format(d=re.escape(str(data))), err), err
    assert "(allowed: " in err, err
    assert not out.exists()


def test_a_toml_file_with_a_bom_is_read(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf[lqr]\nR = 0.1\n")
    assert load_config(path).lqr.R == 0.1


def test_nsea_config_reports_the_files_of_a_good_config(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("alpha_deg,tau_Nm\n0,0\n5,2\n10,6\n")
    (tmp_path / "c.toml").write_text('[profile]\nkind = "table"\ncsv = "p.csv"\n')
    assert main(["config", str(tmp_path / "c.toml")]) == 0
    assert f'csv = "{tmp_path / "p.csv"}"' in capsys.readouterr().out


def test_nsea_config_refuses_a_spring_the_commands_refuse(tmp_path, capsys):
    """It said the config was valid (exit 0) while gains and step refused its profile."""
    path = tmp_path / "c.toml"
    path.write_text('[profile]\nkind = "polynomial"\ncoeffs = [-30.0]\nalpha_max_deg = 10\n')
    assert main(["config", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: profile.coeffs: polynomial is not monotonic")
    assert err.count("\n") == 1


def _table_beyond_pi():
    return TableProfile([0.0, 10.0], [0.0, 1.0])


API = {
    "overrides-string-is-one-item": (
        lambda: load_config("paper_sim", overrides="lqr.R=0.1").lqr.R,
        0.1,
    ),
    "overrides-not-a-list": (
        lambda: load_config("paper_sim", overrides=5),
        r"argument: overrides: expected a list of 'section\.key=value' strings, got int",
    ),
    "overrides-item-not-str": (
        lambda: load_config("paper_sim", overrides=[5]),
        r"argument: overrides: expected 'section\.key=value' strings, got 5",
    ),
    "config-not-a-path": (
        lambda: load_config(5),
        r"argument: config: expected a \.toml path or a shipped config name, got int",
    ),
    "numerics-take-a-config": (
        lambda: lqr_sweep("paper_sim"),
        r"argument: config: expected a Config, got str 'paper_sim' \(allowed: a Config; load a "
        r"file or shipped name with nsea_control\.load_config\('paper_sim'\)\)",
    ),
    "grid-string": (
        lambda: lqr_sweep(Config(), k="30"),
        r"argument: k: expected numbers, got the string '30'",
    ),
    "fit-alpha-string": (
        lambda: fit_measured_profile("0.1", [1.0]),
        r"argument: alpha: expected an array of numbers, got the string '0\.1'",
    ),
    "fit-one-angle": (
        lambda: fit_measured_profile([0.1] * 4, [1.0, 1.1, 0.9, 1.05], degree=7),
        r"argument: alpha: 1 distinct non-zero \|deflection\| in 4 points; degree 7 has 4",
    ),
    "fit-even-degree": (
        lambda: fit_measured_profile([0.1, 0.2], [1.0, 2.0], degree=4),
        r"argument: degree: 4 is not a positive odd integer",
    ),
    "table-string": (
        lambda: TableProfile("0,1", [0.0, 1.0]),
        r"argument: alpha: expected an array of numbers, got the string '0,1'",
    ),
    "table-beyond-pi": (
        _table_beyond_pi,
        r"argument: point 2: deflection 10 rad is beyond \+-3\.14159 rad",
    ),
    "polynomial-string": (
        lambda: PolynomialProfile("30", 0.2),
        r"argument: coeffs: expected an array of numbers, got the string '30'",
    ),
    "sinh-string": (
        lambda: SinhProfile(k0="30", lam=0.04, alpha_max=0.17),
        r"argument: k0: expected a number, got '30'",
    ),
    "n-study-string": (
        lambda: n_study("35", use_cache=False),
        r"argument: N_values: expected numbers, got the string '35'",
    ),
}


@pytest.mark.parametrize("case", list(API))
def test_bad_api_input(case):
    call, expected = API[case]
    if not isinstance(expected, str):
        assert call() == expected
        return
    with pytest.raises(ConfigError) as err:
        call()
    assert re.match(expected, str(err.value)), str(err.value)
    assert "(allowed: " in str(err.value)


def test_one_number_is_one_item_for_the_design_space_studies():
    assert beta_max_study(5, n=3).N == (5,)


def test_an_output_file_name_must_be_plain(tmp_path):
    with OutputDir(tmp_path / "o") as out, pytest.raises(ValueError, match="plain file name"):
        out.path_for("../x")
    assert [p.name for p in (tmp_path / "o").iterdir()] == ["manifest.json"]  # an empty run


def test_every_case_is_in_the_table_of_the_module_docstring():
    doc = __doc__
    for kind, cases in (("CLI", CLI), ("API", API)):
        for case in cases:
            assert re.search(rf"{kind} {re.escape(case)}\b", doc), f"{kind} {case} not in the table"
