# quadfmu — see README.md. `make demo` runs the main job, `make test` every test.

SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
CARGO ?= cargo
FMU_DIR := target/fmu
# The same models as FMI 3.0 FMUs (the same binaries, an FMI 3.0 modelDescription).
FMU3_DIR := target/fmu3
# The models are registered in models.toml; the packager reads it (after its own build):
# the export crates to build, each model's library in target/dist and its resources.
MODELS := target/release/quadfmu-package models
SSP := $(FMU_DIR)/CircleTracking.ssp
# The seed system in a realistic world: the plant's aerodynamics (RotorPy's Hummingbird
# scaled to this vehicle) in moderate Dryden turbulence (W20 = 15.4 m/s); and flown on the
# Ekf's estimate in light turbulence (W20 = 1 m/s: Table 2's gains leave 0.18 m of offset
# per m/s of steady wind, see docs/sensors.md).
AERO := --set plant.rotor_drag=3e-4 --set plant.rotor_drag_axial=5.9e-4 \
  --set plant.drag_x=0.009 --set plant.drag_y=0.009 --set plant.drag_z=0.018
# The seed circle with propulsion as it is (docs/propulsion.md): the APC 10x4.7 by
# blade-element momentum theory, 920 kV motors under speed-holding ESCs, a 4S 2.2 Ah LiPo;
# the controller given the propeller's hover kb, kd (`quadfmu propeller`).
PROPULSION := --set plant.bemt=true --set plant.electric=true --set plant.battery=true \
  --set plant.rotor_inertia=3e-5 --set plant.motor_time_constant=0.02 \
  --set controller.kb=1.2465e-5 --set controller.kd=1.7729e-7
# The seed circle flown by Betaflight (attitude and rate loops, mixer) with our position
# loop: the bridge starts the SITL `make betaflight` builds (named by its absolute path, so
# the system runs from any directory), a free port base each run.
BETAFLIGHT_SITL := --set flightstack.launch=$(CURDIR)/target/betaflight/betaflight_SITL \
  --set flightstack.eeprom=$(CURDIR)/target/betaflight/eeprom.bin --set flightstack.address=udp:127.0.0.1:0
# SwarmSwap: eight vehicles on a circle of 4 m, each bound for the antipodal point.
SWAP_GOALS := -4 0 1; -2.82843 -2.82843 1; 0 -4 1; 2.82843 -2.82843 1; 4 0 1; 2.82843 2.82843 1; 0 4 1; -2.82843 2.82843 1
SEED_COMPONENTS := trajectory=$(FMU_DIR)/Trajectory.fmu controller=$(FMU_DIR)/CascadedPid.fmu plant=$(FMU_DIR)/Quadrotor.fmu

# What builds the packager and quadfmu: the crate alone (make demo, make fmus); in make
# test, the workspace's bin and test targets, a set rust-test has built with the same
# features, so that cargo reuses those builds rather than compiling the shared
# dependencies again for the crate's own feature set.
TOOLS_BUILD ?= -p packaging
CLI_BUILD ?= -p cli
TEST_BUILD := --workspace --lib --bins --tests
TOOLS_IN_TEST := --workspace --bins --tests

.PHONY: all demo test fmus master python viewer viewer-test browser-deps windows-deps docs check-docs bench lint rust-test python-test system-deps venv clean hover-drop betaflight

all: fmus master viewer

# Debian packages the build needs (libclang for fmi-sys' bindgen, xmllint, venv support),
# installed through apt when missing: tools/system-deps.sh.
system-deps:
	@if ! command -v $(CARGO) >/dev/null; then \
	  echo "error: cargo (Rust >= 1.85) is required; install it with rustup" >&2; exit 1; fi
	@tools/system-deps.sh

venv: $(VENV)/.installed

$(VENV)/.installed: tests/requirements.txt tests/requirements-nodeps.txt | system-deps
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -r tests/requirements.txt
	$(PY) -m pip install -q --disable-pip-version-check --no-deps -r tests/requirements-nodeps.txt
	touch $@

