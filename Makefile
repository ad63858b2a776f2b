# `make run` and `make test` work on a fresh machine with nothing but python3:
# they create .venv, install swg with its dependencies, then run.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.swg-installed
OUT    ?= out/paper

.PHONY: run test bench clean

$(STAMP): pyproject.toml
	@$(PYTHON) -m venv $(VENV) 2>/dev/null || { \
	  echo "python3 -m venv failed: installing Debian's python3-venv"; \
	  (apt-get update -qq && apt-get install -y -qq python3-venv) >/dev/null && $(PYTHON) -m venv $(VENV); }
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@$(BIN)/python -c "import gmsh" 2>/dev/null || { \
	  echo "gmsh needs X/GL libraries: installing them from Debian"; \
	  (apt-get update -qq && apt-get install -y -qq libglu1-mesa libxcursor1 libxft2 libxinerama1 libxrender1) >/dev/null; \
	  $(BIN)/python -c "import gmsh"; }
	@touch $@

## the main job: the paper comparison (today: synthesis, planar meshing analysis, quick mesh)
run: $(STAMP)
	$(BIN)/swg synth cases/paper.toml --out $(OUT)
	$(BIN)/swg mesh cases/paper.toml --preset quick --out $(OUT)
	@echo "results in $(OUT)/ (synthesis.json, plots, profiles CSV/DXF, <design>/mesh.*)"

## the test suite (what CI runs)
test: $(STAMP)
	$(BIN)/python -m pytest

## benchmarks: timings quoted in docs/
bench: $(STAMP)
	$(BIN)/python benchmarks/bench_synth.py

clean:
	rm -rf $(VENV) out build *.egg-info .pytest_cache .hypothesis
