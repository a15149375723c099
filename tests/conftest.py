"""Shared fixtures: the paper's config and its sweep."""

from __future__ import annotations

import pytest

from nsea_control import Config, load_config, lqr_sweep


@pytest.fixture(scope="session")
def paper_config() -> Config:
    return load_config("paper_sim")


@pytest.fixture(scope="session")
def paper_sweep(paper_config):
    return lqr_sweep(paper_config)
