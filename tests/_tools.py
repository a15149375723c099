"""Helpers of the test suite (imported by the tests, not collected)."""

from __future__ import annotations

import os

import pytest


def in_ci() -> bool:
    """``CI=true`` (set by GitHub Actions, GitLab CI and most others)."""
    return os.environ.get("CI", "").strip().lower() in {"true", "1", "yes"}


def missing_tool(reason: str) -> None:
    """Skip locally (with the reason); fail where CI runs, so that a missing tool is not a pass."""
    if in_ci():
        pytest.fail(f"{reason} (CI=true: a missing tool fails the suite)", pytrace=False)
    pytest.skip(reason)
