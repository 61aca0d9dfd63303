# One-command entry points.  `make run` and `make test` work on a fresh machine:
# they build .venv from the pinned requirements first.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# The interpreter that builds the venv, looked up before PATH gains the venv.
SYSTEM_PYTHON := $(shell command -v python3)

# DDS discovery stays on this machine; logs stay in the tree; ament_index
# finds the message packages installed into the venv.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ROS_LOG_DIR ?= $(CURDIR)/log/ros
export AMENT_PREFIX_PATH := $(abspath $(VENV))
export PYTHONPATH := $(CURDIR)
export PATH := $(abspath $(VENV))/bin:$(PATH)
export MPLBACKEND := Agg

.PHONY: run test bench lint venv clean

venv: $(STAMP)

# uv installs the same pinned set as pip (pip freeze is identical) in about
# 10 s instead of 2 minutes: it downloads in parallel and does not byte-compile
# every module of scipy and matplotlib (the few used compile on first import).
# It reads no pip.conf: --system-certs trusts the machine's certificates as
# pip's cert= does.  Should uv fail, pip installs the same set.
UV_VERSION := 0.13.15
$(STAMP): requirements.txt requirements-dev.txt tools/requirements-ackermann.txt
	$(SYSTEM_PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet uv==$(UV_VERSION)
	$(VENV)/bin/uv pip install --quiet --system-certs --python $(PY) -r requirements-dev.txt \
	  || $(PY) -m pip install --quiet --no-compile -r requirements-dev.txt
	touch $@

## run: the field demo: the planner and a simulated tractor work 6 passes in sim time,
##      print the closing error per turn and draw out/field_demo.png
##      (options: make run ARGS="--lag 0.1 --model I"; see --help)
run: $(STAMP)
	$(PY) -m headland_turns.tools.field_demo --out out/field_demo.png $(ARGS)

## test: the whole test suite (unit, property, node through real topics, colcon)
test: $(STAMP)
	$(PY) -m pytest -q -n 3 --dist loadfile --no-loadscope-reorder --durations=15 test

## bench: timing figures, measured side by side (never asserted in tests)
bench: $(STAMP)
	$(PY) bench/bench_core.py
	$(PY) bench/bench_auto.py
	$(PY) bench/bench_node.py
	$(PY) bench/bench_cpu.py
	$(PY) bench/bench_footprint.py
	$(PY) bench/bench_field_turns.py

clean:
	rm -rf $(VENV) build install log out
