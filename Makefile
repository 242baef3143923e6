# Two commands on a fresh machine: `make train` (quickstart on the built-in simulator) and `make test`.
PYTHON ?= python3
VENV ?= .venv
TORCH ?= torch==2.13.0
PIP := $(VENV)/bin/pip
BIN := $(VENV)/bin

# Where the apps write (conf/paths/default.yaml): $MULVPRL_ROOT/outputs, else ./outputs.
OUTPUTS ?= $(or $(MULVPRL_ROOT),.)/outputs

.PHONY: install train paper test test-slow lint format bench clean clean-outputs clean-checkpoints

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)

# Keep a torch the environment already has (e.g. a CUDA build); otherwise install $(TORCH), a CPU build here.
$(VENV)/.installed: $(BIN)/activate pyproject.toml
	@$(BIN)/python -c "import torch" 2>/dev/null || $(PIP) install -q "$(TORCH)"
	$(PIP) install -q -e ".[dev,cluster,export,viz,search]"
	@touch $@

install: $(VENV)/.installed

train: install
	$(BIN)/mulvprl-train $(ARGS)

# The paper's comparison (docs/RESULTS.md): 15 systems x 3 seeds + the Table 6 runs, resumable.
paper: install
	$(BIN)/mulvprl-paper $(ARGS)

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: install
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

test: lint
	$(BIN)/pytest -m "not slow" -q

test-slow: install
	$(BIN)/pytest -m slow -q

bench: install
	$(BIN)/python -m bench

clean:
	rm -rf $(VENV) outputs .pytest_cache .ruff_cache

# Disk space (README, "Develop"): the simulator's datasets and the frame caches, which the next
# run that needs them records or builds again; runs, evaluations and flights stay.
clean-outputs:
	rm -rf $(OUTPUTS)/datasets $(OUTPUTS)/cache

# Every checkpoint of the runs but each stage's best.ckpt and last.ckpt (an older mulvprl's
# best-NNN.ckpt, SLURM's hpc_ckpt_*.ckpt), listed as they go.
clean-checkpoints:
	test ! -d $(OUTPUTS)/runs || \
	find $(OUTPUTS)/runs -name '*.ckpt' ! -name best.ckpt ! -name last.ckpt -print -delete
