# The README's commands. Each one sets itself up: .venv is (re)built when missing
# or when pyproject.toml changed since it was last installed.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
BIN := $(VENV)/bin
# the tests on every core (pytest-xdist); the users of a shared session fixture stay on one
# worker (tests/conftest.py). PARALLEL= runs them in one process.
PARALLEL ?= -n auto --dist loadgroup

help:
	@echo "make test          install everything (.venv), ruff, the test suite"
	@echo "make report        regenerate reports/ (make report-check: in headless Chromium)"
	@echo "make docs          the documentation site, offline, into docs/_build/html"
	@echo "make docs-check    build it and check it in headless Chromium"
	@echo "make notebooks     JupyterLab on notebooks/"
	@echo "make readme-figure the README's picture;  make lint: ruff;  make clean-venv"

.PHONY: help test report report-check docs docs-check readme-figure notebooks lint clean-venv

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[all,test,dev]'
	$(BIN)/python -m encircle_core.sim.warmup
	@touch $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check .
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m pytest $(PARALLEL)

# the edit-test loop: lint, then every test not marked slow (make test runs them all)
.PHONY: check
check: $(STAMP)
	$(BIN)/ruff check .
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m pytest $(PARALLEL) -m "not slow" -q

report: $(STAMP)
	$(BIN)/encircle report --out reports

# reports/ in headless Chromium: no broken image or link, no console error (needs chromium)
report-check: $(STAMP)
	$(BIN)/python -m analysis.report.browser_check reports

# the documentation site (Sphinx; docs/site), offline, into docs/_build/html: executes the
# notebooks in quick mode (cached in docs/_build/.notebooks until they or the code change)
docs: $(STAMP)
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m sphinx -b html -q -W --keep-going docs/site docs/_build/html

# the site in headless Chromium: no broken link or image, no console error, nothing remote
docs-check: docs
	$(BIN)/python -m analysis.report.browser_check docs/_build/html

# the README's picture, regenerated from a simulation
readme-figure: $(STAMP)
	$(BIN)/python -m analysis.report.readme_figure docs/paper-fig4-trajectories.png

# JupyterLab on notebooks/: the .py files are the source (jupytext percent format, paired
# with .ipynb); --sync (re)writes the git-ignored .ipynb from them, or the .py from an
# .ipynb saved later. The jupytext extension of JupyterLab keeps the pair in step on save.
notebooks: $(STAMP)
	$(BIN)/jupytext --sync notebooks/*.py
	$(BIN)/jupyter lab notebooks

lint: $(STAMP)
	$(BIN)/ruff check .

clean-venv:
	rm -rf $(VENV)
