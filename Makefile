# otmorph's two commands:
#   make run    set everything up, then run the workflow on the embedded synthetic dataset
#   make test   set everything up, then lint and test
SHELL := /bin/bash
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.otmorph-installed
CORES ?= 2

.PHONY: run test setup system-libraries browser lint goldens benchmark correspondence registration clean

run: setup
	$(BIN)/snakemake --cores $(CORES)

# The viewer pages' tests need a browser: required here, so that none of them is skipped.
test: setup browser lint
	OTMORPH_BROWSER_TESTS=required $(BIN)/python -m pytest

setup: system-libraries $(STAMP)

system-libraries:
	@bash tools/ensure_system_libraries.sh

# Debian's Chromium, which the viewer tests and the viewer benchmark drive headless.
browser:
	@bash tools/ensure_system_libraries.sh chromium

# Re-installs only when the lock or the project metadata change.
$(STAMP): requirements.lock pyproject.toml tools/create_venv.sh
	bash tools/create_venv.sh $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check pip==25.3 setuptools==80.9.0
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps -r requirements.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	touch $(STAMP)

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/snakefmt --check Snakefile workflow
	$(BIN)/snakemake --lint
	$(BIN)/snakemake --dry-run --quiet

# Regenerate the golden checksums of every stage artifact on purpose (review the diff).
goldens: setup
	$(BIN)/python -m tests.goldens --update

benchmark: setup
	$(BIN)/python benchmarks/run.py

# Leave-one-out correspondence suite: segment-wise against one global OT, holding, true organs.
correspondence: setup
	$(BIN)/python benchmarks/correspondence.py

# Registration suite: plant pairs under random rigid motions, right / wrong / stopped.
registration: setup
	$(BIN)/python benchmarks/registration.py

clean:
	rm -rf results resources .snakemake
