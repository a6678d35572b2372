# Quick start: `make demo` and `make test`. Both create .venv on first use.
PYTHON ?= python3
VENV ?= .venv
TORCH_SPEC ?= torch==2.13.0
BIN := $(VENV)/bin
# The stamp is keyed on pyproject.toml's content, so a changed dependency list rebuilds.
STAMP := $(VENV)/.stamp-$(shell cat pyproject.toml Makefile | cksum | cut -d' ' -f1)

.PHONY: setup demo test lint typecheck bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# torch first: a bare torch requirement would otherwise pull a multi-GB CUDA build.
	$(BIN)/python -m pip install --quiet "$(TORCH_SPEC)"
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	# numba compiles the simulator's kernels (and the policy head's) once into its on-disk
	# cache, here at install time, so that no solve spends its time limit compiling.
	$(BIN)/python -c "import rl; rl.warm_up()"
	$(BIN)/python -c "from rl.agents.head_kernel import warm_up; warm_up()"
	$(BIN)/planner bound instances/tiny.json --time-limit 1 > /dev/null
	@rm -f $(VENV)/.stamp-*
	@touch $@

demo: setup
	@mkdir -p out
	$(BIN)/planner solve instances/paper-m.json -m hybrid --time-limit 15 -o out/paper-m.solution.json --plot out/paper-m.png
	@echo "wrote out/paper-m.solution.json and out/paper-m.png"

lint: setup
	$(BIN)/ruff format --check planner rl tests benchmarks tools
	$(BIN)/ruff check planner rl tests benchmarks tools
	$(BIN)/lint-imports

typecheck: setup
	$(BIN)/mypy

test: lint typecheck
	$(BIN)/python -m pytest -q -n 2

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache
