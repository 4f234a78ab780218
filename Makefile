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
BENCH_STAMP := $(VENV)/.installed-bench
DEMO_OUT := out/demo
FIGURES := docs/figures
TYPECHECK := $(VENV)/typecheck

.PHONY: help install demo figures figures-smooth test check golden lint typecheck format bench bench-sketch bench-families fuzz readme corpus hostile clean

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,dxf,vpype]'
	touch $@

# scipy (the bench extra) for make bench: circlesub and its tests never import it (vpype,
# which the vpype extra installs for tests/plugins, does).
$(BENCH_STAMP): $(STAMP)
	$(BIN)/pip install --quiet -e '.[dev,dxf,vpype,bench]'
	touch $@

install: $(STAMP) ## create .venv and install circlesub with its test tools

SKETCH := fixtures/sketch-demo

demo: $(STAMP) ## refine the bundled sketch (SVG + curvature CSV), and smooth it, into out/demo/
	mkdir -p $(DEMO_OUT)
	$(BIN)/circlesub refine $(SKETCH)/input.svg -c $(SKETCH)/config.yaml --verbose \
		-o $(DEMO_OUT)/sketch.svg --curvature $(DEMO_OUT)/sketch-curvature.csv
	$(BIN)/circlesub smooth $(SKETCH)/input.svg --tolerance $(SMOOTH_TOLERANCE) --verbose \
		-o $(DEMO_OUT)/sketch-smooth.svg
	@echo "wrote $(DEMO_OUT)/sketch.svg, $(DEMO_OUT)/sketch-curvature.csv and $(DEMO_OUT)/sketch-smooth.svg"

figures: $(STAMP) figures-smooth ## regenerate docs/figures/, the pictures of README.md and docs/ (PNGs too, with chromium)
	mkdir -p $(FIGURES)
	@# docs/sketch.md's two pictures: the sketch refined as it is, then with simplify,
	@# depth auto and cubic paths (the demo config), each over the input drawn in grey.
	@# compare.svg: README.md and docs/commands.md; comb.svg, plot.svg: docs/commands.md.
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
	$(BIN)/python -m tests.helpers.browser $(FIGURES)/compare.svg $(FIGURES)/comb.svg $(FIGURES)/plot.svg \
		$(FIGURES)/sketch-before.svg $(FIGURES)/sketch-after.svg

# make test leaves out the tests marked slow (the golden runs under other CPU settings,
# pre-commit's installs, the later cases of a sweep: tests/helpers/profiles.py, the
# docs' tables fitted again: tests/cli/test_smooth_page.py) and runs
# a third of hypothesis's examples (its quick profile). make check runs them all.
test: PYTEST_MARK := -m "not slow"
test: export CIRCLESUB_QUICK := 1
check: PYTEST_MARK :=
# Python's bytecode cache on where the environment turns it off (these machines set
# PYTHONDONTWRITEBYTECODE=1): the tests start circlesub in a few hundred subprocesses,
# each compiling the package afresh without it. A fresh clone's make test, twice each:
# 83 and 81 s wall without the cache, 73 (writing it) and 64 s with it.
test check: export PYTHONDONTWRITEBYTECODE :=
test: $(STAMP) ## lint, type check and the tests but the slow ones (under a minute)
check: $(STAMP) ## lint, type check and every test, the slow ones too: what CI runs
test check:
	$(BIN)/ruff check cli schemes tests
	$(BIN)/ruff format --check cli schemes tests
	@# The tests run on every core (pytest-xdist); a fresh clone's type check (mypy,
	@# some 6 s of CPU) runs beside them, and its report is shown after theirs.
	$(MAKE) --no-print-directory typecheck >$(VENV)/typecheck.log 2>&1 & typecheck=$$!; \
	$(BIN)/pytest -q -n auto $(PYTEST_MARK) && tests=0 || tests=$$?; \
	wait $$typecheck && types=0 || types=$$?; \
	cat $(VENV)/typecheck.log; \
	exit $$(( tests ? tests : types ))

golden: $(STAMP) ## regenerate golden outputs that differ (review the diff!)
	$(BIN)/pytest -q tests/golden/test_golden.py tests/golden/test_figures.py tests/cli/test_bad_inputs.py \
		tests/io/test_dxf.py::test_golden_files tests/io/test_dxf.py::test_smooth_dxf_keeps_its_tolerance \
		"tests/golden/test_cross_cpu.py::test_every_golden_output_is_the_same_bytes[plain]" \
		tests/plugins/test_vpype.py::test_golden \
		--regen-golden || true
	git status --short fixtures

