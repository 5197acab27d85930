# Robian: `make run` runs the default walk, `make test` runs the whole suite.
# Both do all the set-up on a fresh machine; a second `make setup` does nothing.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := .make
SITE := $(VENV)/lib/python3.11/site-packages
SOURCES := $(shell find src -type f -not -path '*/__pycache__/*' -not -name '*.pyc')
PKGS := robian_msgs_py robian_sim robian_gse robian_control
PYTEST_ARGS ?=
# the suite's test files shared out to this many pytest workers (pytest-xdist), each
# file whole in one worker so that its module fixtures are built once; 1 for one process
PYTEST_WORKERS ?= 2

.PHONY: setup build run test lint bench clean
setup: $(STAMP)/build $(STAMP)/sysdeps

# Offscreen rendering (robian render, the report's walk frames) needs EGL with
# Mesa; everything else runs without it. Installed when we may (root + apt),
# otherwise said once, never a failure.
GL_PACKAGES := libegl1 libegl-mesa0 libgl1-mesa-dri
$(STAMP)/sysdeps:
	@mkdir -p $(STAMP)
	@if ! ldconfig -p 2>/dev/null | grep -q libEGL_mesa; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	      $(GL_PACKAGES) >/dev/null || echo "make setup: could not install $(GL_PACKAGES)" >&2; \
	  else echo "make setup: no EGL/Mesa ($(GL_PACKAGES)): robian render will not work" >&2; \
	  fi; fi
	@touch $@

$(STAMP)/venv: requirements.txt
	@mkdir -p $(STAMP)
	@test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --disable-pip-version-check -q -r requirements.txt 2>&1 \
	  | grep -v "^WARNING: Location" || true
	@$(VPY) -c "import rclpy, mujoco, mcap, rosbags, colcon_core" \
	  || { echo "make setup: the Python environment is incomplete" >&2; exit 1; }
	@touch $@

# colcon builds the ament_python packages (ros_ws/src -> ../src); a .pth file
# then puts the installed packages on the venv's path and .venv/bin/robian is
# written, so nothing has to be sourced.
$(STAMP)/build: $(STAMP)/venv $(SOURCES)
	cd ros_ws && PATH=$(CURDIR)/$(VENV)/bin:$$PATH flock .build.lock ../$(VENV)/bin/colcon \
	  --log-base log build --event-handlers console_direct- 2>&1 | tail -n 3
	@for p in $(PKGS); do echo "$(CURDIR)/ros_ws/install/$$p/lib/python3.11/site-packages"; \
	  done > $(SITE)/robian_workspace.pth
	@printf '#!%s\nimport sys\nfrom robian_msgs_py.cli import main\nsys.exit(main())\n' \
	  "$(CURDIR)/$(VPY)" > $(VENV)/bin/robian && chmod +x $(VENV)/bin/robian
	@touch $@

build: $(STAMP)/build

run: setup
	$(VENV)/bin/robian walk

LINTED := src tests conftest.py $(wildcard bench)
lint: $(STAMP)/venv
	$(VENV)/bin/ruff check $(LINTED)
	$(VENV)/bin/ruff format --check $(LINTED)

test: setup lint
	$(VPY) -m pytest -n $(PYTEST_WORKERS) --dist loadfile $(PYTEST_ARGS)

bench: setup
	$(VENV)/bin/robian bench

clean:
	rm -rf $(STAMP) ros_ws/build ros_ws/install ros_ws/log
