# uavswarm -- the two commands of the README, and the rest.
#   make mission   set up .venv and run the paper mission (results and plots in out/)
#   make test      set up .venv and run the default test suite (< 5 min on 2 cores)
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: mission test test-slow test-all lint bench bench-quick figures compare clean

$(STAMP): pyproject.toml
	$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11) and "uavswarm needs Python >= 3.11")'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

mission: $(STAMP)
	$(BIN)/uavswarm run --preset paper-mission --out out

test: $(STAMP)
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

clean:
	rm -rf out bench-results .pytest_cache .ruff_cache
