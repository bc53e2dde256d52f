# haptic-codegen: the commands of the README. Everything runs in .venv/ of this folder.
#
# Builds are incremental: `make install` compiles each generated C file once (the CPython
# extensions, in place); afterwards `make demo` or `make test` compile nothing, and
# `make codegen` recompiles only the systems whose C changed.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
CONSTRAINTS := requirements/constraints.txt
export PYTHONDONTWRITEBYTECODE := 1

# The static library of the generated C, for C projects (`make lib`).
CC ?= cc
C_STRICT := -std=c99 -pedantic -Wall -Wextra -Werror
C_OPTIMISE := -O2
C_BUILD := build/c
KERNELS := $(sort $(wildcard generated/c/*.c))
HEADERS := $(sort $(wildcard generated/c/*.h))
OBJECTS := $(patsubst generated/c/%.c,$(C_BUILD)/obj/%.o,$(KERNELS))
LIBRARY := $(C_BUILD)/libhaptic_codegen.a

.PHONY: install codegen check-generated test test-fast test-kernels lint typecheck-tree docs bench \
	demo lib embedded lock clean

$(VENV)/.installed: pyproject.toml setup.py $(CONSTRAINTS)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -c $(CONSTRAINTS) pip setuptools numpy
	$(PY) -m pip install --quiet --no-build-isolation -c $(CONSTRAINTS) -e '.[dev,docs,pinocchio,robots]'
	touch $@

install: $(VENV)/.installed  ## create .venv, install the project editable with its compiled extensions
	@$(PY) setup.py --quiet build_ext --inplace

codegen: $(VENV)/.installed  ## regenerate generated/ from the symbolic models, rebuild what changed
	$(PY) -m haptic_codegen.modeling.codegen

check-generated: $(VENV)/.installed  ## fail if the committed generated sources are stale
	$(PY) -m haptic_codegen.modeling.codegen.check

test: install  ## the test suite, on every core (pytest-xdist; each test file on one worker)
	$(PY) -m pytest -q -n auto --dist loadfile

test-fast: install  ## the fast tier: consistency checks, error paths, the CLI surface (no `slow`, `timing`)
	$(PY) -m pytest -q -n auto --dist loadfile -m "not slow and not timing"

# The tests against data stored on one machine, again under two OpenBLAS kernels other than
# this CPU's own (the variable is read when OpenBLAS loads: set per command, never globally).
OWN_KERNELS = import numpy; from threadpoolctl import threadpool_info; \
	print(*{i["architecture"] for i in threadpool_info() if i["user_api"] == "blas"})
test-kernels: install  ## the stored-reference tests under two OpenBLAS kernels besides this CPU's
	@own=$$($(PY) -c '$(OWN_KERNELS)') && test -n "$$own" && \
	others=$$(for k in Haswell SkylakeX Prescott; do case " $$own " in *" $$k "*) ;; *) echo $$k;; esac; done | head -n 2 | tr '\n' ' ') && \
	echo "this CPU's OpenBLAS kernel: $$own; again under: $$others" && \
	for kernel in $$others; do \
	  OPENBLAS_CORETYPE=$$kernel $(PY) -m pytest -q -p no:xdist tests/test_team_regression.py || exit 1; \
	done

# mypy sees the folders under their import names through a link tree (docs/architecture.md):
# build/typecheck/haptic_codegen/{modeling,generated,runtime} and build/typecheck/bench.
TYPECHECK := build/typecheck

typecheck-tree:  ## the link tree mypy checks through (pyproject.toml [tool.mypy])
	@mkdir -p $(TYPECHECK)/haptic_codegen
	@for folder in modeling generated runtime; do \
	    ln -sfn ../../../$$folder $(TYPECHECK)/haptic_codegen/$$folder; done
	@ln -sfn ../../bench $(TYPECHECK)/bench

lint: $(VENV)/.installed typecheck-tree  ## ruff and mypy
	$(VENV)/bin/ruff check setup.py modeling generated runtime tests bench docs
	$(VENV)/bin/mypy

# The API reference from the docstrings (Sphinx: autodoc, autosummary, napoleon; docs/api/),
# warnings as errors, then the check of every local link and anchor of the Markdown (no
# network). The autosummary stubs are written afresh each time (a moved module leaves none).
docs: install  ## API reference into build/docs/html (warnings are errors), check local links
	rm -rf docs/api/_autosummary
	$(VENV)/bin/sphinx-build -b html -q -W --keep-going -d build/docs/doctrees docs/api build/docs/html
	$(PY) docs/check_links.py README.md CHANGELOG.md docs
	@echo "API reference: build/docs/html/index.html"

bench: install $(C_BUILD)/c_loop  ## benchmarks (not tests): timings and ratios measured in one run
	$(PY) -m bench

demo: install  ## the main job: both papers' experiments, short, with figures and summaries
	$(PY) -m haptic_codegen.runtime.cli demo

lock:  ## rewrite requirements/constraints.txt from pyproject.toml (pip-tools)
	$(PY) -m pip install --quiet pip-tools
	$(VENV)/bin/pip-compile --quiet --allow-unsafe --strip-extras --no-emit-index-url --no-emit-find-links --extra dev --extra docs --extra pinocchio --extra robots \
	    --output-file $(CONSTRAINTS) pyproject.toml

# --- the generated C as a static library, and the programs that link it --------------------
$(C_BUILD)/obj/%.o: generated/c/%.c $(HEADERS)
	@mkdir -p $(dir $@)
	$(CC) $(C_STRICT) $(C_OPTIMISE) -Igenerated/c -c $< -o $@

$(LIBRARY): $(OBJECTS)
	rm -f $@
	ar rcs $@ $^

lib: $(LIBRARY)  ## build/c/libhaptic_codegen.a: link with -Igenerated/c build/c/libhaptic_codegen.a -lm

$(C_BUILD)/pantograph_tick_demo: runtime/embedded/pantograph_tick_demo.c $(LIBRARY)
	$(CC) $(C_STRICT) $(C_OPTIMISE) -Igenerated/c $< $(LIBRARY) -lm -o $@

$(C_BUILD)/c_loop: bench/c_loop.c $(LIBRARY)
	$(CC) $(C_STRICT) $(C_OPTIMISE) -Igenerated/c $< $(LIBRARY) -lm -o $@

embedded: $(C_BUILD)/pantograph_tick_demo  ## the fused tick in a C program without Python
	$(C_BUILD)/pantograph_tick_demo

clean:
	rm -rf build docs/api/_autosummary generated/native/*.so .pytest_cache .mypy_cache .ruff_cache
