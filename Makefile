# mavsoccer — every entry point a user needs. Run `make help` for the list.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
# CPU torch lies on this disk; the constraints file keeps pip from pulling a multi-GB CUDA build.
PIP_INSTALL := $(BIN)/pip install --quiet --disable-pip-version-check -c constraints.txt

.PHONY: help install test test-slow lint demo bench leaderboard reproduce clean

help:
	@echo "make install      local .venv with CPU torch, the package (editable) and its extras"
	@echo "make test         ruff + the pytest suite (installs first when needed)"
	@echo "make test-slow    the slow checks too (long flights, many missions)"
	@echo "make demo         fly the guidance baseline on a seeded mission -> results/demo_flight.png"
	@echo "make bench        every speed benchmark -> results/bench.json"
	@echo "make reproduce    every paper reproduction -> results/reproduce/"
	@echo "make leaderboard  the main job: every entry on every task -> results/leaderboard.*"

install: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(PIP_INSTALL) --upgrade pip "setuptools>=77" wheel
	$(PIP_INSTALL) torch
	$(PIP_INSTALL) --no-build-isolation -e ".[train,dev,ray]"
	touch $(STAMP)

lint: install
	$(BIN)/ruff check .

test: install lint
	$(BIN)/pytest -n 2 -m "not slow"

test-slow: install
	$(BIN)/pytest -n 2 -m slow

demo: install
	$(BIN)/mavsoccer demo --out results/demo_flight.png

bench: install
	$(BIN)/python bench/run_all.py --out results/bench.json

reproduce: install
	$(BIN)/mavsoccer reproduce all --out results/reproduce

leaderboard: install
	$(BIN)/mavsoccer leaderboard --out results

clean:
	rm -rf build dist *.egg-info .pytest_cache .ruff_cache
