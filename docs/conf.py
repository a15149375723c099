"""Sphinx configuration of the nsea-control documentation site (``make docs``).

Generated at build time, never typed in: the API stubs of ``nsea_control.__all__``, the CLI
reference (from ``nsea_control.cli.build_parser()``), the config-field reference (from
``nsea_control.params``) and the numbers of the "reproduce the paper" page (the toolbox is run).
See ``_ext/nsea_docs.py``. ``NSEA_DOCS_EXECUTE=off`` builds without executing the notebooks
(the test does; ``make docs`` executes them); ``NSEA_DOCS_API=public`` leaves out the API's
module pages (the test's fast build; ``make docs`` builds them).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import nsea_control  # noqa: E402

project = "nsea-control"
author = "nsea-control developers"
copyright = "nsea-control developers"
release = nsea_control.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
    "nsea_docs",
]

templates_path = ["_templates"]
exclude_patterns = ["_build", "**.ipynb_checkpoints", "Thumbs.db", ".DS_Store"]
if os.environ.get("NSEA_DOCS_API", "all") == "public":  # the tests' fast build: no module pages
    exclude_patterns.append("api/sub/*")
smartquotes = False  # option names (--set), quoted values ('current') stay as typed
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}

# API reference: pages written by nsea_docs (config-inited); autosummary tables without stubs
# (each object is documented once, on its module's page), numpydoc for the docstrings.
autosummary_generate = False
autosummary_imported_members = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"
autodoc_inherit_docstrings = True
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()  # tests/test_docs.py validates instead

# Notebooks: executed at build by myst-nb unless NSEA_DOCS_EXECUTE=off.
nb_execution_mode = os.environ.get("NSEA_DOCS_EXECUTE", "force")
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
myst_enable_extensions = ["dollarmath", "colon_fence"]

html_theme = "pydata_sphinx_theme"
html_title = f"nsea-control {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "collapse_navigation": True,  # lighter pages, faster writes
    "navigation_depth": 2,
}
html_static_path: list[str] = []
