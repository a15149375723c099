"""Test-session setup for the whole tree (tests/ and the doctests in nsea_control/).

Figures use the non-interactive Agg backend, and the physics-curve disk cache goes to a fresh
temporary folder so that tests neither read a user's cache nor write into it.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile

import matplotlib

matplotlib.use("Agg")
os.environ["NSEA_CACHE_DIR"] = _cache = tempfile.mkdtemp(prefix="nsea-test-cache-")
atexit.register(shutil.rmtree, _cache, ignore_errors=True)
