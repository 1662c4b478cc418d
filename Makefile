# Two commands on a fresh machine with Python 3.11:
#   make run    create .venv, install everything, run the whole workflow on raw_data/
#   make test   the same install, the system browser for the report test, then every test suite
# Also: make test-fast, lint, docs, unlock, examples, bench, clean (README, "Set-up").
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: run test test-e2e test-fast lint docs unlock browser examples bench clean fuzz slurm

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The package's bytecode, compiled ahead (incremental: only changed sources). pip compiles the
# dependencies at install but not an editable package's own sources, and with PYTHONDONTWRITEBYTECODE
# set (common in CI and containers) nothing caches them: every workflow job (~160 per run) and every
# test process would compile the ~120 modules it imports again (0.3-1.5 s of CPU each).
BYTECODE := $(BIN)/python -m compileall -q src >/dev/null

# `make run` shows progress and the verdict only: the profile sets `quiet: rules`, and this filter
# drops Snakemake's banner, job-stats table, timestamps and per-job scheduling lines (errors, warnings
# and the "N of M steps done" lines pass). Each job's detail is in its log under logs/. The last
# lines (fwav-ident status --brief) say what was produced, where the report is and how many logs
# were rejected or warned, also when there was nothing to do.
SHELL := /bin/bash
QUIET := grep --line-buffered -vE '^(\[[A-Z][a-z]{2} .*[0-9]{4}\]|Select jobs to execute\.\.\.|Execute [0-9]+ jobs\.\.\.|Finished jobid: .*|SNAKEMAKE|=+|  (Date|Workflow ID|Platform|Host|User|Snakemake version|Python version|Command|Snakefile|Base directory|Run directory|Working directory|Config file\(s\)|Config MD5): .*|Using (shell|profiles|workflow specific profile).*|Assuming unrestricted shared filesystem usage\.|Building DAG of jobs\.\.\.|Provided cores: [0-9]+|Rules claiming more threads will be scaled down\.|Job stats:|job +count|-+ +-+|[a-z][A-Za-z_0-9.-]* +[0-9]+|)$$'
run: $(STAMP)
	@$(BYTECODE)
	@set -o pipefail; $(BIN)/snakemake --profile profiles/default 2>&1 | { $(QUIET) || true; }; \
	rc=$$?; $(BIN)/fwav-ident status --brief; exit $$rc

# After a killed run ("Directory cannot be locked"): remove Snakemake's stale lock.
unlock: $(STAMP)
	$(BIN)/snakemake --profile profiles/default --unlock

# The documentation site (Sphinx, offline) in docs/_build/html; warnings are errors. The API stubs
# (docs/_autosummary, ignored by git) are regenerated every time.
docs: $(STAMP)
	$(BIN)/python -m fwav_ident.docs_gen --check
	rm -rf docs/_autosummary  # generated stubs of modules that were renamed would warn
	$(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

# Headless Chromium for the report test (Debian package; Playwright drives it, no browser download).
# Installs only chromium and what it depends on: no recommended packages, no upgrade of packages
# that are already installed.
BROWSER_INSTALL := apt-get install -y -qq --no-install-recommends --no-upgrade chromium
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(BROWSER_INSTALL); \
	  else echo "install Chromium first: sudo $(BROWSER_INSTALL)"; exit 1; fi; }

# --dist loadgroup: the test modules marked xdist_group (expensive module-scoped fixtures: cycle
# tables, surrogates, fitted examples) run on one worker each, so each fixture is built once per
# session; every other test is balanced over both workers as with the default --dist load.
test: $(STAMP) browser
	@$(BYTECODE)
	$(BIN)/python -m pytest -m "not e2e" -n 2 --dist loadgroup

# The end-to-end harnesses (docs/resilience.md): the malformed corpus through Snakemake, SIGKILL and
# rerun, two clean runs compared. Each builds and runs a reduced project; together they take
# longer than CI's time budget allows, so they run here and not in make test.
test-e2e: $(STAMP)
	@$(BYTECODE)
	$(BIN)/python -m pytest -m e2e -p no:xdist

test-fast: $(STAMP)
	@$(BYTECODE)
	$(BIN)/python -m pytest

# `snakemake --lint` asks for a conda environment or container per rule: every rule runs in the
# project's own environment instead (README, "snakemake --lint"). Any other lint fails.
lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks workflow/scripts
	@out=$$($(BIN)/snakemake --lint 2>&1 || true); \
	other=$$(printf '%s\n' "$$out" | grep -E '^ +\* ' | grep -v 'Specify a conda environment or container for each rule' || true); \
	if [ -n "$$other" ]; then printf '%s\n' "$$out"; echo "snakemake --lint: unexplained warnings above"; exit 1; fi; \
	echo "snakemake --lint: only the documented conda/container lint remains"

# Regenerate the shipped example logs (raw_data/ is otherwise never written).
examples: $(STAMP)
	$(BIN)/fwav-ident synth --out raw_data --realdata tests/data/realdata

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

# Coverage-guided fuzzing of every reader (atheris), FUZZ_SECONDS per target (tests/fuzz/fuzz.py);
# fails on a contract violation not yet pinned as a regression test. FUZZ_TOTAL=<s> bounds the
# whole run instead (CI: FUZZ_TOTAL=50, every target included, start-up counted).
FUZZ_SECONDS ?= 60
fuzz: $(STAMP)
	@$(BIN)/python -c 'import atheris' 2>/dev/null || $(BIN)/python -m pip install --quiet 'atheris>=2.3'
	MPLBACKEND=Agg $(BIN)/python tests/fuzz/fuzz.py --seconds $(FUZZ_SECONDS)

# The trade space through a real single-node Slurm beside the local run (root: installs slurm-wlm).
slurm: $(STAMP)
	bash .ci/slurm/run.sh

clean:
	rm -rf results reports/validation .snakemake logs benchmarks/results tests/artifacts/fuzz docs/_build
