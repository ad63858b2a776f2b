# `make run` and `make test` work on a fresh machine with nothing but python3:
# they create .venv, install swg with its dependencies, then run.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.swg-installed
OUT    ?= out/paper

.PHONY: run test regression study bench clean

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
	@$(BIN)/python -m postprocess.offscreen >/dev/null 2>&1 || { \
	  echo "off-screen rendering needs EGL and Mesa's software OpenGL: installing them from Debian"; \
	  (apt-get update -qq && apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri) >/dev/null; \
	  $(BIN)/python -m postprocess.offscreen || echo "sector renders will be left out of the report"; }
	@touch $@

## the main job: the paper comparison, both designs, quick preset (PRESET=paper for the paper's mesh, PRESET=fine for its band-refined variant)
PRESET ?= quick
# both designs at once at the quick preset (about 3 GB each); one at a time at the paper preset (6.2 GB each)
JOBS   ?= $(if $(filter quick,$(PRESET)),2,1)
run: $(STAMP)
	$(BIN)/swg run cases/paper.toml --preset $(PRESET) --jobs $(JOBS) --out $(OUT)
	@echo "report: $(OUT)/report.html (per design: $(OUT)/<design>/result.vtu, contact.csv, summary.json)"

## the paper's design study on a local Dask cluster (resumes where it stopped; hours on 2 cores)
study: $(STAMP)
	$(BIN)/swg study cases/paper_study.toml --out out/study
	@echo "study: out/study/study.html (study.csv, study.json; each variant in out/study/variants/)"

## the test suite (what CI runs)
test: $(STAMP)
	$(BIN)/python -m pytest

## regression cases of the paper's comparison at the quick preset (about 11 min; CI runs it after make test)
regression: $(STAMP)
	$(BIN)/python -m pytest -m regression

## benchmarks: timings quoted in docs/
bench: $(STAMP)
	$(BIN)/python benchmarks/bench_synth.py

clean:
	rm -rf $(VENV) out build *.egg-info .pytest_cache .hypothesis
