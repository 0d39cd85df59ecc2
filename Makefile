# The README's two commands: `make reproduce` (the main job) and `make test`.
# `reproduce` installs only what the main job needs; `test` adds the test extras. Both then
# compile the simulator's kernels, the algorithms' compiled twin and the statistics' compiled
# rules into numba's cache (`embevo.sim.warm`, `embevo.experiment.compiled_core`,
# `embevo.analysis.resampled_rules`), once per install.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
MAIN_STAMP := $(VENV)/.installed-main
TEST_STAMP := $(VENV)/.installed-test

.PHONY: test reproduce lint venv clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(MAIN_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	$(BIN)/python -m embevo.sim.warm
	$(BIN)/python -m embevo.experiment.compiled_core
	$(BIN)/python -m embevo.analysis.resampled_rules
	touch $(MAIN_STAMP)

$(TEST_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	$(BIN)/python -m embevo.sim.warm
	$(BIN)/python -m embevo.experiment.compiled_core
	$(BIN)/python -m embevo.analysis.resampled_rules
	touch $(MAIN_STAMP) $(TEST_STAMP)

venv: $(TEST_STAMP)

lint: $(TEST_STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests

# Two pytest workers, one test file each at a time (a file's fixtures, such as the Thymio
# simulator, stay in one worker): the suite spends a third of its time waiting on subprocesses.
test: $(TEST_STAMP) lint
	$(BIN)/python -m pytest -q -n 2 --dist loadfile

reproduce: $(MAIN_STAMP)
	$(BIN)/embevo reproduce

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
