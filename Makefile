# Two commands on a fresh machine: `make run` (the main job) and `make test` (the tests).
# Both create or refresh .venv with pip from pyproject.toml first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run run-point test test-extensive venv clean

# constraints.txt: the exact versions CI tested (pyproject.toml keeps open ranges for users);
# refresh it with `$(BIN)/python tools/freeze_constraints.py` after an upgrade that passed.
$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

# The main job: the default workflow config (Figs. 28 and 12 bifurcation diagrams, a chaos map).
run: workflow-run

# One point: the paper's Fig. 9 parameters, exponents and figures.
run-point: $(STAMP)
	mkdir -p results/fig09
	$(BIN)/stickslip point --exponents 4 --json --history --plot results/fig09 > results/fig09/point.json
	@echo "results in results/fig09/ (point.json and the figures)"

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-extensive: $(STAMP)
	STICKSLIP_EXTENSIVE=1 $(BIN)/python -m pytest -q

-include workflow/make.mk

clean:
	rm -rf $(VENV) results logs .snakemake
