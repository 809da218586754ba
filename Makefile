# `make demo` and `make test` set up .venv themselves (created when missing or older than
# pyproject.toml), so they are the only two commands a new user needs.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-all lint figures bench pta clean-venv

# The only requirements `pip check` may report: the two pins of the --no-deps packages below.
KNOWN_PIP_CHECK := ^(psrsigsim 1\.0\.1 has requirement numpy<=1\.17\.3|pdat 0\.2\.2 has requirement fitsio==0\.9\.12),

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev,sweep,dask,waterfall,ne]'
	# psrsigsim 1.0.1 pins numpy<=1.17.3 and its dependency pdat pins fitsio==0.9.12 (which does not
	# build against numpy 2); both run fine on numpy 2, so they go in without their pins. Their real
	# runtime needs are the `waterfall` extra.
	$(BIN)/python -m pip install --quiet --no-deps psrsigsim==1.0.1 pdat==0.2.2
	# every other requirement of every installed package holds
	$(BIN)/python -m pip check > $(VENV)/pip-check.txt || true
	! grep -Ev '$(KNOWN_PIP_CHECK)' $(VENV)/pip-check.txt
	touch $(STAMP)

# The main job on a small built-in default: the physics figures, then the smoke experiment (the whole
# curriculum on a 100-channel analytic data set with the tiny model) and its evaluation.
# Everything goes under outputs/ (outputs/smoke is replaced on every run).
SMOKE_DIR := outputs/smoke
demo: $(STAMP)
	$(BIN)/axionml figure peak
	$(BIN)/axionml figure sensitivity
	rm -rf $(SMOKE_DIR)
	$(BIN)/axionml train experiment=smoke hydra.run.dir=$(SMOKE_DIR)
	$(BIN)/axionml evaluate experiment=smoke ckpt=$(SMOKE_DIR)/checkpoints/final.ckpt
	@echo "figures: outputs/figures  checkpoints: $(SMOKE_DIR)/checkpoints  evaluation: outputs/evaluate"
	@echo "TensorBoard: $(BIN)/tensorboard --logdir $(SMOKE_DIR)/tensorboard"

# Fast suite (no `slow` tests); CI runs this.  TEST_WORKERS pytest-xdist processes, by test file
# (module fixtures built once); TEST_WORKERS=0 runs it in this process.
TEST_WORKERS ?= 2
test: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" -q -n $(TEST_WORKERS) --dist loadfile

# ruff (pycodestyle, pyflakes, import order, bugbear, pyupgrade; pyproject.toml [tool.ruff]); CI runs it first.
lint: $(STAMP)
	$(BIN)/ruff check .

# Everything, slow tests included.
test-all: $(STAMP)
	$(BIN)/python -m pytest -q

# Every paper figure as PNG under outputs/figures.
figures: $(STAMP)
	$(BIN)/axionml figure peak
	$(BIN)/axionml figure sensitivity
	$(BIN)/axionml figure waterfall
	$(BIN)/axionml figure snr

# One table (curves/s per simulator level on 1 / 2 local workers and a 2-worker Dask cluster; training
# samples/s, 1 process vs 2-process DDP; the scaling ratios; the machine), printed and written into
# benchmarks/README.md.  Each script is bounded (3 min); run a single benchmarks/bench_*.py for its details.
bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

# The PTA extras: enterprise (the yardstick of axionml.realdata.enterprise_check, and NANOGrav's 9-year
# par/tim files) and mwprop (NE2001 distances). enterprise's scikit-sparse compiles against SuiteSparse,
# which this target does not install (it needs root): on Debian/Ubuntu run first
#   apt-get update && apt-get install -y libsuitesparse-dev
pta: $(STAMP)
	@test -e /usr/include/suitesparse/cholmod.h || { echo "make pta: SuiteSparse headers not found; run (as root) 'apt-get install -y libsuitesparse-dev' first" >&2; exit 2; }
	$(BIN)/python -m pip install --quiet -e '.[pta,ne]'
	$(BIN)/python -c "import enterprise, sksparse, mwprop; print('enterprise', enterprise.__version__, 'ready')"

clean-venv:
	rm -rf $(VENV)
