# Two commands on a fresh machine: `make run` (the main job) and `make test` (the tests).
# Both create or refresh .venv with pip from pyproject.toml first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test test-extensive bench venv clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

run: $(STAMP)
	$(BIN)/stickslip run-default 2>/dev/null || $(MAKE) --no-print-directory run-point

run-point: $(STAMP)
	mkdir -p results/fig09
	$(BIN)/stickslip point --exponents 4 --json --history --plot results/fig09 > results/fig09/point.json
	@echo "results in results/fig09/ (point.json and the figures)"

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-extensive: $(STAMP)
	STICKSLIP_EXTENSIVE=1 $(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) results logs .snakemake
