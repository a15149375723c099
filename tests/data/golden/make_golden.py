"""Record the golden outputs of ``nsea gains|step|bode|transparency`` (issue 8, item 5).

Run from the repository root with the code whose numbers are to be kept::

    .venv/bin/python tests/data/golden/make_golden.py

For every shipped config (and a few variants that exercise the sampled controller, the current
limit and the fitted / tabulated N2 laws) it runs the command as a user does, in a subprocess,
and keeps ``summary.json`` without the volatile keys (runtime, version, paths) and the CSV
tables (the step torques every 5th sample). ``tests/test_golden.py`` checks that the current
code reproduces them: 1e-9 relative on gains, 1e-6 Nm on torques, 1e-3 relative on bandwidths
and times.

The files of this folder were made at commit 16a241e (the last commit on the old simulator core),
except those of configs shipped later, recorded on the code that added them (``prototype_mismatch``:
the gearbox/mismatch branch of issue 9). Name cases to record only those::

    .venv/bin/python tests/data/golden/make_golden.py prototype_mismatch
"""

from __future__ import annotations

import csv
import gzip
import io
import json
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
COMMANDS = ("gains", "step", "bode", "transparency")
CONFIGS = (
    "paper_sim",
    "prototype_box",
    "arc_r40",
    "arc_r63",
    "prototype_mismatch",
    "prototype_200hz",
)
VARIANTS = {
    "paper_sim-sampled": ("paper_sim", ["controller.sampled=true"]),
    "paper_sim-sampled-limit": (
        "paper_sim",
        ["controller.sampled=true", "controller.current_limit_A=3.0"],
    ),
    "paper_sim-limit": ("paper_sim", ["controller.current_limit_A=2.0"]),
    "paper_sim-fit": ("paper_sim", ["controller.schedule='fit'"]),
    "paper_sim-lut": ("paper_sim", ["controller.schedule='lut'"]),
}
VOLATILE = ("runtime_s", "version", "config", "files")
STEP_DECIMATION = 5


def cases():
    """``(case name, config, overrides, commands)`` of every golden file."""
    for name in CONFIGS:
        yield name, name, [], COMMANDS
    for case, (config, overrides) in VARIANTS.items():
        yield case, config, overrides, ("step", "bode", "transparency")


def run_command(command: str, config: str, overrides: list[str], out: Path) -> None:
    """``nsea COMMAND CONFIG --set ... --out OUT`` in a subprocess; raises on failure."""
    args = [sys.executable, "-m", "nsea_control.cli", command, config, "--out", str(out)]
    for item in overrides:
        args += ["--set", item]
    subprocess.run(args, check=True, capture_output=True, text=True)


def read_outputs(command: str, out: Path) -> dict:
    """The kept part of one run: summary without volatile keys, CSV tables as columns."""
    summary = json.loads((out / "summary.json").read_text())
    for key in VOLATILE:
        summary.pop(key, None)
    tables = {}
    for path in sorted(out.glob("*.csv")):
        rows = list(csv.reader(io.StringIO(path.read_text())))
        header, body = rows[0], rows[1:]
        if path.name == "step.csv":
            body = body[::STEP_DECIMATION]
        tables[path.name] = {"header": header, "rows": body}
    return {"summary": summary, "tables": tables}


def main(only: list[str] | None = None) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for case, config, overrides, commands in cases():
            if only and case not in only:
                continue
            record = {"config": config, "overrides": overrides, "outputs": {}}
            for command in commands:
                out = Path(tmp) / case / command
                run_command(command, config, overrides, out)
                record["outputs"][command] = read_outputs(command, out)
                print(f"{case} {command}: recorded", flush=True)
            data = json.dumps(record, indent=1).encode()
            (HERE / f"{case}.json.gz").write_bytes(gzip.compress(data, mtime=0))


if __name__ == "__main__":
    main(sys.argv[1:])
