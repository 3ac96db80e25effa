# uavswarm -- the two commands of the README, and the rest.
#   make mission   set up .venv and run the paper mission (results and plots in out/)
#   make test      set up .venv, check the layer contract and the types, run the default tests
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: mission test test-slow test-all lint bench bench-quick bench-extra figures compare clean

$(STAMP): pyproject.toml
	$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11) and "uavswarm needs Python >= 3.11")'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

mission: $(STAMP)
	$(BIN)/uavswarm run --preset paper-mission --out out

test: $(STAMP)
	$(BIN)/lint-imports
	$(BIN)/python -m mypy
	$(BIN)/python -m pytest -q

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m "slow or not slow"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

bench: $(STAMP)
	$(BIN)/python -m benchmarks.run_all --out bench-results

bench-quick: $(STAMP)
	$(BIN)/python -m benchmarks.run_all --quick --out bench-results

# The optional peers of the benchmarks: VMAS (Monte-Carlo and RL benchmarks; torch 2.13.0 first, CPU build, then vmas, so vmas's
# own `torch` requirement is already met and pip never fetches a CUDA build), and jax + jax-md
# (the `jaxmd` extra; jax-md itself without its dependencies).  `make bench` runs each peer that
# imports and says which are absent.
# Where no CPU wheel of torch 2.13.0 is on the pip path, pass its index:
#   make bench-extra TORCH_INDEX="--index-url https://download.pytorch.org/whl/cpu"
TORCH_INDEX ?=
bench-extra: $(STAMP)
	$(BIN)/python -m pip install --quiet "torch==2.13.0" $(TORCH_INDEX)
	$(BIN)/python -c 'import sys, torch; sys.exit(torch.version.cuda and "torch is a CUDA build: reinstall it with TORCH_INDEX=... (see the Makefile)")'
	$(BIN)/python -m pip install --quiet -e ".[bench,jaxmd]"
	$(BIN)/python -m pip install --quiet --no-deps "jax-md==0.2.29"

clean:
	rm -rf out bench-results .pytest_cache .ruff_cache
