# ccr-replay — set-up, demo and tests. Every target bootstraps .venv from scratch when needed.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_LOG ?= datasets/fixtures/triangle_mixed_short.mcap
export MUJOCO_GL ?= egl

.PHONY: demo test test-fast lint system-deps venv datasets bench clean

# Debian packages: EGL/Mesa for MuJoCo's offscreen renderer, Chromium for the report test,
# poppler-utils (pdftoppm) for the PDF check. Installed only when missing.
SYSTEM_PACKAGES := libegl1 libgl1-mesa-dri libegl-mesa0 libgles2 chromium poppler-utils
system-deps:
	@missing=""; for p in $(SYSTEM_PACKAGES); do \
	  dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=""; [ "$$(id -u)" -ne 0 ] && SUDO=sudo; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev]'
	@touch $(STAMP)

venv: system-deps $(STAMP)

demo: venv
	$(BIN)/ccr-replay info $(DEMO_LOG)
	$(BIN)/ccr-replay run $(DEMO_LOG) --out reports/demo
	@echo "demo report: $(CURDIR)/reports/demo/report.html (and report.pdf)"

test: venv
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n 2 tests

test-fast: venv
	$(BIN)/python -m pytest -q -n 2 -m "not slow" tests

lint: venv
	$(BIN)/ruff check .

datasets: venv
	$(BIN)/python -m ccr_replay.sim.datasets --full --out datasets/generated

bench: venv
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
