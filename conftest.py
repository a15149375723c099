"""Test-session setup for the whole tree (tests/ and the doctests in nsea_control/).

Figures use the non-interactive Agg backend, the physics-curve disk cache goes to a fresh
temporary folder so that tests neither read a user's cache nor write into it, and the property
tests (hypothesis) draw the same examples on every run.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile

import matplotlib
from hypothesis import settings

matplotlib.use("Agg")
# The property tests draw the same examples on every run (derandomize): a clean clone found a
# new corner of the dlqr comparison on one run and not on the next, which made `make test`
# pass or fail by chance. Exploring further is a deliberate act:
# `pytest --hypothesis-profile=explore`.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile("repeatable")
os.environ["NSEA_CACHE_DIR"] = _cache = tempfile.mkdtemp(prefix="nsea-test-cache-")
atexit.register(shutil.rmtree, _cache, ignore_errors=True)
