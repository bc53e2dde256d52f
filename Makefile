# haptic-codegen: the commands of the README. Everything runs in .venv/ of this folder.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: install native codegen check-generated test test-fast lint bench demo figures clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,pinocchio]'
	touch $@

install: $(VENV)/.installed native  ## create .venv, install the project editable, build the C

native: $(VENV)/.installed  ## compile generated/c into generated/build
	$(PY) -m generated.native.build

codegen: $(VENV)/.installed  ## regenerate generated/ from the symbolic models, then compile
	$(PY) -m modeling.codegen

check-generated: $(VENV)/.installed  ## fail if the committed generated sources are stale
	$(PY) -m modeling.codegen.check

test: install  ## the test suite
	$(PY) -m pytest -q

lint: $(VENV)/.installed  ## ruff and mypy
	$(VENV)/bin/ruff check modeling generated runtime tests bench
	$(VENV)/bin/mypy modeling generated runtime

bench: install  ## benchmarks (not tests): timings and ratios measured in one run
	$(PY) -m bench

demo: install  ## the main job: models, code generation check and a benchmark summary
	$(PY) -m runtime.cli demo

clean:
	rm -rf generated/build .pytest_cache .mypy_cache .ruff_cache
