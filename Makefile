# reasonnav: two commands do all the set-up on a fresh machine.
#   make demo   one delivery episode in the simulated hospital (offline defaults: no key, no network)
#   make test   the test suite
# Each bootstraps what it needs: Debian packages (espeak-ng for pyttsx3, graphviz for tree pictures)
# when missing and installable, a .venv, and the Python packages from pyproject.toml.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.reasonnav-installed
DEBS   := espeak-ng libespeak-ng1 graphviz alsa-utils

# ROS 2 never leaves this machine in tests and demos: loopback discovery, a private domain.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_DOMAIN_ID ?= 57

.PHONY: demo test test-all bench lint setup system browser clean

demo: $(STAMP)
	$(BIN)/reasonnav run --world hospital --goal 3027

test: $(STAMP) browser
	$(BIN)/python -m pytest

test-all: $(STAMP)
	$(BIN)/python -m pytest -m ""

bench: $(STAMP)
	$(BIN)/reasonnav bench nav
	$(BIN)/reasonnav bench perception
	$(BIN)/reasonnav bench reading
	$(BIN)/reasonnav bench vlm --fault-server 0.3 --calls 1000

lint: $(STAMP)
	$(BIN)/ruff check .

setup: $(STAMP)

# Headless Chromium for the report page test (tests/test_report.py): installed when missing and installable.
browser:
	@command -v chromium >/dev/null 2>&1 && exit 0; \
	if [ "$$(id -u)" = 0 ]; then SUDO=""; elif command -v sudo >/dev/null 2>&1; then SUDO="sudo -n"; else \
	  echo "note: cannot install chromium (not root, no sudo); the report's browser test will be skipped"; exit 0; fi; \
	echo "installing Debian package: chromium"; \
	($$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq chromium >/dev/null) \
	  || echo "note: could not install chromium; the report's browser test will be skipped"

system:
	@missing=""; for p in $(DEBS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -z "$$missing" ]; then exit 0; fi; \
	if [ "$$(id -u)" = 0 ]; then SUDO=""; elif command -v sudo >/dev/null 2>&1; then SUDO="sudo -n"; else \
	  echo "note: cannot install$$missing (not root, no sudo); speech synthesis / tree pictures will say so"; exit 0; fi; \
	echo "installing Debian packages:$$missing"; \
	($$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null) \
	  || echo "note: could not install$$missing; speech synthesis / tree pictures will say so"

$(STAMP): pyproject.toml
	@$(MAKE) --no-print-directory system
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[dev]"
	@touch $(STAMP)

clean:
	rm -rf $(VENV) build *.egg-info runs out .pytest_cache .ruff_cache
