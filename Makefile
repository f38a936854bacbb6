# phevsim — make run | make test | make bench
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test bench clean venv

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

## make run: set up, then run the thesis vehicle on UDDS and write a plot
run: $(STAMP)
	$(BIN)/phevsim run --vehicle thesis --cycle udds --out results/udds_thesis.csv --plot results/udds_thesis.png --force

## make test: set up, then run the whole test suite
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 tests

## make bench: benchmarks (not part of make test)
bench: $(STAMP)
	$(BIN)/python bench/run_bench.py

clean:
	rm -rf $(VENV) results .pytest_cache
