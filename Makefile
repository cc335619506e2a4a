# `swipl pack install .` (SWI-Prolog's pack_install, pack.pl) runs make, make check and
# make install in a pack with a Makefile, with PACKSODIR set: the pack is prolog/ alone,
# Prolog only, so there is nothing to build
ifdef PACKSODIR
pack-build:
	@echo "qbo_prolog: a Prolog-only pack: nothing to build"
check install:
	@:
else

# Every target works as the first command after a clone: it depends on `setup`,
# which installs from Debian what is missing (SWI-Prolog; ROS 1's Python packages, which
# import only under Debian's own /usr/bin/python3) and the project into .venv, made from
# that Python with --system-site-packages so that rospy is seen beside the pip packages.

PYTHON ?= /usr/bin/python3
ROS_DEBS := python3-rospy python3-rosmaster python3-roslaunch python3-std-msgs \
            python3-geometry-msgs python3-nav-msgs python3-sensor-msgs python3-rosbag \
            python3-rostopic python3-rosnode python3-venv \
            liburdfdom-tools python3-tf2-ros python3-std-srvs python3-rosservice
VENV   := .venv
PY     := $(VENV)/bin/python
QBO    := $(VENV)/bin/qbo
STAMP  := $(VENV)/.setup-done
SOURCES := server sim classifier tools tests
SUDO   := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: setup test check test-loaded docs lint prolog-test run-experiment1 run-experiment2 run-mission serve train eval bench golden clean

# Everything byte-compiled once here, by pip (13 of the 27 s the install takes) and
# compileall for the project's own sources: where PYTHONDONTWRITEBYTECODE is set (it is on
# these machines) Python never writes a .pyc itself and compiles every module it imports
# again in every process: importing what `qbo serve` needs took 6.0 s so, 2.3 s compiled
# (2026-12-18), and the suite starts hundreds of processes
setup: $(STAMP)

$(STAMP): pyproject.toml Makefile
	@command -v swipl >/dev/null 2>&1 || { \
	  echo "setup: installing SWI-Prolog from Debian (swi-prolog-nox)"; \
	  $(SUDO) apt-get update && \
	  $(SUDO) apt-get install -y --no-install-recommends swi-prolog-nox; }
	@{ $(PYTHON) -c 'import rospy, rosbag, rosmaster, ensurepip, tf2_ros, std_srvs, rosservice' && \
	   command -v check_urdf; } >/dev/null 2>&1 || { \
	  echo "setup: installing ROS 1 from Debian (about 200 MB, with tf2 and check_urdf)"; \
	  $(SUDO) apt-get update && \
	  $(SUDO) apt-get install -y --no-install-recommends $(ROS_DEBS); }
	@$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "Python >= 3.11 needed, found " + sys.version'
	$(PYTHON) -m venv --clear --system-site-packages $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,dask]'
	$(PY) -m compileall -q -j 0 $(SOURCES) >/dev/null
	@touch $@

# the whole suite on three xdist workers for two cores (the ROS runs, paced to robot
# time, and the subprocess waits leave a core idle that a third worker fills: 381 s
# against 462 s with two, 2026-12-17); tests that share a resource are grouped
# (tests/conftest.py).  OPENCV_CPU_DISABLE is the machine's, never set here: the golden
# tests run a second time with it themselves (tests/prolog/test_golden.py).
# WORLDS: how many random worlds the actions' property test draws (1.3 s of CPU each;
# `make test WORLDS=500` for the wide sweep)
WORLDS ?= 100
# the suite's own options as --name=value: written `--record FILE`, pytest's first look at
# the arguments (before it loads tests/conftest.py, which defines them) takes FILE for a
# test path once the file exists, looks for conftests there, and then knows no --record
PYTEST := $(PY) -m pytest -q -n 3 --dist loadgroup --worlds=$(WORLDS)

# each run's outcome, wall and CPU time, commit and machine go to runs/test-record.json
# (tests/support/session_record.py); docs/tests/ keeps the ones the documentation shows
test: setup
	$(VENV)/bin/ruff check .
	$(PYTEST) --record=runs/test-record.json

# the inner loop: ruff, the unit tests and plunit (no whole run, ROS or Dask)
check: setup
	$(VENV)/bin/ruff check .
	$(PYTEST) -m 'not slow and not ros and not dask' --record=runs/check-record.json

# the whole suite with two CPU-burning processes beside it (stopped by their pids)
test-loaded: setup
	$(VENV)/bin/ruff check .
	$(PY) -m tests.support.busy --burners 2 -- $(PYTEST) --record=runs/test-loaded-record.json

# the documentation site in site/ (open site/index.html): the generated pages first
# (tools/docs/pages.py), then a strict build (a broken link or a page out of the nav fails)
docs: setup
	$(PY) -m tools.docs
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --quiet

lint: setup
	$(VENV)/bin/ruff check .

prolog-test: setup
	swipl -g 'load_test_files([]), run_tests' -t halt prolog/decide.pl
	swipl -g 'load_test_files([]), run_tests' -t halt prolog/beliefs.pl

run-experiment1: setup
	$(QBO) run experiment1 --out runs/experiment1

run-experiment2: setup
	$(QBO) run experiment2 --out runs/experiment2

# red, then blue, then home (data/scenarios/mission1.toml), by beliefs.pl's mission/3
run-mission: setup
	$(QBO) run mission1 --program prolog/beliefs.pl --out runs/mission1

serve: setup
	$(QBO) serve experiment1 --port 50001

train: setup
	$(QBO) train

eval: setup
	$(QBO) eval --n 30 --noise 0 1 --out runs/eval

bench: setup
	$(QBO) bench --out bench.json

# Rewrite tests/golden/ from fresh runs (review the diff before committing it).
golden: setup
	$(PY) -m tests.support.regenerate_golden

clean:
	rm -rf $(VENV) runs bench.json .pytest_cache .ruff_cache

endif
