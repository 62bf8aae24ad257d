# cranepy — `make help` lists the targets.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out/paper

.PHONY: help setup run test test-rust test-python bench bench-quick lint clean

# A help text may name $(OUT): it is printed with its value.
help:  ## this list
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' -v out='$(OUT)' \
		'{ t = $$2; while ((i = index(t, "$$(OUT)")) > 0) t = substr(t, 1, i - 1) out substr(t, i + 6); \
		   printf "  make %-12s %s\n", $$1, t }'

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

setup: $(BIN)/python  ## create .venv and build/install cranepy with its test dependencies
	$(BIN)/pip install --quiet -e '.[test]'

run: setup  ## set up, then run the paper's computation with its figures into $(OUT)
	$(BIN)/cranepy run paper --out $(OUT) --force

test: setup test-rust test-python  ## every test: Rust (cargo test) and Python (pytest)

test-rust:  ## pure-Rust unit and integration tests (no Python needed)
	cargo test --release

test-python:  ## pytest with hypothesis (HYPOTHESIS_PROFILE=ci|thorough, default ci)
	$(BIN)/python -m pytest -q

bench: setup  ## criterion benchmarks, then the comparison with MuJoCo and SciPy (needs '.[bench]')
	cargo bench
	$(BIN)/python benches/compare.py

bench-quick:  ## the short variant: every criterion bench once, briefly (CI)
	CRANEPY_BENCH_QUICK=1 cargo bench --bench engine --bench growth -- --warm-up-time 0.1 --measurement-time 0.3

lint: setup  ## rustfmt, clippy (pure Rust and with the Python bindings), ruff and mypy on python/cranepy
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --features python -- -D warnings
	$(BIN)/ruff check python/cranepy
	$(BIN)/mypy

clean:  ## remove build products and the venv
	rm -rf target $(VENV) out
