# whipple-rig: two commands do everything on a fresh machine.
#   make demo   set up .venv and run the main job on the built-in benchmark bicycle
#   make test   set up .venv and run the full test suite (what CI runs)
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
OUT    ?= demo-out
export MUJOCO_GL ?= egl
# Worker processes fill the cores; nested BLAS threads only slow small matrices down.
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: demo test test-fast test-oldest test-newest lint bench engines-report setup system-deps viewer models clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

# Pinned versions (constraints.txt) for the demo and CI; pyproject.toml keeps ranges.
$(VENV)/.installed: $(BIN)/python pyproject.toml constraints.txt
	$(BIN)/pip install -q -c constraints.txt -e '.[test,cluster,fast,engines,live,viewer]'
	touch $@

setup: system-deps $(VENV)/.installed

# The Foxglove Studio web app for the real-viewer test (npm, pinned by package-lock.json)
# into tools/foxglove-viewer/node_modules (git-ignored); skipped when present.
VIEWER_BUNDLE = tools/foxglove-viewer/node_modules/@foxglove/studio-base/assets/index.js
$(VIEWER_BUNDLE): tools/foxglove-viewer/package.json tools/foxglove-viewer/package-lock.json
	@command -v npm >/dev/null || { echo "viewer: no npm; the real-viewer test will skip" >&2; exit 0; }; \
	cd tools/foxglove-viewer && npm ci --no-audit --no-fund --loglevel=error && touch ../../$@

viewer: $(VIEWER_BUNDLE)

# Debian packages for offscreen rendering (Mesa EGL); skipped when present or not root.
system-deps:
	@bash tools/system-deps.sh

demo: setup
	mkdir -p $(OUT)
	$(BIN)/whipple stability --bike benchmark
	$(BIN)/whipple stability --bike benchmark --json > $(OUT)/stability.json
	$(BIN)/whipple eig --bike benchmark --speeds 0,1,2,3,4,5,6,7,8,9,10
	$(BIN)/whipple plot eig --bike benchmark --out $(OUT)/eigenvalues.png
	$(BIN)/whipple compare --bike benchmark --speeds 3,4,5,6,7 --profile accurate --out $(OUT)/compare
	$(BIN)/whipple compare --bike benchmark --speeds 4,5,6 --profile accurate --reference exact --out $(OUT)/nonlinear
	$(BIN)/whipple render --bike benchmark --speeds 0,1,2,4,5,6,7,10 --out $(OUT)/render
	@echo "demo outputs in $(OUT)/ (reports: $(OUT)/compare/report.md, $(OUT)/nonlinear/report.md)"

test: setup viewer
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -m "" -q

test-fast: $(VENV)/.installed
	$(BIN)/python -m pytest -q

# The two ends of the dependency ranges of pyproject.toml, each in its own venv: the
# floors (constraints-oldest.txt) and the newest releases (no pins). Each runs the fast set.
test-oldest:
	$(PYTHON) -m venv .venv-oldest
	.venv-oldest/bin/pip install -q -c constraints-oldest.txt -e '.[test]'
	.venv-oldest/bin/python -m pytest -q

test-newest:
	$(PYTHON) -m venv .venv-newest
	.venv-newest/bin/pip install -q --upgrade --upgrade-strategy eager -e '.[test]'
	.venv-newest/bin/python -m pytest -q

bench: setup
	$(BIN)/pip install -q -c constraints.txt -e '.[bench]'
	$(BIN)/python benchmarks/bench_linear.py
	$(BIN)/python benchmarks/bench_design.py
	$(BIN)/python benchmarks/bench_sim.py
	$(BIN)/python benchmarks/bench_engines.py
	$(BIN)/python benchmarks/bench_nonlinear.py
	$(BIN)/python benchmarks/bench_nonlinear_report.py
	$(BIN)/python benchmarks/bench_uncertainty.py
	OPENBLAS_NUM_THREADS=1 $(BIN)/python benchmarks/bench_sweep.py

# docs/engines/: the engines' leaderboard, full and the CI subset, every installed engine
engines-report: setup
	$(BIN)/whipple engines compare --bike benchmark --out docs/engines
	$(BIN)/whipple engines compare --bike benchmark --out docs/engines --fast

clean:
	rm -rf $(VENV) .venv-oldest .venv-newest $(OUT) .pytest_cache .ruff_cache *.egg-info
