# phevsim — make run | make test | make bench
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test bench fuzz clean venv

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

## make run: set up, then run the default vehicle (pttr) on UDDS and write a plot
run: $(STAMP)
	$(BIN)/phevsim run --vehicle pttr --cycle udds --out results/udds_pttr.csv --plot results/udds_pttr.png --force

## make test: set up, then run the whole test suite
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 tests

## make fuzz: the long fuzz campaign (not part of make test): 10 000 generated cases (5 000 in each of
## two shards, one per core) through tests/test_fuzz.py's checks; time budget 20 minutes (about 10 on an
## idle 2-core machine), past which it stops and fails
FUZZ_CASES ?= 5000
fuzz: $(STAMP)
	PHEVSIM_FUZZ_EXAMPLES=$(FUZZ_CASES) timeout 1200 $(BIN)/python -m pytest -n 2 -p no:cacheprovider \
	  --hypothesis-show-statistics tests/test_fuzz.py::test_fuzz_shard_a tests/test_fuzz.py::test_fuzz_shard_b

## make bench: benchmarks (not part of make test)
bench: $(STAMP)
	$(BIN)/python bench/run_bench.py

clean:
	rm -rf $(VENV) results .pytest_cache
