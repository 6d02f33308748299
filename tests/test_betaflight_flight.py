"""Betaflight SITL flying the plant through FlightStack.fmu: the seed circle with
Betaflight's attitude and rate loops and mixer (BetaflightCircle.ssp) in `quadfmu run` and
in fmpy's own loop, lockstep runs bit-identical, arming and disarming on the switch, a
stack that never answers and one that dies mid-run."""

import json
import os
import pathlib
import subprocess
import time

import pytest

from conftest import ROOT, packaged, sitl_port_offset
from fmi_helpers import Fmu, expect_error, in_initialization

SITL = ROOT / "target" / "betaflight" / "betaflight_SITL"
EEPROM = ROOT / "target" / "betaflight" / "eeprom.bin"
STEP = 1e-3


@pytest.fixture(scope="module", autouse=True)
def built():
    if not (SITL.exists() and EEPROM.exists()):
        pytest.fail(f"{SITL} is missing: run `make betaflight` (or `make test`) first")


@pytest.fixture(scope="module")
def circle():
    return packaged("BetaflightCircle", ".ssp")


def run_native(quadfmu_bin, ssp, out, *extra):
    return subprocess.run([str(quadfmu_bin), "run", str(ssp), "--out", str(out), *extra],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)


@pytest.fixture(scope="module")
def two_native_runs(quadfmu_bin, circle, tmp_path_factory):
    d = tmp_path_factory.mktemp("betaflight")
    runs = []
    for k in range(2):
        out = d / f"run{k}.csv"
        started = time.perf_counter()
        r = run_native(quadfmu_bin, circle, out)
        wall = time.perf_counter() - started
        assert r.returncode == 0, r.stderr
        runs.append((out, r, wall))
    return runs


def test_the_seed_circle_flown_by_betaflight_in_quadfmu_run(two_native_runs):
    out, r, wall = two_native_runs[0]
    metrics = json.loads(out.with_suffix(".metrics.json").read_text())["vehicles"][0]
    print(f"\nBetaflight circle in quadfmu run: {metrics}; 10 s simulated in {wall:.2f} s wall "
          f"({10 / wall:.1f}x real time)")
    for axis in "xyz":
        assert metrics[f"rms_{axis}"] <= 0.10, (axis, metrics)
    # Armed when the pilot raised the switch, and flying from then on.
    import csv
    rows = list(csv.DictReader(out.open()))
    armed = next(float(r["time"]) for r in rows if r["flightstack.armed"] in ("1", "1.0", "true"))
    assert 1.5 <= armed <= 1.51, armed


def test_two_lockstep_runs_are_bit_identical(two_native_runs):
    (a, _, _), (b, _, _) = two_native_runs
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("master", ["fmpy_ssp"])
def test_the_seed_circle_flown_by_betaflight_in_fmpy(circle, master):
    """fmpy's own SSP loop (Jacobi). (OMSimulator flies it too, equal to quadfmu run row for
    row: tests/test_independent_tools.py; libcosim flies it as fmpy does.)"""
    from evaluation import masters, metrics

    run = getattr(masters, master)(str(circle))
    m = metrics.tracking_metrics(run)
    print(f"\nBetaflight circle in {master}: {m}")
    for axis in "xyz":
        assert m[f"rms_{axis}"] <= 0.10, (axis, m)


@pytest.fixture(scope="module")
def fmu():
    f = Fmu(packaged("FlightStack"))
    yield f
    f.close()


HOVER_STATE = {"specific_force_z": 9.81, "q_w": 1.0}


def hold(fmu, **extra):
    """The bridge with Betaflight started, sticks from the inputs, the vehicle held level."""
    s, log = in_initialization(fmu, logging_on=True)
    fmu.set(s, {"launch": str(SITL), "eeprom": str(EEPROM), "address": "udp:127.0.0.1:0",
                "pilot": False, "timeout": 30.0, **HOVER_STATE, **extra})
    s.exitInitializationMode()
    return s, log


