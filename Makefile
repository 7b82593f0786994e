# Fresh-machine entry points. Each target creates the virtual environment on first use.
#   make experiment  the main job: the paper's study, headless, report in report/
#   make quick       the same as a two-minute smoke run (report in report_quick/)
#   make demo        the four-node ROS graph walks 10 steps on P1, flat and on the slope
#   make test        the test suite (what CI runs)
#   make test-fast   the tests not marked slow or integration (about 2 min)
#   make bench   the benchmarks (figures go to bench/RESULTS.md by hand)
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
# DDS stays on this machine, in a private domain.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_DOMAIN_ID ?= 42

.PHONY: experiment quick demo stand test test-fast bench venv
venv: $(VENV)/.installed

$(VENV)/.installed: requirements.txt setup.py
	$(PYTHON) -m venv $(VENV)
	touch $(VENV)/COLCON_IGNORE
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $@

experiment: venv
	$(PY) -m biped_control.cli.experiment --report report --video

quick: venv
	$(PY) -m biped_control.cli.experiment --quick --report report_quick

demo: venv
	$(PY) -m biped_control.cli.walk_demo

stand: venv
	$(PY) -m biped_sim.nodes.demo

test: venv
	$(PY) -m pytest -q test

test-fast: venv
	$(PY) -m pytest -q test -m "not slow and not integration"

bench: venv
	$(PY) bench/bench_sim.py
	$(PY) bench/bench_graph.py
	$(PY) bench/dds_cost.py
	$(PY) bench/wire_cost.py
	$(PY) bench/tracking_baseline.py
	$(PY) bench/deviation_study.py
	$(PY) bench/compensator_scale.py
	$(PY) bench/cartpole_learning.py
	$(PY) bench/compensator_authority.py
	$(PY) bench/compensator_scale.py --compensation posture --scales 0.5 0.75 1 1.25 1.5 2
	$(PY) bench/posture_learning.py
	$(PY) bench/compensator_step.py
