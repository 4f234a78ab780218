# circlesub: `make help` lists the targets.
SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
.DEFAULT_GOAL := help
MAKEFLAGS += --no-builtin-rules

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_OUT := out/demo

.PHONY: help install demo test golden lint format bench fuzz clean

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-8s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,bench]'
	touch $@

install: $(STAMP) ## create .venv and install circlesub with its test tools

demo: $(STAMP) ## refine the bundled sketch into out/demo/ (SVG + curvature CSV)
	mkdir -p $(DEMO_OUT)
	$(BIN)/circlesub refine fixtures/sketch-demo/input.svg -c fixtures/sketch-demo/config.yaml \
		-o $(DEMO_OUT)/sketch.svg --curvature $(DEMO_OUT)/sketch-curvature.csv
	@echo "wrote $(DEMO_OUT)/sketch.svg and $(DEMO_OUT)/sketch-curvature.csv"

test: $(STAMP) ## run the whole test suite (lint included)
	$(BIN)/ruff check cli schemes tests
	$(BIN)/ruff format --check cli schemes tests
	$(BIN)/pytest -q

golden: $(STAMP) ## regenerate golden outputs that differ (review the diff!)
	$(BIN)/pytest -q tests/test_golden.py --regen-golden || true
	git status --short fixtures

lint: $(STAMP) ## ruff lint and format check
	$(BIN)/ruff check cli schemes tests
	$(BIN)/ruff format --check cli schemes tests

format: $(STAMP) ## apply ruff's fixes and formatting
	$(BIN)/ruff check --fix cli schemes tests
	$(BIN)/ruff format cli schemes tests

bench: $(STAMP) ## benchmarks (not part of the tests)
	$(BIN)/python tests/bench/bench.py

fuzz: $(STAMP) ## property/fuzz tests with many more examples
	CIRCLESUB_FUZZ=1 $(BIN)/pytest -q -m "not slow or slow" tests -k "fuzz or property"

clean: ## remove the virtual environment and generated files
	rm -rf $(VENV) out .pytest_cache .hypothesis .ruff_cache
