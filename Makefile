# quadfmu — see README.md. `make demo` runs the main job, `make test` every test.

SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
CARGO ?= cargo
FMU_DIR := target/fmu
# Model libraries (crate output name) packaged into FMUs.
MODEL_LIBS := target/release/libquadrotor_fmu.so target/release/libcascaded_pid_fmu.so target/release/libtrajectory_fmu.so
FMUS := $(FMU_DIR)/Quadrotor.fmu $(FMU_DIR)/CascadedPid.fmu $(FMU_DIR)/Trajectory.fmu

.PHONY: all demo test fmus docs bench lint rust-test python-test system-deps venv clean

all: fmus

# Debian packages the build needs: libclang for fmi-sys' bindgen, venv support for Python.
system-deps:
	@if ! command -v $(CARGO) >/dev/null; then \
	  echo "error: cargo (Rust >= 1.85) is required; install it with rustup" >&2; exit 1; fi
	@missing=""; \
	  ls /usr/lib/llvm-*/lib/libclang*.so* >/dev/null 2>&1 || missing="$$missing libclang-dev"; \
	  python3 -c 'import venv, ensurepip' 2>/dev/null || missing="$$missing python3-venv"; \
	  if [ -n "$$missing" ]; then \
	    if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	      echo "installing:$$missing"; \
	      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	    else echo "error: please install:$$missing" >&2; exit 1; fi; \
	  fi

venv: $(VENV)/.installed

$(VENV)/.installed: tests/requirements.txt | system-deps
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -r tests/requirements.txt
	touch $@

fmus: system-deps
	$(CARGO) build --release -p quadrotor-fmu -p cascaded-pid-fmu -p trajectory-fmu -p packaging
	target/release/quadfmu-package fmu $(MODEL_LIBS) --out $(FMU_DIR)

docs: fmus
	target/release/quadfmu-package docs $(MODEL_LIBS) --out docs/variables

demo: fmus venv
	$(PY) examples/hover_and_drop.py $(FMU_DIR)/Quadrotor.fmu

lint: system-deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --workspace --all-targets -- -D warnings

rust-test: system-deps
	$(CARGO) test --release --workspace

python-test: fmus venv
	$(PY) -m pytest -q tests

test: lint rust-test python-test

bench: system-deps
	$(CARGO) bench -p quadrotor-fmu

clean:
	$(CARGO) clean
	rm -rf $(VENV) results
