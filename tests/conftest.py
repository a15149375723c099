"""Shared fixtures: the paper's config and its sweep; tools that CI must have."""

from __future__ import annotations

import shutil

import pytest
from _tools import missing_tool

from nsea_control import Config, load_config, lqr_sweep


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
