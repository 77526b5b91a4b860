# rtw — every task of the project. `make help` lists them.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
PROFILE ?= quick
OUT ?= runs
WORKERS ?= 2
SWEEP_FLAGS ?=
STAMP := $(VENV)/.installed
# torch goes in first, pinned. TORCH_INDEX is the wheel index it comes from when reachable: PyTorch's
# CPU builds by default (plain PyPI gives Linux a multi-GB CUDA build). Unreachable (offline, a local
# mirror), torch comes from pip's configured indexes. Another build: TORCH_INDEX=.../whl/cu128, or
# TORCH_INDEX= for PyPI's default; another version: TORCH_SPEC=torch==X (then rm -rf .venv, make setup).
# A CUDA build on a machine without a GPU is named after the install, with the TORCH_INDEX fix.
TORCH_SPEC ?= torch==2.13.0
TORCH_CPU_INDEX := https://download.pytorch.org/whl/cpu
TORCH_INDEX ?= $(TORCH_CPU_INDEX)
# JupyterLab refuses to run as root (every container) without --allow-root; LAB_FLAGS adds others
ALLOW_ROOT = $(if $(filter 0,$(shell id -u)),--allow-root)
LAB_FLAGS ?=
export MPLBACKEND := Agg
export OMP_NUM_THREADS ?= 1

.PHONY: help setup demo test lint format figures notebooks notebooks-check lab reproduce sweep status collect park benchmarks clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-16s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	@if [ -n "$(TORCH_INDEX)" ] && $(BIN)/python -c "import sys, urllib.request as u; u.urlopen(sys.argv[1].rstrip('/') + '/torch/', timeout=10)" "$(TORCH_INDEX)" 2>/dev/null; then \
	  echo "torch: $(TORCH_SPEC) from $(TORCH_INDEX)"; \
	  $(BIN)/python -m pip install -q --timeout 30 --index-url "$(TORCH_INDEX)" "$(TORCH_SPEC)" \
	    || { echo "torch: not on $(TORCH_INDEX); from pip's configured indexes"; $(BIN)/python -m pip install -q "$(TORCH_SPEC)"; }; \
	else \
	  echo "torch: $(if $(TORCH_INDEX),$(TORCH_INDEX) not reachable; )$(TORCH_SPEC) from pip's configured indexes"; \
	  $(BIN)/python -m pip install -q "$(TORCH_SPEC)"; \
	fi
	@$(BIN)/python -W ignore -c "import torch; cuda = torch.version.cuda; print('torch', torch.__version__, '| CUDA', cuda or 'none (CPU build)'); \
	  cuda and not torch.cuda.is_available() and print('torch: a CUDA', cuda, 'build on a machine without a GPU (several GB of nvidia-* packages it cannot use); for the CPU build: rm -rf $(VENV) && make setup TORCH_INDEX=$(TORCH_CPU_INDEX), or TORCH_INDEX=<a reachable mirror of it>')"
	$(BIN)/python -m pip install -q -e ".[dev,notebooks,mujoco]"
	touch $(STAMP)

setup: $(STAMP)  ## create .venv, install torch (CPU build unless TORCH_INDEX says otherwise), then rtw and its extras

demo: $(STAMP)  ## a minute: one smoke run, every figure from data/, a GIF of a shipped navigation student (runs/demo/)
	$(BIN)/rtw train --task nav --method er --profile smoke --out runs/demo --no-progress
	$(BIN)/rtw figures --data data --figures runs/demo/figures
	$(BIN)/rtw video data/quick/nav/er/seed0 --instance 92 --out runs/demo/nav.gif
	@echo "demo: runs/demo/smoke/nav/er/seed0 (a run folder), runs/demo/figures/ (every table and plot), runs/demo/nav.gif"

test: $(STAMP)  ## run the test suite (includes executing every notebook in smoke mode)
	$(BIN)/python -m pytest

lint: $(STAMP)  ## ruff check and format check
	$(BIN)/ruff check rtw tests benchmarks notebooks
	$(BIN)/ruff format --check rtw tests benchmarks notebooks

format: $(STAMP)  ## ruff format and autofix
	$(BIN)/ruff format rtw tests benchmarks notebooks
	$(BIN)/ruff check --fix rtw tests benchmarks notebooks

figures: $(STAMP)  ## regenerate every table and figure in figures/ from data/ (no training)
	$(BIN)/rtw figures --data data --figures figures

notebooks: $(STAMP)  ## execute every notebook in place with the committed data (RTW_PROFILE=smoke for speed)
	$(BIN)/python -m rtw.notebooks --execute --inplace

notebooks-check: $(STAMP)  ## execute every notebook in smoke mode without writing them
	RTW_PROFILE=smoke $(BIN)/python -m rtw.notebooks --execute

lab: $(STAMP)  ## open JupyterLab on the notebooks (as root too; LAB_FLAGS=--no-browser ...)
	$(BIN)/jupyter lab $(ALLOW_ROOT) $(LAB_FLAGS) notebooks/

sweep: $(STAMP)  ## train the sweep of PROFILE (default quick) into OUT (default runs/) on WORKERS cores, resuming; SWEEP_FLAGS=--skip-committed trains only what data/ lacks
	$(BIN)/rtw sweep --profile $(PROFILE) --out $(OUT) --workers $(WORKERS) $(SWEEP_FLAGS)

status: $(STAMP)  ## what is done, running, partial, parked, committed or missing in the sweep of PROFILE
	$(BIN)/rtw status --profile $(PROFILE) --out $(OUT)

collect: $(STAMP)  ## copy the small result files of PROFILE from OUT into data/
	$(BIN)/rtw collect --profile $(PROFILE) --out $(OUT) --data data

park: $(STAMP)  ## copy PROFILE's unfinished runs to data/_inflight; commit that folder and a sweep elsewhere resumes them
	$(BIN)/rtw park --profile $(PROFILE) --out $(OUT) --data data

reproduce: sweep collect figures  ## retrain the sweep of PROFILE, collect it into data/, regenerate figures

benchmarks: $(STAMP)  ## run every benchmark script (prints figures, last line JSON)
	for b in benchmarks/*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:  ## remove caches and build files (keeps .venv, runs/ and data/)
	rm -rf .pytest_cache .ruff_cache build *.egg-info
	find . -name __pycache__ -type d -prune -not -path './.venv/*' -exec rm -rf {} +
