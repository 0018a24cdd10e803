# Quick start: `make demo` and `make test`. Each target does its own set-up
# (virtual environment in .venv, editable install) on a machine with python3 and make.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: demo test test-fast lint format bench clean

# The designs work on small matrices: a threaded BLAS only oversubscribes the two
# cores of CI (measured 5-10x slower notebooks under load). Pinned for the runs below.
THREADS := OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(VENV)/.installed $@

demo: $(VENV)/.installed
	$(BIN)/hlddc demo dc-motor

test: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(THREADS) $(BIN)/python -m pytest

# the same without the tests marked slow (notebooks, command-line runs, end-to-end
# refinements of the large examples): for the edit-test loop; CI runs `make test`
test-fast: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(THREADS) $(BIN)/python -m pytest -m "not slow"

lint: $(VENV)/.installed-test
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

bench: $(VENV)/.installed
	@# a failed claim exits 1 and is reported by make ("ignored"); the others still run
	-$(THREADS) $(BIN)/python benchmarks/paper.py
	-$(THREADS) $(BIN)/python benchmarks/sampling_sweep.py
	-$(THREADS) $(BIN)/python benchmarks/quantization.py
	-$(THREADS) $(BIN)/python benchmarks/defaults.py
	-$(THREADS) $(BIN)/python benchmarks/measured_data.py --workers 2
	-$(THREADS) $(BIN)/python benchmarks/tracking.py --workers 2
	-$(THREADS) $(BIN)/python benchmarks/tracking_accuracy.py
	-$(THREADS) $(BIN)/python benchmarks/scale.py
	-$(THREADS) $(BIN)/python benchmarks/mimo.py --check-paper
	-$(THREADS) $(BIN)/python benchmarks/mimo_directions.py
	-$(THREADS) $(BIN)/python benchmarks/experiment.py
	-$(THREADS) $(BIN)/python benchmarks/margins.py
	-$(THREADS) $(BIN)/python benchmarks/certificates.py
	-$(THREADS) $(BIN)/python benchmarks/refine_sharing.py
	-$(THREADS) $(BIN)/python benchmarks/robust.py
	-$(THREADS) $(BIN)/python benchmarks/import_time.py
	-$(THREADS) $(BIN)/python benchmarks/speed.py
	-$(THREADS) $(BIN)/python benchmarks/nonlinear_reuse.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache *.egg-info
