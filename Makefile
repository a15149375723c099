# nsea-control: `make demo` installs and runs the main job; `make test` installs and runs the tests;
# `make docs` builds the documentation site into docs/_build/html.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_CONFIG ?= paper_sim

.PHONY: install demo browser test bench docs lint format clean dist dist-check

# pip byte-compiles a regular install but not an editable one: compileall does it here, as a
# user's installed copy has it (`nsea report` imports 90 of the package's modules).
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,docs]'
	$(BIN)/python -m compileall -q nsea_control >/dev/null
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/nsea report $(DEMO_CONFIG) --out results/report
	@echo "demo report: $(CURDIR)/results/report/report.html (open it in a browser; summary.json beside it)"

# Headless chromium for the report's browser test (tests/test_report.py skips without it).
# Installs Debian's chromium when missing (needs root or password-less sudo); never fails.
browser:
	@if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then \
		echo "chromium: $$(command -v chromium || command -v chromium-browser)"; \
	elif ! command -v apt-get >/dev/null 2>&1; then \
		echo "chromium: no apt-get here; the browser test will be skipped"; \
	else \
		SUDO=""; [ "$$(id -u)" = 0 ] || SUDO="sudo -n"; \
		{ $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq chromium; } >/dev/null 2>&1 \
			&& echo "chromium: installed" \
			|| echo "chromium: could not be installed; the browser test will be skipped"; \
	fi

test: $(STAMP)
	-@timeout 240 $(MAKE) --no-print-directory browser || echo "chromium: install timed out; the browser test will be skipped"
	$(BIN)/python -m pytest -q -n auto

# Sphinx, warnings as errors; the notebooks are executed by myst-nb (NB_EXECUTE=off skips that).
SPHINXOPTS ?= -W --keep-going -j 1
docs: $(STAMP)
	$(BIN)/sphinx-build -b html $(SPHINXOPTS) docs docs/_build/html
	@echo "docs: $(CURDIR)/docs/_build/html/index.html"

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

# sdist + wheel into dist/; dist-check installs the wheel in a fresh venv (no editable install,
# no source tree on the path) and runs the main job on the shipped default config from it.
dist: $(STAMP)
	rm -rf dist
	$(BIN)/python -m build --outdir dist . >/dev/null
	@ls dist

dist-check: dist
	rm -rf build/dist-check && $(PYTHON) -m venv build/dist-check
	build/dist-check/bin/python -m pip install --quiet dist/*.whl
	cd build && dist-check/bin/nsea report $(DEMO_CONFIG) --out dist-check/report --no-progress
	cd build && dist-check/bin/python -c "import nsea_control, pathlib; \
		assert 'site-packages' in nsea_control.__file__, nsea_control.__file__; \
		assert (pathlib.Path(nsea_control.__file__).parent / 'py.typed').is_file()"
	@echo "dist-check: the wheel installs and runs nsea report $(DEMO_CONFIG)"

# ruff, and the import layers of DESIGN.md ([tool.importlinter] in pyproject.toml)
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

clean:
	rm -rf $(VENV) results .pytest_cache .hypothesis build *.egg-info docs/_build docs/api/index.rst docs/api/public.rst docs/api/sub docs/notebooks
