"""Import layers (DESIGN.md): the import-linter contract holds, fails on a new upward import or
cycle, numerics never import `config`/`build`, and `import nsea_control` and `nsea --help` stay
fast."""

from __future__ import annotations

import importlib
import json
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import nsea_control
from nsea_control import cli

ROOT = Path(__file__).resolve().parents[1]
LINT = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which(
    "lint-imports"
)
needs_linter = pytest.mark.skipif(LINT is None, reason="import-linter not installed (test extra)")

NUMERICS = (
    "profile", "element", "model", "plant", "design", "controllers", "sim",
    "analysis", "metrics",
)  # fmt: skip
"""The numerics of the brief: none may import `config` or `build`."""


def lint(cwd: Path, pythonpath: Path | None = None) -> subprocess.CompletedProcess:
    env = None
    if pythonpath is not None:
        import os

        env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    return subprocess.run(
        [LINT, "--no-cache"], cwd=cwd, capture_output=True, text=True, env=env, check=False
    )


@needs_linter
def test_the_import_contracts_are_kept():
    result = lint(ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "3 kept, 0 broken" in result.stdout


@pytest.fixture(scope="module")
def package_copy(tmp_path_factory):
    """A copy of the package and its contract, to break on purpose."""
    root = tmp_path_factory.mktemp("layers")
    shutil.copytree(
        ROOT / "nsea_control", root / "nsea_control", ignore=shutil.ignore_patterns("__pycache__")
    )
    shutil.copy(ROOT / "pyproject.toml", root / "pyproject.toml")
    return root


@needs_linter
@pytest.mark.parametrize(
    ("module", "line", "broken"),
    [
        (
            "profile.py",
            "from . import controllers",
            "nsea_control.profile is not allowed to import",
        ),
        ("params.py", "from . import config", "nsea_control.params is not allowed to import"),
        ("_io.py", "from . import params", "nsea_control._io is not allowed to import"),
        ("design/lqr.py", "from ..config import load_config", "Numerics never read configs"),
        ("element/geometry.py", "from .slice_model import ARC_COEFFICIENT", "No import cycles"),
    ],
)
def test_a_new_upward_import_or_cycle_breaks_the_contract(package_copy, module, line, broken):
    path = package_copy / "nsea_control" / module
    original = path.read_text()
    try:
        path.write_text(original + f"\n{line}  # noqa\n")
        result = lint(package_copy, pythonpath=package_copy)
    finally:
        path.write_text(original)
    assert result.returncode != 0, result.stdout
    assert broken in result.stdout, result.stdout


def test_every_existing_numerics_module_is_in_the_forbidden_contract():
    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (forbidden,) = [c for c in contracts["contracts"] if c["type"] == "forbidden"]
    package = ROOT / "nsea_control"
    existing = {m for m in NUMERICS if (package / m).is_dir() or (package / f"{m}.py").is_file()}
    assert {m.removeprefix("nsea_control.") for m in forbidden["source_modules"]} == existing
    assert set(forbidden["forbidden_modules"]) == {"nsea_control.config", "nsea_control.build"}


def test_import_nsea_control_loads_no_numerics_and_takes_well_under_a_second():
    code = (
        "import sys, time; t = time.perf_counter(); import nsea_control; "
        "dt = time.perf_counter() - t; "
        "heavy = [m for m in ('control', 'scipy', 'matplotlib', 'numpy') if m in sys.modules]; "
        "print(dt, ','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    seconds, heavy = out.stdout.split()[0], out.stdout.split()[1:]
    assert heavy == [], heavy
    assert float(seconds) < 0.5


HEAVY = ("control", "scipy", "matplotlib", "numba", "cvxpy")
"""Modules that take seconds to import: none of them is needed to print a help text."""


def test_help_of_nsea_and_of_every_command_imports_no_numerics():
    # one process for every help text; what each one loaded is checked on its own
    code = (
        "import contextlib, importlib, io, json, sys\n"
        "from nsea_control.cli import COMMANDS, main\n"
        "names = [importlib.import_module(f'nsea_control.commands.{c}').NAME for c in COMMANDS]\n"
        "out = {}\n"
        "for argv in [[], *([n] for n in names)]:\n"
        "    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
        "        main([*argv, '--help'])\n"
        f"    heavy = [m for m in {HEAVY!r} if m in sys.modules]\n"
        "    out[' '.join(['nsea', *argv, '--help'])] = heavy\n"
        "print(json.dumps(out))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = json.loads(run.stdout)
    assert len(loaded) == 1 + len(cli.COMMANDS)
    assert {argv: heavy for argv, heavy in loaded.items() if heavy} == {}


@pytest.mark.parametrize("command", ["gains", "step"])
def test_nsea_gains_and_step_import_neither_python_control_nor_scipy_signal(tmp_path, command):
    """python-control (2 s with scipy.signal) is imported where a python-control object is made
    or a scenario's verdict needs a linearised loop: not to design and export a gain schedule,
    nor for a step study none of whose scenarios fails (paper_sim); the winding temperature is
    its own zero-order-hold recursion, not a scipy.signal filter."""
    code = (
        "import sys\n"
        "from nsea_control.cli import main\n"
        f"assert main([{command!r}, '--out', {str(tmp_path / 'out')!r}]) == 0\n"
        "print('control' in sys.modules, 'scipy.signal' in sys.modules)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split()[-2:] == ["False", "False"]


def test_the_certificate_study_runs_without_python_control_scipy_signal_or_ndimage():
    """The report forks its certificate first, beside everything else, once the modules its run
    needs are imported (``Study.preload``): no more than those (registry.study imports the
    study modules up to its own)."""
    code = (
        "import sys\n"
        "from nsea_control import load_config\n"
        "from nsea_control.studies.registry import study\n"
        "certify = study('certify', 'report')\n"
        "certify.preload()\n"
        "print('nsea_control.studies.certify' in sys.modules)\n"
        "certify.run(load_config('paper_sim'), progress=False)\n"
        "print(*(name in sys.modules for name in ('control', 'scipy.signal', 'scipy.ndimage')))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split()[-4:] == ["True", "False", "False", "False"]


def test_a_registered_study_is_found_by_name_and_group():
    from nsea_control.studies.registry import registry, study

    for name, registered in registry().items():
        assert study(name) is registered
        assert study(name, registered.group) is registered
    with pytest.raises(KeyError):
        study("certify", "datasheet")


def test_each_command_module_runs_the_command_its_name_says():
    import importlib

    for module in cli.COMMANDS:
        command = importlib.import_module(f"nsea_control.commands.{module}")
        assert command.NAME == cli.command_name(module)


def test_running_one_command_imports_only_that_command_module():
    code = (
        "import sys\n"
        "from nsea_control.cli import COMMANDS, build_parser\n"
        "args = build_parser('analyze').parse_args(['analyze', 'log.csv'])\n"
        "print(sorted(m for m in COMMANDS if f'nsea_control.commands.{m}' in sys.modules))\n"
        "print(args._run.__module__, args.log)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.split() == ["['analyze']", "nsea_control.commands.analyze", "log.csv"]


def test_every_public_name_resolves_and_all_agrees_with_the_lazy_table():
    assert set(nsea_control.__all__) == {*nsea_control._EXPORTS, "__version__"}
    for name in nsea_control.__all__:
        assert getattr(nsea_control, name) is not None
    importlib.import_module("nsea_control.sim.simulate")  # must not shadow the function
    assert callable(nsea_control.simulate)
    assert callable(nsea_control.sim.simulate)
    assert nsea_control.profile_from_config.__module__ == "nsea_control.build"
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = nsea_control.nope
