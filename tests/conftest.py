"""Shared fixtures: the paper's config and its sweep; tools that CI must have."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from _tools import missing_tool

from nsea_control import Config, load_config, lqr_sweep

WARM = Path(__file__).with_name("_warm.py")
WARM_PARTS = 2
WARM_SIZES = (4, 8)
"""State sizes of the kernels whose presence in the compiled cache means the warm-up ran."""


def _cache_is_cold() -> bool:
    from nsea_control.sim.integrator import kernel_is_cached

    return not all(kernel_is_cached(size) for size in WARM_SIZES)


def pytest_sessionstart(session):
    """Under xdist, compile the simulator's kernels first, one part per core (``_warm.py``):
    otherwise every worker compiles the same specialisations at the same time. Runs in the
    controlling process before the workers start; nothing to do when the cache is warm."""
    config = session.config
    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return
    if not _cache_is_cold():
        return
    t0 = time.perf_counter()
    env = {**os.environ, "MPLBACKEND": "Agg"}
    procs = [subprocess.Popen([sys.executable, str(WARM), str(part)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for part in range(WARM_PARTS)]  # fmt: skip
    failed = []
    for proc in procs:
        out = proc.communicate()[0].strip()
        if proc.returncode:
            failed.append(f"part {proc.args[-1]}: {out.splitlines()[-1] if out else '?'}")
    line = f"compiled the simulator's kernels in {time.perf_counter() - t0:.0f} s"
    if failed:
        line += "; warm-up failed, the workers compile instead: " + "; ".join(failed)
    reporter = config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        reporter.write_line(line)


@pytest.fixture
def gcc() -> str:
    """Path of the C compiler (skip locally without one; fail under CI=true)."""
    path = shutil.which("gcc")
    if path is None:
        missing_tool("gcc not installed: the exported C header cannot be compiled")
    return path


@pytest.fixture
def cc() -> str:
    """Path of the system C compiler ``cc`` (skip locally without one; fail under CI=true)."""
    path = shutil.which("cc")
    if path is None:
        missing_tool("cc not installed: the exported discrete C header cannot be compiled")
    return path


@pytest.fixture(scope="session")
def paper_config() -> Config:
    return load_config("paper_sim")


@pytest.fixture(scope="session")
def paper_sweep(paper_config):
    return lqr_sweep(paper_config)
