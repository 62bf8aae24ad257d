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

.PHONY: help setup setup-run fmu run test test-rust test-python wheel smoke-wheel bench bench-quick lint docs clean

# A help text may name $(OUT): it is printed with its value.
help:  ## this list
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' -v out='$(OUT)' \
		'{ t = $$2; while ((i = index(t, "$$(OUT)")) > 0) t = substr(t, 1, i - 1) out substr(t, i + 6); \
		   printf "  make %-12s %s\n", $$1, t }'

# Each step says what it does first: a cold build of the extension takes minutes in silence.
$(BIN)/python:
	@echo '==> creating the virtual environment $(VENV) ($(PY) -m venv)'
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

# The install is redone only when what it builds from changed (the stamps in .venv): a Rust or
# build change rebuilds the extension; the Python sources are installed editable.
BUILD_INPUTS := $(shell find rust/src -name '*.rs') Cargo.toml Cargo.lock pyproject.toml
RUN_STAMP := $(VENV)/.installed-run
DEV_STAMP := $(VENV)/.installed-dev

# What `make run` needs: cranepy and its dependencies (numpy, polars, matplotlib, tqdm, scipy),
# none of the test or docs tools.
setup-run: $(RUN_STAMP)  ## create .venv and build/install cranepy with what a run needs (no test or docs tools)

$(RUN_STAMP): $(BIN)/python $(BUILD_INPUTS)
	@echo '==> building the Rust extension (cargo, release) and installing cranepy into $(VENV)'
	@echo '    (the first build compiles the engine and its dependencies: minutes; pip shows nothing meanwhile)'
	$(BIN)/pip install --quiet -e .
	@touch $@

setup: $(DEV_STAMP) fmu  ## create .venv and build/install cranepy with its test and docs dependencies

$(DEV_STAMP): $(BIN)/python $(BUILD_INPUTS)
	@echo '==> building the Rust extension (cargo, release) and installing cranepy with the test and docs tools into $(VENV)'
	@echo '    (the first build compiles the engine and its dependencies: minutes; pip shows nothing meanwhile)'
	$(BIN)/pip install --quiet -e '.[test,docs]'
	@touch $@ $(RUN_STAMP)

fmu:  ## the FMU binary (cargo, release, no Python) into python/cranepy/_fmu/binaries/linux64/
	@echo '==> building the FMU binary (cargo, release, the engine without Python) into $(dir $(FMU_BIN))'
	cargo build --release -p cranepy-fmu
	mkdir -p $(dir $(FMU_BIN))
	cp target/release/libcranepy_fmu.so $(FMU_BIN)

run: setup-run  ## set up, then run the paper's computation with its figures into $(OUT)
	@echo '==> running the paper'"'"'s computation (cranepy run paper) into $(OUT)'
	$(BIN)/cranepy run paper --out $(OUT) --force
	@echo '==> done: tables and figures in $(OUT)'

test: setup test-rust test-python  ## every test: Rust (cargo test) and Python (pytest)

# maturin builds the library with the `python` feature (PyO3) as a cdylib; `cargo test` builds it
# without, so the crate and its dependencies (other feature sets: dev-dependencies, no PyO3) are
# compiled a second time.
test-rust:  ## pure-Rust tests (no Python needed): the engine's and the FMU's in release, the unit tests in debug too
	@echo '==> cargo test --release: a second release build, of the pure-Rust crate and its tests (without the'
	@echo '    python feature, so it does not reuse the extension just built; the first time about a minute or two)'
	cargo test --release
	cargo test --release -p cranepy-fmu
	@echo '==> cargo test --lib: the unit tests once more in a debug build, where the debug_assert!s run'
	cargo test --lib

test-python:  ## pytest with hypothesis (HYPOTHESIS_PROFILE=ci|thorough, default ci)
	@echo '==> pytest: the Python tests'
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
