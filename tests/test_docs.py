"""The documentation site builds without a warning, and the public API is documented.

- ``test_docs_build_without_warnings``: ``sphinx-build -W --keep-going`` of ``docs/`` with the
  notebooks not executed (``NSEA_DOCS_EXECUTE=off``; ``make docs`` executes them) and the API
  reference as its page of public names only (``NSEA_DOCS_API=public``; ``make docs`` writes a
  page per module too, and its docstrings are validated below without a build), into a
  temporary folder; the generated pages (config fields, CLI, paper numbers) are then checked
  against the code that generated them.
- ``test_public_api_is_documented``: every public function and class of
  ``nsea_control.__all__`` has a docstring whose parameter list names every parameter it takes
  (numpydoc's validation: GL08 no docstring, PR01 a parameter not documented, PR02 a documented
  parameter that does not exist); a dataclass documents its fields as the project's convention
  says, one docstring per field (read from the source as Sphinx reads it), or in its Parameters.
"""

from __future__ import annotations

import dataclasses
import html
import importlib
import inspect
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import nsea_control as nc

sphinx = pytest.importorskip("sphinx")
numpydoc_validate = pytest.importorskip("numpydoc.validate")

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

EXEMPT: dict[str, str] = {
    "__version__": "a version string, not a function or class",
}
"""Public names not held to a parameter list, with the reason."""

CHECKS = ("GL08", "PR01", "PR02")
"""numpydoc validation codes that fail the test."""


@pytest.fixture(scope="module")
def built_site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("docs")
    env = {**os.environ, "NSEA_DOCS_EXECUTE": "off", "NSEA_DOCS_API": "public", "MPLBACKEND": "Agg"}
    cmd = [
        sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q", "-j", "1",
        "-d", str(out / "doctrees"), str(DOCS), str(out / "html"),
    ]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"sphinx-build failed:\n{proc.stdout[-3000:]}\n{proc.stderr}"
    assert "WARNING" not in proc.stderr, proc.stderr
    assert "ERROR" not in proc.stderr, proc.stderr
    return out / "html"


def _text(page: Path) -> str:
    text = html.unescape(re.sub(r"<[^>]+>", "", page.read_text()))
    return " ".join(text.split())


def test_docs_build_without_warnings(built_site):
    for page in ["index", "cli", "config", "paper", "api/public", "physics/lqr"]:
        assert (built_site / f"{page}.html").is_file(), page
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        assert (built_site / "notebooks" / f"{nb.stem}.html").is_file(), nb.name


def test_config_reference_lists_every_field(built_site):
    from nsea_control.commands.config_cmd import field_reference

    text = _text(built_site / "config.html")
    for section, _summary, cls in field_reference():
        assert f"[{section}]" in text, section
        for row in cls.field_table():
            assert row.name in text, f"{section}.{row.name}"
            assert " ".join(row.allowed.split()) in text, row.allowed


def test_cli_reference_lists_every_command(built_site):
    from nsea_control.cli import build_parser

    text = _text(built_site / "cli.html")
    parser = build_parser()
    subs = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, sub in subs.choices.items():
        assert f"nsea {name}" in text, name
        for action in sub._actions:
            for flag in action.option_strings:
                assert flag in text, f"nsea {name} {flag}"


def test_paper_page_shows_the_computed_numbers(built_site):
    text = _text(built_site / "paper.html")
    sweep = nc.lqr_sweep(nc.load_config("paper_sim"))
    assert f"{sweep.N_FF:.6g}" in text
    assert f"{sweep.N1[0]:.6g}" in text
    assert "Computed with nsea-control" in text


def _field_docs(cls) -> dict[str, str]:
    """Attribute docstrings of a class and its bases, as Sphinx's autodoc reads them."""
    from sphinx.pycode import ModuleAnalyzer

    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__[:-1]):
        try:
            analyzer = ModuleAnalyzer.for_module(klass.__module__)
        except Exception:  # a base outside the package (no source to read)
            continue
        for (scope, name), lines in analyzer.find_attr_docs().items():
            if scope == klass.__qualname__ and "".join(lines).strip():
                docs[name] = "".join(lines)
    return docs


def _problems(name: str) -> list[str]:
    obj = getattr(nc, name)
    if not (inspect.isclass(obj) or callable(obj)):
        module = importlib.import_module(f"nsea_control.{nc._EXPORTS[name]}")
        from sphinx.pycode import ModuleAnalyzer

        docs = ModuleAnalyzer.for_module(module.__name__).find_attr_docs()
        return [] if ("", name) in docs else ["GL08 constant without a docstring"]
    result = numpydoc_validate.validate(f"nsea_control.{name}")
    errors = [f"{code} {msg}" for code, msg in result["errors"] if code in CHECKS]
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        # fields: one docstring each (the convention), or a Parameters entry
        documented = set(_field_docs(obj))
        undocumented = [
            f.name for f in dataclasses.fields(obj) if f.init and f.name not in documented
        ]
        errors = [e for e in errors if not e.startswith("PR01")]
        params = {p.name for p in inspect.signature(obj).parameters.values()}
        listed = set(re.findall(r"^(\w+) :", inspect.getdoc(obj) or "", flags=re.M))
        undocumented = [f for f in undocumented if f not in listed and f in params]
        if undocumented:
            errors.append(f"fields without a docstring: {undocumented}")
    return errors


PUBLIC = [n for n in nc.__all__ if n not in EXEMPT]


def test_exemptions_are_public_names():
    assert set(EXEMPT) <= set(nc.__all__)


@pytest.mark.parametrize("name", PUBLIC)
def test_public_api_is_documented(name):
    problems = _problems(name)
    assert not problems, f"nsea_control.{name}: " + "; ".join(problems)
