# `make demo` and `make test` work from a fresh clone: each sets up .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
EXAMPLE := examples/aluminium_frame.asm
PLAN := examples/aluminium_frame.plan.json

.PHONY: demo test lint typecheck imports tmux chromium setup clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(BIN)/rolecast check $(EXAMPLE)
	$(BIN)/rolecast graph $(EXAMPLE)
	$(BIN)/rolecast compile $(EXAMPLE)
	$(BIN)/rolecast verify $(PLAN)
	@# The demo starts a new run each time: the log of the previous demo run goes first
	@# (`rolecast run` never overwrites a log by itself; --resume continues one).
	rm -f $(PLAN:.json=.log)
	$(BIN)/rolecast run $(PLAN)

lint: $(STAMP)
	$(BIN)/ruff check .

typecheck: $(STAMP)
	$(BIN)/mypy

# The stages import only from the stages below them, and the compiler never imports textual
# (the contracts are [tool.importlinter] in pyproject.toml; docs/architecture.md draws them).
imports: $(STAMP)
	$(BIN)/lint-imports

tmux:
	@command -v tmux >/dev/null 2>&1 || { \
	  echo "installing tmux for the dashboard's end-to-end test"; \
	  (apt-get update -qq && apt-get install -y -qq tmux) >/dev/null 2>&1 || \
	  echo "could not install tmux: the dashboard's end-to-end test will be skipped"; }

chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing chromium for the report's and the view's browser tests"; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) \
	    >/dev/null 2>&1 || \
	  echo "could not install chromium: the browser tests of the report and the view will be skipped"; }

test: lint typecheck imports tmux chromium
	$(BIN)/pytest

clean:
	rm -rf $(VENV) .mypy_cache .ruff_cache .pytest_cache .import_linter_cache
