"""Every number `nsea gains|step|bode|transparency` printed before the model core was replaced
stays the same (issue 8, item 5).

The golden files in ``tests/data/golden/`` were recorded by ``make_golden.py`` in that folder on
the old simulator core, for every shipped config and for variants with the sampled controller,
the current limit and the fitted / tabulated N2 laws. Tolerances: 1e-9 relative on gains, 1e-6 Nm
on torques, 1e-3 relative on bandwidths and times.
"""

from __future__ import annotations

import csv
import gzip
import io
import json
import math
from pathlib import Path

import pytest

from nsea_control.cli import main

GOLDEN = Path(__file__).parent / "data" / "golden"
VOLATILE = ("runtime_s", "version", "config", "files")
CASES = sorted(p.name.removesuffix(".json.gz") for p in GOLDEN.glob("*.json.gz"))
STEP_DECIMATION = 5


def tolerance(key: str) -> tuple[float, float]:
    """``(relative, absolute)`` tolerance of a value by the name of its key or column."""
    if key.endswith("_s") or "bandwidth" in key or key == "freq_hz" or key == "freqs_hz":
        return 1e-3, 1e-9
    if key.endswith("_Nm") or key.startswith("tau_") or key == "error_amp_Nm":
        return 0.0, 1e-6
    if key == "gain_db":
        return 0.0, 1e-4  # 1e-6 Nm on a 1 Nm amplitude is 1e-5 dB
    if key in ("phase_deg", "gain", "phase"):
        return 0.0, 1e-3
    if key == "overshoot_pct":
        return 0.0, 1e-3
    return 1e-9, 1e-12  # gains, fits, stiffnesses, python-control's linearised loops


def _number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def assert_close(got, want, path: str) -> None:
    """Recursive comparison of a JSON-like structure, tolerance by the innermost key."""
    key = path.rsplit(".", 1)[-1].split("[", 1)[0]
    if isinstance(want, dict):
        assert isinstance(got, dict), path
        assert set(got) == set(want), f"{path}: keys {sorted(set(got) ^ set(want))}"
        for k in want:
            assert_close(got[k], want[k], f"{path}.{k}")
        return
    if isinstance(want, list):
        assert isinstance(got, list), path
        assert len(got) == len(want), f"{path}: length"
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            assert_close(g, w, f"{path}[{i}]")
        return
    if isinstance(want, bool) or isinstance(want, str) or want is None:
        assert got == want, f"{path}: {got!r} != {want!r}"
        return
    g, w = float(got), float(want)
    if math.isnan(w):
        assert math.isnan(g), f"{path}: {g!r}, want NaN"
        return
    rel, abs_ = tolerance(key)
    assert abs(g - w) <= rel * abs(w) + abs_, f"{path}: {g!r} != {w!r} (rel {rel}, abs {abs_})"


def assert_table_close(got_text: str, want: dict, path: str) -> None:
    rows = list(csv.reader(io.StringIO(got_text)))
    header, body = rows[0], rows[1:]
    if path.endswith("step.csv"):
        body = body[::STEP_DECIMATION]
    assert header == want["header"], f"{path}: header"
    assert len(body) == len(want["rows"]), f"{path}: rows"
    for r, (g_row, w_row) in enumerate(zip(body, want["rows"], strict=True)):
        for col, g, w in zip(header, g_row, w_row, strict=True):
            gv, wv = _number(g), _number(w)
            if wv is None:
                assert g == w, f"{path} row {r + 2} {col}: {g!r} != {w!r}"
            else:
                assert_close(gv, wv, f"{path}[{r + 2}].{col}")


def _load(case: str) -> dict:
    return json.loads(gzip.decompress((GOLDEN / f"{case}.json.gz").read_bytes()))


def _outputs(case: str):
    record = _load(case)
    for command in record["outputs"]:
        yield record["config"], record["overrides"], command


@pytest.mark.slow
@pytest.mark.parametrize(
    ("case", "command"),
    [(c, cmd) for c in CASES for _, _, cmd in _outputs(c)],
)
def test_new_core_reproduces_the_recorded_outputs(case, command, tmp_path, capsys):
    record = _load(case)
    argv = [command, record["config"], "--out", str(tmp_path)]
    for item in record["overrides"]:
        argv += ["--set", item]
    assert main(argv) == 0, capsys.readouterr().err
    want = record["outputs"][command]
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in VOLATILE:
        summary.pop(key, None)
    assert_close(summary, want["summary"], f"{case}/{command}/summary")
    for name, table in want["tables"].items():
        assert_table_close((tmp_path / name).read_text(), table, f"{case}/{command}/{name}")


def test_golden_files_cover_every_shipped_config_and_command():
    from nsea_control.config import shipped_configs

    for name in shipped_configs():
        assert name in CASES, f"no golden file for shipped config {name}"
        assert set(_load(name)["outputs"]) == {"gains", "step", "bode", "transparency"}


def test_the_golden_comparison_catches_a_factor_of_two():
    want = {"results": [{"rise_time_s": 0.02, "bandwidth_hz": 7.3, "tau_to_Nm": 1.0}]}
    for key in ("rise_time_s", "bandwidth_hz", "tau_to_Nm"):
        got = json.loads(json.dumps(want))
        got["results"][0][key] *= 2
        with pytest.raises(AssertionError):
            assert_close(got, want, "summary")
    assert_close(json.loads(json.dumps(want)), want, "summary")
