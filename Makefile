# The project's two commands, `make demo` and `make test`, and the steps they need.
# Each target bootstraps .venv and the colcon workspace idempotently: a re-run with
# nothing changed does no work beyond checking timestamps.

SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
PYTHON ?= python3
VENV := .venv
VENV_PY := $(VENV)/bin/python
PYTEST_ARGS ?=

# Keep DDS on loopback unless the user brought their own configuration.
export CYCLONEDDS_URI ?= file://$(CURDIR)/config/cyclonedds.xml
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export PYTHONDONTWRITEBYTECODE := 1

# A real ROS 2 is used when sourced (ROS_DISTRO set and its rclpy importable).
REAL_ROS := $(shell [ -n "$$ROS_DISTRO" ] && $(PYTHON) -c 'import rclpy' 2>/dev/null && echo yes)

PKGS := rlp_sim_pkg rlp_perception_pkg rlp_policy_pkg rlp_driver_pkg
PKG_META := $(foreach p,$(PKGS),$(p)/package.xml $(p)/setup.py $(p)/setup.cfg)

DEPS_STAMP := $(VENV)/.deps-stamp
BUILD_STAMP := ros2_ws/install/.build-stamp
FIRMWARE_STAMP := rlp_driver_pkg/firmware/build/.stamp

# Runs a command inside the venv with the workspace sourced.
IN_WS = source $(VENV)/bin/activate && source ros2_ws/install/setup.bash &&

.PHONY: all venv build test demo bench clean

all: build

venv: $(DEPS_STAMP)

$(DEPS_STAMP): requirements.txt ros2_ws/underlay/pyproject.toml
	@echo "[make] bootstrapping $(VENV) ($(if $(REAL_ROS),ROS 2 $$ROS_DISTRO from the system,ROS 2 underlay))"
	@[ -x $(VENV_PY) ] || $(PYTHON) -m venv $(if $(REAL_ROS),--system-site-packages) $(VENV)
	$(VENV_PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(if $(REAL_ROS),@echo "[make] using the sourced ROS 2; the underlay is not installed",$(VENV_PY) -m pip install --quiet --disable-pip-version-check --no-build-isolation --config-settings editable_mode=compat -e ros2_ws/underlay)
	@touch $@

build: $(BUILD_STAMP)

$(BUILD_STAMP): $(DEPS_STAMP) $(PKG_META)
	@echo "[make] colcon build in ros2_ws"
	@mkdir -p ros2_ws/log
	cd ros2_ws && source ../$(VENV)/bin/activate && colcon --log-base log build --symlink-install > log/build-output.txt 2>&1 || { cat log/build-output.txt; exit 1; }
	@touch $@

$(FIRMWARE_STAMP): $(wildcard rlp_driver_pkg/firmware/core/*.[ch] rlp_driver_pkg/firmware/emulator/*.c rlp_driver_pkg/firmware/tests/*.[ch]) rlp_driver_pkg/firmware/CMakeLists.txt rlp_driver_pkg/firmware/test_vectors.txt
	@echo "[make] firmware core: cmake build and C unit tests"
	cmake -S rlp_driver_pkg/firmware -B rlp_driver_pkg/firmware/build >/dev/null
	cmake --build rlp_driver_pkg/firmware/build --parallel >/dev/null
	ctest --test-dir rlp_driver_pkg/firmware/build --output-on-failure
	@touch $@

test: $(BUILD_STAMP) $(FIRMWARE_STAMP)
	$(IN_WS) python -m pytest tests $(PYTEST_ARGS)

# make demo [PATTERN=circle,lemniscate] [TAU=0] [EPISODES=4] [POLICY=servo|rl] [DEMO_ARGS=...]
demo: $(BUILD_STAMP) $(FIRMWARE_STAMP)
	$(IN_WS) ros2 run rlp_policy_pkg demo $(if $(PATTERN),--pattern $(PATTERN)) \
		$(if $(TAU),--tau $(TAU)) $(if $(EPISODES),--episodes $(EPISODES)) \
		$(if $(POLICY),--policy $(POLICY)) $(DEMO_ARGS)

bench: $(BUILD_STAMP) $(FIRMWARE_STAMP)
	$(IN_WS) for b in bench/*.py; do python $$b $(BENCH_ARGS) || exit 1; done

clean:
	rm -rf $(VENV) ros2_ws/build ros2_ws/install ros2_ws/log
