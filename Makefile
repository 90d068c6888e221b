# anisoterrain: `make demo` and `make test` set everything up on a fresh machine.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
PYTHON ?= python3
STAMP := $(VENV)/.deps-stamp
DEMO_OUT ?= demo-output

.PHONY: demo test test-rust test-python build venv lint lint-rust bench clean docs docs-expensive docs-reproduction

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "maturin>=1.8,<2"
	touch $(STAMP)

venv: $(STAMP)

# Build the Rust extension in release mode and install the package (with its test and dask
# extras) into the virtual environment.
build: $(STAMP)
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --quiet --release --extras test

test: build test-rust test-python

test-rust:
	cargo test --workspace --release --quiet

test-python: build
	$(PY) -m pytest -q tests

# The main job: a short reproduction of the paper's experiments, then where to look.
demo: build
	$(VENV)/bin/anisoterrain reproduce --out $(DEMO_OUT) --seeds 4 --size 513 --force

# The measured numbers of README.md and docs/*.md (docs/generate_numbers.py): the cheap ones
# (seconds) measured again, then every page filled from docs/data/*.json.
docs: build
	$(PY) docs/generate_numbers.py

# The same with the expensive ones (timings, minutes): they record the date and machine.
docs-expensive: build
	$(PY) docs/generate_numbers.py --expensive

# The committed reproduction, at the paper's settings.
docs-reproduction: build
	$(VENV)/bin/anisoterrain reproduce --out docs/paper-reproduction --force

lint: lint-rust

lint-rust:
	cargo fmt --all -- --check
	cargo clippy --workspace --release -- -D warnings

bench: build
	for b in benchmarks/bench_*.py; do $(PY) $$b; done

clean:
	rm -rf $(VENV) target $(DEMO_OUT)