# The Linux libraries against glibc 2.17 (zig through cargo-zigbuild, pip-installed into
# ~/.cache/quadfmu/zigbuild-<digest>; the native build where they cannot be had): tools/linux.sh.
fmus: system-deps
	$(CARGO) build --release $(TOOLS_BUILD)
	CARGO=$(CARGO) tools/linux.sh $$($(MODELS) --cargo)
	windows=$$(CARGO=$(CARGO) tools/windows.sh $$($(MODELS) --cargo)) && \
	  target/release/quadfmu-package fmu --registry target/dist --out $(FMU_DIR) --fmi3 $(FMU3_DIR) $$windows
	target/release/quadfmu-package ssp $(SSP) --name CircleTracking --start 0 --stop 10 --step 0.001 $(SEED_COMPONENTS)
	target/release/quadfmu-package ssp $(FMU3_DIR)/CircleTracking.ssp --name CircleTracking --start 0 --stop 10 --step 0.001 \
	  trajectory=$(FMU3_DIR)/Trajectory.fmu controller=$(FMU3_DIR)/CascadedPid.fmu plant=$(FMU3_DIR)/Quadrotor.fmu
	target/release/quadfmu-package ssp $(FMU_DIR)/CircleTrackingWind.ssp --name CircleTrackingWind \
	  --start 0 --stop 10 --step 0.001 $(SEED_COMPONENTS) wind=$(FMU_DIR)/Wind.fmu --feed wind=plant $(AERO) --set wind.w20=15.4
	target/release/quadfmu-package ssp $(FMU_DIR)/CircleTrackingPropulsion.ssp --name CircleTrackingPropulsion \
	  --start 0 --stop 10 --step 0.001 $(SEED_COMPONENTS) $(PROPULSION)
	target/release/quadfmu-package ssp $(FMU_DIR)/CircleTrackingSensors.ssp --name CircleTrackingSensors \
	  --start 0 --stop 10 --step 0.001 $(SEED_COMPONENTS) wind=$(FMU_DIR)/Wind.fmu \
	  sensors=$(FMU_DIR)/Sensors.fmu ekf=$(FMU_DIR)/Ekf.fmu \
	  --feed wind=plant --feed sensors=plant --feed controller=ekf $(AERO) --set wind.w20=1
	target/release/quadfmu-package ssp $(FMU_DIR)/FormationWorld.ssp --name FormationWorld \
	  --start 0 --stop 10 --step 0.001 --vehicles 9 --spacing 3 $(SEED_COMPONENTS) \
	  world=$(FMU_DIR)/World.fmu --shared world --set world.world_file=course.toml
	target/release/quadfmu-package ssp $(FMU_DIR)/FormationWorldAvoid.ssp --name FormationWorldAvoid \
	  --start 0 --stop 10 --step 0.001 --vehicles 9 --spacing 3 $(SEED_COMPONENTS) \
	  avoidance=$(FMU_DIR)/Avoidance.fmu --feed controller=avoidance \
	  world=$(FMU_DIR)/World.fmu --shared world --set world.world_file=course.toml
	target/release/quadfmu-package ssp $(FMU_DIR)/SwarmSwap.ssp --name SwarmSwap \
	  --start 0 --stop 20 --step 0.001 --vehicles 8 --circle 4 \
	  swarm=$(FMU_DIR)/Swarm.fmu controller=$(FMU_DIR)/CascadedPid.fmu plant=$(FMU_DIR)/Quadrotor.fmu \
	  downwash=$(FMU_DIR)/Downwash.fmu world=$(FMU_DIR)/World.fmu \
	  --shared swarm --shared downwash --shared world $(AERO) --set 'swarm.goals=$(SWAP_GOALS)'
	target/release/quadfmu-package ssp $(FMU_DIR)/ForestAvoid.ssp --name ForestAvoid \
	  --start 0 --stop 10 --step 0.001 $(SEED_COMPONENTS) \
	  avoidance=$(FMU_DIR)/Avoidance.fmu --feed controller=avoidance \
	  world=$(FMU_DIR)/World.fmu --set world.forest_density=0.1
	target/release/quadfmu-package ssp $(FMU_DIR)/BetaflightCircle.ssp --name BetaflightCircle \
	  --start 0 --stop 10 --step 0.001 $(SEED_COMPONENTS) flightstack=$(FMU_DIR)/FlightStack.fmu \
	  --feed plant=flightstack $(BETAFLIGHT_SITL)
	target/release/quadfmu-package ssp $(FMU3_DIR)/BetaflightCircle.ssp --name BetaflightCircle \
	  --start 0 --stop 10 --step 0.001 trajectory=$(FMU3_DIR)/Trajectory.fmu controller=$(FMU3_DIR)/CascadedPid.fmu \
	  plant=$(FMU3_DIR)/Quadrotor.fmu flightstack=$(FMU3_DIR)/FlightStack.fmu --feed plant=flightstack $(BETAFLIGHT_SITL)

