# `make demo` and `make test` work from a fresh clone: each sets up .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
# Every distribution the environment holds, at the release CI tested (`make lock` writes it).
LOCK := requirements.lock
EXAMPLE := examples/aluminium_frame.asm
PLAN := examples/aluminium_frame.plan.json

.PHONY: demo test test-all lint typecheck imports tmux chromium apt setup lock clean

$(STAMP): pyproject.toml $(LOCK)
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null || { \
	  echo "rolecast needs Python 3.11 or newer; '$(PYTHON)' is not: make PYTHON=python3.11 $(MAKECMDGOALS)"; \
	  exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --constraint $(LOCK) pip
	$(BIN)/python -m pip install --quiet --constraint $(LOCK) --build-constraint $(LOCK) -e '.[test]'
	@# The project's own bytecode, once: where PYTHONDONTWRITEBYTECODE is set (as on CI machines)
	@# every rolecast process, and every test's, would compile compiler/ afresh (0.4 s each).
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m compileall -q compiler tui >/dev/null
	touch $(STAMP)

setup: $(STAMP)

# A new lock from pyproject.toml's ranges, in an environment of its own: then `make test`, read
# what moved (git diff requirements.lock), and commit both.
lock:
	rm -rf .lock-venv
	$(PYTHON) -m venv .lock-venv
	.lock-venv/bin/python -m pip install --quiet --upgrade pip
	.lock-venv/bin/python -m pip install --quiet hatchling -e '.[test]'
	{ echo "# Written by 'make lock' from pyproject.toml; 'make setup' installs exactly these."; \
	  echo "# Python $$(.lock-venv/bin/python -c 'import platform; print(platform.python_version())') on $$(uname -m)."; \
	  .lock-venv/bin/python -m pip freeze --all --exclude-editable | grep -v '^setuptools=='; \
	} > $(LOCK).new
	mv $(LOCK).new $(LOCK)
	rm -rf .lock-venv

demo: $(STAMP)
	$(BIN)/rolecast check $(EXAMPLE)
	$(BIN)/rolecast graph $(EXAMPLE)
	$(BIN)/rolecast compile $(EXAMPLE)
	$(BIN)/rolecast verify $(PLAN)
	@# The demo starts a new run each time: the log of the previous demo run goes first
	@# (`rolecast run` never overwrites a log by itself; --resume continues one).
	rm -f $(PLAN:.json=.log)
	@if [ -t 0 ] && [ -t 1 ]; then $(BIN)/rolecast run $(PLAN); else \
	  echo "no terminal for the dashboard: running the plan headless (rolecast run --headless)"; \
	  $(BIN)/rolecast run --headless $(PLAN); fi

lint: $(STAMP)
	$(BIN)/ruff check .

typecheck: $(STAMP)
	$(BIN)/mypy

# The stages import only from the stages below them, and the compiler never imports textual
# (the contracts are [tool.importlinter] in pyproject.toml; docs/architecture.md draws them).
imports: $(STAMP)
	$(BIN)/lint-imports

# The dashboard's and the browsers' end-to-end tests need tmux and chromium from the OS's
# packages; installing them takes root (apt-get). Without them those tests are skipped, saying so.
tmux:
	@command -v tmux >/dev/null 2>&1 || $(MAKE) --no-print-directory apt PACKAGE=tmux \
	  WHY="the dashboard's end-to-end test"

chromium:
	@command -v chromium >/dev/null 2>&1 || $(MAKE) --no-print-directory apt PACKAGE=chromium \
	  WHY="the report's and the view's browser tests"

apt:
	@if [ "$$(id -u)" != 0 ]; then \
	  echo "$(PACKAGE) is not installed and installing it needs root (apt-get install $(PACKAGE)): $(WHY) will be skipped"; \
	else \
	  echo "installing $(PACKAGE) (apt-get, as root) for $(WHY)"; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(PACKAGE)) \
	    >/dev/null 2>&1 || echo "could not install $(PACKAGE): $(WHY) will be skipped"; \
	fi

# pytest-xdist, each test file whole on one worker (its module fixtures, a compiled example or a
# built map, are made once), one worker more than the cores: many tests wait on a subprocess,
# a browser, a terminal or a cluster. `make test` leaves out the tests marked slow (the same
# checks on the larger examples); `make test-all` runs every test.
TEST_WORKERS := $(shell echo $$(( $$(nproc 2>/dev/null || echo 1) + 1 )))

test: lint typecheck imports tmux chromium
	$(BIN)/pytest -n $(TEST_WORKERS) --dist loadfile -m "not slow"

test-all: lint typecheck imports tmux chromium
	$(BIN)/pytest -n $(TEST_WORKERS) --dist loadfile

clean:
	rm -rf $(VENV) .lock-venv .mypy_cache .ruff_cache .pytest_cache .import_linter_cache