def test_arming_and_disarming_on_the_switch(fmu):
    s, log = hold(fmu)
    vr = fmu.vr
    rows = []
    try:
        for k in range(4000):
            t = k * STEP
            # Throttle up once armed; the switch lowered from 3 s on.
            s.setReal([vr["throttle_stick"]], [0.3 if t >= 2.0 else 0.0])
            s.setBoolean([vr["disarm"]], [t >= 3.0])
            s.doStep(t, STEP)
            armed = s.getBoolean([vr["armed"]])[0]
            motors = s.getReal([vr[f"motor[{i}]"] for i in range(1, 5)])
            rows.append((t + STEP, armed, motors, s.getInteger([vr["rc_arm"]])[0]))
    finally:
        s.terminate()
        s.freeInstance()
    at = lambda t: rows[round(t / STEP) - 1]
    # Disarmed, motors exactly 0, until the switch goes up at 1.5 s.
    assert not at(1.4)[1] and at(1.4)[2] == [0.0] * 4 and at(1.4)[3] == 1000
    armed_at = next(t for t, armed, _, _ in rows if armed)
    assert 1.5 <= armed_at <= 1.6, armed_at
    # Armed at idle (5.5 %), then at about 0.30 of full output with the throttle at 0.3
    # of its travel (1300 us).
    assert all(0.03 < u < 0.08 for u in at(1.9)[2]), at(1.9)
    assert all(0.25 < u < 0.35 for u in at(2.9)[2]), at(2.9)
    # The switch down: disarmed, every motor 0.
    assert not at(3.2)[1] and at(3.2)[2] == [0.0] * 4 and at(3.2)[3] == 1000
    assert "Betaflight armed at t = 1.5" in log.text() and "Betaflight disarmed at t = 3.0" in log.text(), log.text()


def free_port_base():
    """A SITL port base (9000 + offset) whose ports are all free now."""
    return 9000 + sitl_port_offset()


def test_a_stack_that_never_answers_is_a_clear_error_within_the_timeout(fmu):
    # No SITL on this port base and none to start: the step fails after the timeout.
    s, log = in_initialization(fmu)
    fmu.set(s, {"address": f"udp:127.0.0.1:{free_port_base()}", "timeout": 0.5})
    s.exitInitializationMode()
    try:
        expect_error(lambda: s.doStep(0.0, STEP), log,
                     "Betaflight's motor packet for t = 0.001000 s did not come within the timeout (0.500 s)")
    finally:
        s.freeInstance()


def sitl_children():
    """The SITL processes this test process started (through the bridge)."""
    me = os.getpid()
    found = []
    for d in pathlib.Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            exe = os.readlink(d / "exe")
        except OSError:
            continue
        if ppid == me and exe.endswith("betaflight_SITL"):
            found.append(int(d.name))
    return found


def test_a_stack_that_dies_mid_run_ends_the_step_with_why(fmu):
    s, log = hold(fmu)
    try:
        for k in range(500):
            s.doStep(k * STEP, STEP)
        pids = sitl_children()
        assert len(pids) == 1, pids
        os.kill(pids[0], 9)
        expect_error(lambda: [s.doStep(k * STEP, STEP) for k in range(500, 10_000)], log,
                     f"Betaflight SITL (pid {pids[0]}) stopped (signal: 9")
    finally:
        s.freeInstance()
    # The bridge's SITL is gone with the instance.
    assert sitl_children() == []


def test_quadfmu_run_keeps_the_results_so_far_when_the_stack_dies(quadfmu_bin, circle, tmp_path):
    """A SITL that dies 0.3 s (wall) after it starts: the run ends with the rows so far and
    the reason (whenever in the run that falls)."""
    wrapper = tmp_path / "dying-sitl"
    wrapper.write_text(f'#!/bin/sh\n"{SITL}" "$@" &\npid=$!\nsleep 0.3\nkill -9 $pid\nwait $pid\n')
    wrapper.chmod(0o755)
    out = tmp_path / "dies.csv"
    r = run_native(quadfmu_bin, circle, out, "--stop", "600", "--set", f"flightstack.launch={wrapper}")
    assert r.returncode == 1, r.stderr
    assert "Betaflight SITL (pid" in r.stderr and "stopped" in r.stderr, r.stderr
    assert f"results up to the failure are in {out}" in r.stderr
    rows = out.read_text().strip().splitlines()
    assert len(rows) >= 2  # the header and at least the initial sample


def test_the_fmu_state_cannot_be_saved(fmu):
    """The stack's state lives outside the FMU: canGetAndSetFMUstate is false and a get is
    refused with the reason, in Co-Simulation and Model Exchange."""
    from fmpy import read_model_description

    md = read_model_description(fmu.path)
    assert not md.coSimulation.canGetAndSetFMUstate and not md.coSimulation.canSerializeFMUstate
    assert not md.modelExchange.canGetAndSetFMUstate and not md.modelExchange.canSerializeFMUstate
    s, log = in_initialization(fmu)
    try:
        expect_error(s.getFMUstate, log, "FlightStack cannot save or restore its FMU state (canGetAndSetFMUstate = false)")
    finally:
        s.freeInstance()