lint: $(STAMP) ## ruff lint and format check, mypy over cli/ and schemes/
	$(BIN)/ruff check cli schemes tests
	$(BIN)/ruff format --check cli schemes tests
	$(MAKE) --no-print-directory typecheck

typecheck: $(STAMP) ## mypy over cli/ and schemes/ (part of lint and test)
	@# mypy cannot follow pyproject's package-dir mapping: check the package as it installs,
	@# circlesub = cli/ with circlesub.schemes = schemes/, through a tree of links.
	rm -rf $(TYPECHECK) && mkdir -p $(TYPECHECK)/circlesub
	ln -s $(CURDIR)/cli/* $(TYPECHECK)/circlesub/
	ln -s $(CURDIR)/schemes $(TYPECHECK)/circlesub/schemes
	MYPYPATH=$(TYPECHECK) $(BIN)/mypy | sed -e 's|^$(TYPECHECK)/circlesub/schemes/|schemes/|' \
		-e 's|^$(TYPECHECK)/circlesub/|cli/|'

format: $(STAMP) ## apply ruff's fixes and formatting
	$(BIN)/ruff check --fix cli schemes tests
	$(BIN)/ruff format cli schemes tests

bench: $(BENCH_STAMP) ## benchmarks (not part of the tests)
	$(BIN)/python tests/bench/bench.py
	$(BIN)/python tests/bench/commands.py

bench-sketch: $(BENCH_STAMP) ## smooth vs scipy splprep and Paper.js simplify on noisy strokes (docs/smooth.md)
	@if command -v node >/dev/null && [ ! -d tests/bench/node/node_modules/paper ]; then \
		mkdir -p tests/bench/node && cd tests/bench/node && npm install --no-audit --no-fund --silent paper; fi
	$(BIN)/python tests/bench/sketch.py

bench-families: $(BENCH_STAMP) ## smooth vs scipy and Paper.js on 260 strokes of 13 unseen shape families (docs/smooth.md)
	@if command -v node >/dev/null && [ ! -d tests/bench/node/node_modules/paper ]; then \
		mkdir -p tests/bench/node && cd tests/bench/node && npm install --no-audit --no-fund --silent paper; fi
	$(BIN)/python tests/bench/families.py

SMOOTH_TOLERANCE := 3

figures-smooth: $(STAMP) ## the bundled sketch before and after `circlesub smooth` (docs/smooth.md)
	mkdir -p $(FIGURES)
	$(BIN)/circlesub refine $(SKETCH)/input.svg --depth 0 --precision 3 -o $(FIGURES)/smooth-before.svg
	$(BIN)/circlesub smooth $(SKETCH)/input.svg --tolerance $(SMOOTH_TOLERANCE) --precision 3 \
		--verbose -o $(FIGURES)/smooth-after.svg
	@# docs/smooth.md's choice of tolerance: T = 1, below the pen's jitter, beside T = 3.
	$(BIN)/circlesub smooth $(SKETCH)/input.svg --tolerance 1 --precision 3 \
		--verbose -o $(FIGURES)/smooth-tolerance-1.svg
	$(BIN)/python -m tests.helpers.browser $(FIGURES)/smooth-before.svg $(FIGURES)/smooth-after.svg \
		$(FIGURES)/smooth-tolerance-1.svg

fuzz: $(STAMP) ## property/fuzz tests with many more examples
	CIRCLESUB_FUZZ=1 $(BIN)/pytest -q -n auto -m hypothesis tests  # every @given test (a marker of hypothesis' plugin)

readme: $(STAMP) ## regenerate the generated blocks of docs/*.md (--help, schemes, config keys)
	$(BIN)/python tests/tools/readme.py

corpus: $(STAMP) ## fetch 16 icon sets and drawings (npm, Debian) into corpus/; refine, render and smooth samples; corpus/summary*.md
	$(BIN)/python tests/tools/corpus.py fetch corpus
	$(BIN)/python tests/tools/corpus.py run corpus
	$(BIN)/python tests/tools/corpus.py render corpus
	$(BIN)/python tests/tools/corpus.py smooth corpus

hostile: $(STAMP) ## rerun the hostile corpus of issue 25 (links, pipes, --jobs faults, limits) in out/hostile/, out/hostile/summary.md
	$(BIN)/python tests/tools/hostile.py out/hostile

clean: ## remove the virtual environment and generated files
	rm -rf $(VENV) out .pytest_cache .hypothesis .ruff_cache .mypy_cache