# The command line, target/release/quadfmu. Built after the FMUs and the page, which it
# embeds (the bundled seed scenario, the stock Quadrotor for import, the viewer).
master: fmus viewer
	$(CARGO) build --release $(CLI_BUILD)

# The Python package (python/: maturin + PyO3) from this checkout, into the venv: the FMUs
# and SSPs `make fmus` built, the native master and the Gymnasium environments
# (docs/python.md). pip builds it with maturin in an isolated environment.
python: fmus venv
	$(PY) -m pip install -q --disable-pip-version-check ./python

# The 3D viewer page (TypeScript, three.js, uPlot; built with vite into viewer/web/dist).
viewer: viewer/web/dist/index.html

viewer/web/dist/index.html: viewer/web/package-lock.json viewer/web/index.html viewer/web/vite.config.ts $(wildcard viewer/web/src/*)
	cd viewer/web && npm ci --no-audit --no-fund --loglevel=error && npm run build

# Debian's chromium for the browser tests (never a downloaded browser).
browser-deps:
	@tools/system-deps.sh --browser

# Unit tests of the page's TypeScript, then the browser tests (replay, live).
viewer-test: viewer fmus master venv browser-deps
	cd viewer/web && npm test --silent
	node --test --test-timeout=300000 viewer/web/tests/browser/

docs: fmus
	target/release/quadfmu-package docs --registry target/dist --out docs/variables

# The variable reference in docs/ must be what the variable tables generate now.
check-docs: fmus
	@tmp=$$(mktemp -d) && target/release/quadfmu-package docs --registry target/dist --out $$tmp >/dev/null && \
	  if ! diff -r $$tmp docs/variables; then echo "docs/variables is stale: run make docs" >&2; rm -rf $$tmp; exit 1; fi; \
	  rm -rf $$tmp

demo: fmus master viewer venv betaflight
	$(PY) -m evaluation.seed_scenario $(SSP)
	@echo
	@echo "The same system in the native master: target/release/quadfmu run"
	target/release/quadfmu run $(SSP)
	@echo
	@echo "The same scenario with aerodynamics and wind, and flown on the Ekf's estimate: python -m evaluation.world"
	$(PY) -m evaluation.world $(FMU_DIR)
	@echo
	@echo "Nine vehicles among obstacles, with a World that reports collisions: target/release/quadfmu run $(FMU_DIR)/FormationWorld.ssp"
	target/release/quadfmu run $(FMU_DIR)/FormationWorld.ssp --output-interval 0.01 --quiet
	@echo
	@echo "The same nine, each with an Avoidance filter (control barrier function): no collision: target/release/quadfmu run $(FMU_DIR)/FormationWorldAvoid.ssp"
	target/release/quadfmu run $(FMU_DIR)/FormationWorldAvoid.ssp --output-interval 0.01 --quiet
	@echo
	@echo "Eight vehicles swap places across a circle through one Swarm (ORCA): target/release/quadfmu run $(FMU_DIR)/SwarmSwap.ssp"
	target/release/quadfmu run $(FMU_DIR)/SwarmSwap.ssp --output-interval 0.01 --quiet
	@echo
	@echo "Betaflight SITL in the loop (its attitude and rate loops and mixer, our position loop): target/release/quadfmu run $(FMU_DIR)/BetaflightCircle.ssp"
	target/release/quadfmu run $(FMU_DIR)/BetaflightCircle.ssp --out results/BetaflightCircle.csv
	@echo
	@echo "Six controllers, four trajectories, three plant conditions: target/release/quadfmu compare"
	target/release/quadfmu compare --quiet
	@echo
	@echo "Watch it fly: target/release/quadfmu view results/CircleTracking.csv  (then open the URL it prints)"
	@echo "           or: target/release/quadfmu view results/FormationWorld.csv"

hover-drop: fmus venv
	$(PY) examples/hover_and_drop.py $(FMU_DIR)/Quadrotor.fmu

lint: system-deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --workspace --all-targets -- -D warnings

# Every crate's unit and integration tests; not doc-tests (the crates have no examples in
# their docs, and a rustdoc pass per crate costs CI a minute for nothing).
rust-test: system-deps
	$(CARGO) test --release $(TEST_BUILD)

# wine, for the test that runs the FMUs' Windows DLLs (optional: skipped without it).
windows-deps:
	@tools/system-deps.sh --windows

# One pytest worker per core (pytest-xdist); a file's tests stay in one worker, which
# keeps its module fixtures (a flight, a built FMU) shared as before.
python-test: fmus master venv python windows-deps betaflight
	$(PY) -m pytest -q -n auto --dist loadfile --durations=40 tests

# The downloads the Python and browser tests need (the venv's packages, chromium, wine,
# Betaflight's source, built into its SITL) go
# on beside the Rust builds and tests, which need none of them; the first system-deps runs
# alone, so that only one apt runs at a time. Their log is printed when the builds are done.
# The folders of the page and of the FMUs, which quadfmu embeds, exist (empty) before the
# first build: a missing one would rerun the viewer's and the command line's build scripts
# at every build, relinking quadfmu and its tests each time. check-docs makes the FMUs:
# python-test takes them as made (-o fmus) rather than packaging them again, which would
# relink quadfmu once more.
PREP_LOG := target/test-prep.log

test: system-deps
	@mkdir -p target viewer/web/dist $(FMU_DIR); \
	  $(MAKE) --no-print-directory venv browser-deps windows-deps betaflight >$(PREP_LOG) 2>&1 & prep=$$!; \
	  $(MAKE) --no-print-directory lint rust-test check-docs TOOLS_BUILD="$(TOOLS_IN_TEST)"; built=$$?; \
	  wait $$prep; prepared=$$?; cat $(PREP_LOG); \
	  if [ $$prepared -ne 0 ]; then echo "make test: installing the test tools failed (above)" >&2; exit 1; fi; \
	  if [ $$built -ne 0 ]; then exit $$built; fi; \
	  $(MAKE) --no-print-directory -o fmus python-test viewer-test TOOLS_BUILD="$(TOOLS_IN_TEST)" CLI_BUILD="$(TOOLS_IN_TEST)"

bench: fmus master venv
	$(CARGO) bench -p quadrotor-fmu
	$(CARGO) bench -p mpc
	target/release/quadfmu bench $(SSP)

clean:
	$(CARGO) clean
	rm -rf $(VENV) results

# Betaflight 4.6 SITL with the lockstep patch, configured (target/betaflight): tools/betaflight.sh.
betaflight:
	tools/betaflight.sh
