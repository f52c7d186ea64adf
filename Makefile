# The two commands of the README: `make run` (the main job on the bundled sample) and
# `make test` (lint, layering contracts, the test suite). Both set everything up first.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# Headless rendering: Qt offscreen with VTK's OSMesa window (docs/install.md).
HEADLESS := QT_QPA_PLATFORM=offscreen VTK_DEFAULT_OPENGL_WINDOW=vtkOSOpenGLRenderWindow MPLBACKEND=Agg

.PHONY: setup system-deps run test lint bench clean

setup: system-deps $(STAMP)

system-deps:
	@bash packaging/system-deps.sh

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "Python 3.11 or newer is needed")'
	@test -x $(PY) || $(PYTHON) -m venv $(VENV) || { echo "could not create a virtual environment: on Debian, apt-get install python3-venv"; exit 1; }
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[dev,bench]"
	@echo "compiling the posture kernels (once; numba caches them)"
	$(PY) -c "from workbench.core.posture import warm_up; warm_up()"
	@touch $(STAMP)

# The analysis and its reports first (they need no display), then the window on the same
# panel when there is a display to show it on (CI and fresh-check machines have none).
run: setup
	@mkdir -p out
	$(VENV)/bin/workbench analyze layouts/operation_panel.json --json out/operation_panel.json --csv out/operation_panel.csv --pdf out/operation_panel.pdf
	@if [ -n "$$DISPLAY$$WAYLAND_DISPLAY" ]; then \
		$(VENV)/bin/workbench gui layouts/operation_panel.json; \
	else \
		echo "no display here: the reports are in out/; on a desktop 'make run' then opens the window (or: xvfb-run .venv/bin/workbench gui layouts/operation_panel.json)"; \
	fi

lint: setup
	$(VENV)/bin/ruff check workbench tests tools
	$(VENV)/bin/lint-imports

test: lint
	$(HEADLESS) $(PY) -m pytest -q tests

bench: setup
	$(HEADLESS) $(PY) tests/bench/run_all.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache
