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
FIGURES := docs/figures

.PHONY: help install demo figures figures-smooth test golden lint format bench bench-sketch fuzz readme clean

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-8s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,bench]'
	touch $@

install: $(STAMP) ## create .venv and install circlesub with its test tools

SKETCH := fixtures/sketch-demo

demo: $(STAMP) ## smooth the bundled sketch into out/demo/ (SVG + curvature CSV)
	mkdir -p $(DEMO_OUT)
	$(BIN)/circlesub refine $(SKETCH)/input.svg -c $(SKETCH)/config.yaml --verbose \
		-o $(DEMO_OUT)/sketch.svg --curvature $(DEMO_OUT)/sketch-curvature.csv
	@echo "wrote $(DEMO_OUT)/sketch.svg and $(DEMO_OUT)/sketch-curvature.csv"

figures: $(STAMP) ## regenerate the README figures in docs/figures/ (PNGs too, with chromium)
	mkdir -p $(FIGURES)
	@# docs/sketch.md's picture: the sketch refined as it is, then with simplify, depth
	@# auto and cubic paths (the demo config), each over the input drawn in grey.
	$(BIN)/circlesub refine $(SKETCH)/input.svg --scheme circle-four-point --depth 4 \
		--start constant-curvature --end constant-curvature --precision 3 --show-input \
		-o $(FIGURES)/sketch-before.svg
	$(BIN)/circlesub refine $(SKETCH)/input.svg -c $(SKETCH)/config.yaml --show-input \
		-o $(FIGURES)/sketch-after.svg
	$(BIN)/circlesub compare -o $(FIGURES)/compare.svg
	$(BIN)/circlesub refine fixtures/figures/comb/input.csv --scheme circle-four-point --depth 4 \
		--comb --show-input -o $(FIGURES)/comb.svg
	$(BIN)/circlesub plot fixtures/figures/plot-spiral/input.csv --scheme circle-four-point \
		--depth 5 --start not-a-knot --end not-a-knot -o $(FIGURES)/plot.svg
	$(BIN)/python tests/browser.py $(FIGURES)/compare.svg $(FIGURES)/comb.svg $(FIGURES)/plot.svg \
		$(FIGURES)/sketch-before.svg $(FIGURES)/sketch-after.svg

test: $(STAMP) ## run the whole test suite (lint included)
	$(BIN)/ruff check cli schemes tests
	$(BIN)/ruff format --check cli schemes tests
	$(BIN)/pytest -q

golden: $(STAMP) ## regenerate golden outputs that differ (review the diff!)
	$(BIN)/pytest -q tests/test_golden.py tests/test_figures.py --regen-golden || true
	git status --short fixtures

lint: $(STAMP) ## ruff lint and format check
	$(BIN)/ruff check cli schemes tests
	$(BIN)/ruff format --check cli schemes tests

format: $(STAMP) ## apply ruff's fixes and formatting
	$(BIN)/ruff check --fix cli schemes tests
	$(BIN)/ruff format cli schemes tests

bench: $(STAMP) ## benchmarks (not part of the tests)
	$(BIN)/python tests/bench/bench.py

bench-sketch: $(STAMP) ## smooth vs scipy splprep and Paper.js simplify on noisy strokes (docs/smooth.md)
	@if command -v node >/dev/null && [ ! -d tests/bench/node/node_modules/paper ]; then \
		mkdir -p tests/bench/node && cd tests/bench/node && npm install --no-audit --no-fund --silent paper; fi
	$(BIN)/python tests/bench/sketch.py

SMOOTH_TOLERANCE := 3

figures-smooth: $(STAMP) ## the bundled sketch before and after `circlesub smooth` (docs/smooth.md)
	mkdir -p $(FIGURES)
	$(BIN)/circlesub refine $(SKETCH)/input.svg --depth 0 --precision 3 -o $(FIGURES)/smooth-before.svg
	$(BIN)/circlesub smooth $(SKETCH)/input.svg --tolerance $(SMOOTH_TOLERANCE) --precision 3 \
		--verbose -o $(FIGURES)/smooth-after.svg
	$(BIN)/python tests/browser.py $(FIGURES)/smooth-before.svg $(FIGURES)/smooth-after.svg

fuzz: $(STAMP) ## property/fuzz tests with many more examples
	CIRCLESUB_FUZZ=1 $(BIN)/pytest -q -m hypothesis tests  # every @given test (a marker of hypothesis' plugin)

readme: $(STAMP) ## regenerate the README's generated blocks (schemes, config keys, --help)
	$(BIN)/python tests/tools/readme.py

clean: ## remove the virtual environment and generated files
	rm -rf $(VENV) out .pytest_cache .hypothesis .ruff_cache
