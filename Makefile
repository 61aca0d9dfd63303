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

$(STAMP): requirements.txt requirements-dev.txt
	$(SYSTEM_PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements-dev.txt
	touch $@

## run: plan and plot the paper's U-turn and Omega-turn into out/
run: $(STAMP)
	mkdir -p out
	$(PY) -m headland_turns plan --turn u --width 16 --plot out/u_turn.png --csv out/u_turn.csv
	$(PY) -m headland_turns plan --turn omega --width 2 --plot out/omega_turn.png --csv out/omega_turn.csv
	$(PY) -m headland_turns algorithm1 --theta-init 15.5 --dtheta 0.025 --width 2

## test: the whole test suite (unit, property, node through real topics, colcon)
test: $(STAMP)
	$(PY) -m pytest -q test

## bench: timing figures, measured side by side (never asserted in tests)
bench: $(STAMP)
	$(PY) bench/bench_core.py
	$(PY) bench/bench_auto.py
	$(PY) bench/bench_node.py

clean:
	rm -rf $(VENV) build install log out
