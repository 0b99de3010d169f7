# act_iace — one-command setup, tests, lint, benchmarks and the demo.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl
RENDER_PKGS := libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0 libosmesa6
PYTEST_ARGS ?=
# pytest-xdist processes per suite, each with one torch thread: the tests are mostly single-threaded
# physics and subprocesses, so one per core (TEST_WORKERS=0: serial, in this process)
TEST_WORKERS ?= 2

.PHONY: setup system-deps venv test test-slow test-all lint format bench demo gpu-check gpu-check-dry clean \
	lerobot-env test-lerobot race-lerobot-smoke

setup: system-deps venv  ## fresh machine: rendering libraries, .venv, project installed editable with dev extras

system-deps:
	@missing=""; for p in $(RENDER_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing rendering libraries:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

venv: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip setuptools wheel
	$(PY) -m pip install -q -e '.[dev]'
	touch $@

test: venv  ## the fast suite (what a developer runs; CI runs it too), TEST_WORKERS at once
	OMP_NUM_THREADS=1 $(PY) -m pytest -q -m "not slow" -n $(TEST_WORKERS) $(PYTEST_ARGS)

test-slow: venv  ## end-to-end tests marked slow (CI runs them after `make test`), TEST_WORKERS at once
	OMP_NUM_THREADS=1 $(PY) -m pytest -q -m slow -n $(TEST_WORKERS) --durations=12 $(PYTEST_ARGS)

test-all: test test-slow

lint: venv
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: venv
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .

bench: venv  ## every benchmark; each prints one JSON object
	$(PY) -m act_iace.bench data
	$(PY) -m act_iace.bench model
	$(PY) -m act_iace.bench train
	$(PY) -m act_iace.bench sim
	$(PY) -m act_iace.bench eval

demo: venv  ## record 10 transfer_cube demos, train a small act policy, evaluate it and the shipped one, print the tables (10.4 min measured on the slowest 2-core CPU we had, a Zen 1 EPYC)
	$(PY) experiments/demo.py

gpu-check: venv  ## on one CUDA device, <= 8 min: cuda tests, paper-config benchmark, record + train + eval; one JSON
	$(PY) experiments/gpu_check.py $(GPU_CHECK_ARGS)

gpu-check-dry: venv  ## the same plan at toy sizes on the CPU (CI runs it through tests/experiments/test_gpu_check.py)
	OMP_NUM_THREADS=2 $(PY) experiments/gpu_check.py --dry $(GPU_CHECK_ARGS)

# lerobot itself lives in its own venv: it pins torch 2.10 (a CUDA build from PyPI, a few GB) and its own
# versions of other packages; the default setup reads and writes LeRobot datasets without it
LEROBOT_VENV ?= .venv-lerobot
LEROBOT_PY := $(LEROBOT_VENV)/bin/python
# test-lerobot writes its check record here when set (e.g. results/lerobot/interop_check.json)
LEROBOT_RECORD ?=

# lerobot decodes video with torchcodec, which loads the system's FFmpeg libraries (Debian 12: FFmpeg 5)
LEROBOT_PKGS := libavutil57 libavcodec59 libavformat59 libavdevice59 libavfilter8 libswscale6 libswresample4

lerobot-env: system-deps $(LEROBOT_VENV)/.installed  ## .venv-lerobot: lerobot[aloha]==0.4.4 + this project (editable)
	@missing=""; for p in $(LEROBOT_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing FFmpeg libraries for torchcodec:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

$(LEROBOT_VENV)/.installed: pyproject.toml
	test -x $(LEROBOT_PY) || python3 -m venv $(LEROBOT_VENV)
	$(LEROBOT_PY) -m pip install -q --upgrade pip setuptools wheel
	$(LEROBOT_PY) -m pip install -q -e '.[dev,lerobot]'
	touch $@

test-lerobot: lerobot-env  ## the tests marked lerobot (datasets through lerobot's own LeRobotDataset), in .venv-lerobot
	OMP_NUM_THREADS=1 ACT_IACE_LEROBOT_RECORD=$(LEROBOT_RECORD) $(LEROBOT_PY) -m pytest -q -m lerobot \
	  tests/data $(PYTEST_ARGS)

race-lerobot-smoke: lerobot-env  ## experiments/race_lerobot.py at toy size (minutes); the full race: docs/data.md
	OMP_NUM_THREADS=2 $(LEROBOT_PY) experiments/race_lerobot.py --smoke

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
