# cranepy — `make help` lists the targets.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out/paper
# `make smoke-wheel`: a fresh venv for the wheel, and a PATH without ~/.cargo/bin (no cargo, no rustc).
WHEEL_VENV := out/wheel-venv
WHEEL_PATH := $(abspath $(WHEEL_VENV))/bin:/usr/bin:/bin
# The FMU binary (fmu/, no Python in it), where cranepy.export_fmu and the wheel take it from.
FMU_BIN := python/cranepy/_fmu/binaries/linux64/cranepy.so

.PHONY: help setup fmu run test test-rust test-python wheel smoke-wheel bench bench-quick lint docs clean

# A help text may name $(OUT): it is printed with its value.
help:  ## this list
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' -v out='$(OUT)' \
		'{ t = $$2; while ((i = index(t, "$$(OUT)")) > 0) t = substr(t, 1, i - 1) out substr(t, i + 6); \
		   printf "  make %-12s %s\n", $$1, t }'

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

setup: $(BIN)/python fmu  ## create .venv and build/install cranepy with its test and docs dependencies
	$(BIN)/pip install --quiet -e '.[test,docs]'

fmu:  ## the FMU binary (cargo, release, no Python) into python/cranepy/_fmu/binaries/linux64/
	cargo build --release -p cranepy-fmu
	mkdir -p $(dir $(FMU_BIN))
	cp target/release/libcranepy_fmu.so $(FMU_BIN)

run: setup  ## set up, then run the paper's computation with its figures into $(OUT)
	$(BIN)/cranepy run paper --out $(OUT) --force

test: setup test-rust test-python  ## every test: Rust (cargo test) and Python (pytest)

test-rust:  ## pure-Rust unit and integration tests (no Python needed), the engine's and the FMU's
	cargo test --release
	cargo test --release -p cranepy-fmu

test-python:  ## pytest with hypothesis (HYPOTHESIS_PROFILE=ci|thorough, default ci)
	$(BIN)/python -m pytest -q

wheel: setup  ## build the abi3 wheel (one for every Python >= 3.11, with the FMU binary) into dist/ (maturin, release)
	rm -f dist/cranepy-*.whl
	$(BIN)/maturin build --release --out dist

smoke-wheel: wheel  ## install the wheel into a fresh out/wheel-venv, no Rust on PATH; smoke-test it there
	rm -rf $(WHEEL_VENV)
	$(PY) -m venv $(WHEEL_VENV)
	@env PATH=$(WHEEL_PATH) sh -c '! command -v cargo && ! command -v rustc' \
		|| { echo "cargo or rustc found on $(WHEEL_PATH)" >&2; exit 1; }
	env PATH=$(WHEEL_PATH) $(WHEEL_VENV)/bin/pip install --quiet --disable-pip-version-check \
		--only-binary :all: dist/cranepy-*.whl
	env PATH=$(WHEEL_PATH) $(WHEEL_VENV)/bin/python -I .ci/smoke_wheel.py

bench: setup  ## criterion benchmarks, then the comparison with MuJoCo and SciPy (needs '.[bench]')
	cargo bench
	$(BIN)/python benches/compare.py

bench-quick:  ## the short variant: every criterion bench once, briefly (CI)
	CRANEPY_BENCH_QUICK=1 cargo bench --bench engine --bench growth -- --warm-up-time 0.1 --measurement-time 0.3

lint: setup  ## rustfmt, clippy (pure Rust and with the Python bindings), ruff and mypy on python/cranepy
	cargo fmt --all --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy -p cranepy-fmu --all-targets -- -D warnings
	cargo clippy --features python -- -D warnings
	$(BIN)/ruff check python/cranepy
	$(BIN)/mypy

docs: setup  ## the reference site into site/ (docs/gen_pages.py, mkdocs build --strict); open site/index.html
	$(BIN)/python docs/gen_pages.py
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

clean:  ## remove build products and the venvs
	rm -rf target $(VENV) out dist site docs/generated $(FMU_BIN)
