"""The Quadrotor FMU in independent masters: fmpy (high- and low-level) and libcosim."""

import math
import threading

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmi_helpers import G, HOVER_SPEED, Fmu, expect_error, in_initialization, initialized, run

HOVER = {f"omega_cmd[{i}]": HOVER_SPEED for i in range(1, 5)}
MODES = {"seed": 1, "rigid_body": 2}


@pytest.fixture(scope="module")
def fmu(quadrotor_fmu):
    f = Fmu(quadrotor_fmu)
    yield f
    f.close()


def test_fmpy_validation_reports_nothing(quadrotor_fmu):
    assert validate_fmu(str(quadrotor_fmu)) == []


def test_model_description_interface(fmu):
    names = set(fmu.vr)
    design = {"x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"}
    design |= {f"omega[{i}]" for i in range(1, 5)} | {f"omega_cmd[{i}]" for i in range(1, 5)}
    design |= {"m", "Jx", "Jy", "Jz", "kb", "kd", "l", "g", "dynamics", "motor_time_constant",
               "rotor_inertia", "omega_max", "ground_contact", "max_solver_step",
               "x0", "y0", "z0", "phi0", "theta0", "psi0"}
    assert design <= names, design - names
    outputs = [v.name for v in fmu.md.modelVariables if v.causality == "output"]
    assert [u.variable.name for u in fmu.md.outputs] == outputs
    table1 = {"m": 1.2, "Jx": 0.023, "Jy": 0.023, "Jz": 0.046, "kb": 1.5e-5, "kd": 2.5e-7, "l": 0.25, "g": 9.81}
    for name, value in table1.items():
        assert float(fmu.var[name].start) == value
        assert fmu.var[name].unit, name
    assert fmu.var["dynamics"].start == "2"
    cs = fmu.md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate


@pytest.mark.parametrize("mode", MODES)
def test_fmpy_hover_holds_position(quadrotor_fmu, mode):
    start = dict(HOVER, z0=1.0, x0=0.5, dynamics=MODES[mode])
    r = simulate_fmu(str(quadrotor_fmu), start_values=start, stop_time=10.0, step_size=1e-3,
                     output_interval=0.01, output=["x", "y", "z", "phi", "theta", "psi"])
    assert len(r) > 900
    assert np.max(np.abs(r["x"] - 0.5)) <= 1e-9
    assert np.max(np.abs(r["y"])) <= 1e-9
    assert np.max(np.abs(r["z"] - 1.0)) <= 1e-9
    for a in ("phi", "theta", "psi"):
        assert np.max(np.abs(r[a])) <= 1e-12


@pytest.mark.parametrize("mode", MODES)
def test_fmpy_drop_follows_free_fall(quadrotor_fmu, mode):
    start = {"z0": 10.0, "ground_contact": False, "dynamics": MODES[mode]}
    r = simulate_fmu(str(quadrotor_fmu), start_values=start, stop_time=1.4, step_size=1e-3,
                     output_interval=0.1, output=["z", "vz"])
    t = r["time"]
    assert np.max(np.abs(r["z"] - (10.0 - G * t**2 / 2))) <= 1e-9
    assert np.max(np.abs(r["vz"] + G * t)) <= 1e-9


def test_fmpy_drop_stops_at_the_ground(quadrotor_fmu):
    r = simulate_fmu(str(quadrotor_fmu), start_values={"z0": 1.0}, stop_time=2.0, step_size=1e-3,
                     output_interval=0.01, output=["z", "vz"])
    assert r["z"].min() >= 0.0
    assert r["z"][-1] == 0.0 and r["vz"][-1] == 0.0
    impact = math.sqrt(2 * 1.0 / G)
    before = r["time"] < impact - 0.02
    assert np.all(r["z"][before] > 0)


def libcosim_run(quadrotor_fmu, fmu, start, stop, sample_times):
    """Runs one Quadrotor slave in libcosim; returns z, vz at the sample times."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    step = 1e-3
    ex = CosimExecution.from_step_size(int(step * 1e9))
    index = ex.add_local_slave(CosimLocalSlave(fmu_path=str(quadrotor_fmu), instance_name="quad"))
    for name, value in start.items():
        v = fmu.var[name]
        if v.type == "Real":
            assert ex.real_initial_value(index, v.valueReference, float(value))
        elif v.type == "Boolean":
            assert ex.boolean_initial_value(index, v.valueReference, bool(value))
        else:
            assert ex.integer_initial_value(index, v.valueReference, int(value))
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    vrs = [fmu.vr[n] for n in ("x", "y", "z", "vz")]
    samples = []
    done = 0
    for t in sample_times:
        steps = round(t / step) - done
        assert ex.step(steps)
        done += steps
        samples.append(obs.last_real_values(index, vrs))
    return np.array(samples)


@pytest.mark.parametrize("mode", MODES)
def test_libcosim_hover_and_drop(quadrotor_fmu, fmu, mode):
    times = [1.0, 5.0, 10.0]
    # libcosim ignores Enumeration variables, so the mode is chosen with the Integer twin.
    hover = libcosim_run(quadrotor_fmu, fmu, dict(HOVER, z0=1.0, dynamics_override=MODES[mode]), 10.0, times)
    assert np.max(np.abs(hover[:, 0:2])) <= 1e-9
    assert np.max(np.abs(hover[:, 2] - 1.0)) <= 1e-9
    times = [0.5, 1.0, 1.4]
    drop = libcosim_run(quadrotor_fmu, fmu, {"z0": 10.0, "ground_contact": False, "dynamics_override": MODES[mode]}, 1.4, times)
    t = np.array(times)
    assert np.max(np.abs(drop[:, 2] - (10.0 - G * t**2 / 2))) <= 1e-9
    assert np.max(np.abs(drop[:, 3] + G * t)) <= 1e-9


def test_wrong_guid_fails_instantiation_cleanly(fmu):
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.slave(guid="{00000000-0000-0000-0000-000000000000}")
    # The process is still fine, and the right GUID works.
    s, log = fmu.slave()
    s.freeInstance()


def test_wrong_guid_is_logged(fmu):
    from fmi_helpers import LogCapture
    from fmpy.fmi2 import FMU2Slave

    log = LogCapture()
    s = FMU2Slave(guid="{bad}", unzipDirectory=fmu.dir, modelIdentifier="Quadrotor", instanceName="q")
    with pytest.raises(Exception):
        s.instantiate(callbacks=log.callbacks)
    assert "GUID mismatch" in log.text()
    assert fmu.md.guid in log.text()


def in_state(fmu, state):
    """A fresh instance brought to `state` (Instantiated, InitializationMode, StepComplete,
    Terminated)."""
    s, log = fmu.slave()
    if state == "Instantiated":
        return s, log
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    if state == "InitializationMode":
        return s, log
    s.exitInitializationMode()
    if state == "Terminated":
        s.terminate()
    return s, log


OUT_OF_SEQUENCE = [
    ("Instantiated", lambda s, f: s.doStep(0.0, 1e-3), "fmi2DoStep is not allowed in state Instantiated"),
    ("Instantiated", lambda s, f: s.exitInitializationMode(), "fmi2ExitInitializationMode is not allowed"),
    ("Instantiated", lambda s, f: s.getReal([f.vr["z"]]), "fmi2GetReal is not allowed in state Instantiated"),
    ("Instantiated", lambda s, f: s.terminate(), "fmi2Terminate is not allowed"),
    ("InitializationMode", lambda s, f: s.enterInitializationMode(), "fmi2EnterInitializationMode is not allowed"),
    ("InitializationMode", lambda s, f: s.setupExperiment(startTime=0.0), "fmi2SetupExperiment is not allowed"),
    ("InitializationMode", lambda s, f: s.setReal([f.vr["z"]], [1.0]), "z is an output"),
    ("StepComplete", lambda s, f: s.setReal([f.vr["m"]], [2.0]), "m is a fixed parameter"),
    ("StepComplete", lambda s, f: s.setReal([9999], [2.0]), "no variable with value reference 9999"),
    ("StepComplete", lambda s, f: s.getInteger([f.vr["z"]]), "not Integer"),
    ("Terminated", lambda s, f: s.doStep(0.0, 1e-3), "fmi2DoStep is not allowed in state Terminated"),
]


@pytest.mark.parametrize("state,call,words", OUT_OF_SEQUENCE)
def test_out_of_sequence_calls_are_refused(fmu, state, call, words):
    s, log = in_state(fmu, state)
    expect_error(lambda: call(s, fmu), log, words)
    # fmi2Error leaves the instance in the Error state, from which fmi2Reset recovers.
    assert "now in the Error state" in log.text()
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 1e-3)
    s.freeInstance()


def test_bad_values_are_refused_with_a_message(fmu):
    s, log = initialized(fmu)
    cmd = fmu.vr["omega_cmd[1]"]
    for call, words in [
        (lambda: s.setReal([cmd], [float("nan")]), "omega_cmd[1] = NaN is not a finite number"),
        (lambda: s.setReal([cmd], [float("inf")]), "omega_cmd[1] = inf is not a finite number"),
        (lambda: s.doStep(0.0, -1e-3), "communicationStepSize -0.001 must be"),
        (lambda: s.doStep(0.5, 1e-3), "currentCommunicationPoint 0.5 does not match the FMU's time 0"),
    ]:
        expect_error(call, log, words)
        # A refused value changes nothing; the instance is in the Error state until reset.
        assert s.getReal([cmd]) == [0.0]
        s.reset()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
    s.freeInstance()

    s, log = in_initialization(fmu)
    for call, words in [
        (lambda: s.setReal([fmu.vr["m"]], [0.0]), "m = 0 must be > 0"),
        (lambda: s.setReal([fmu.vr["Jx"]], [-0.1]), "Jx = -0.1 must be > 0"),
        (lambda: s.setReal([fmu.vr["max_solver_step"]], [0.0]), "max_solver_step = 0 must be > 0"),
        (lambda: s.setReal([fmu.vr["kd"]], [-1.0]), "kd = -1 is negative"),
        (lambda: s.setInteger([fmu.vr["dynamics"]], [7]), "7 is not a value of Quadrotor.Dynamics"),
    ]:
        expect_error(call, log, words)
        s.reset()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
    s.freeInstance()


def test_non_positive_definite_inertia_is_refused(fmu):
    s, log = in_initialization(fmu)
    expect_error(lambda: fmu.set(s, {"Jxy": 0.05}), log, "not positive definite")
    s.freeInstance()


def test_reset_restores_start_values(fmu):
    s, _ = initialized(fmu, {"z0": 3.0, "ground_contact": False})
    s.doStep(0.0, 0.1)
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    assert s.getReal([fmu.vr["z"], fmu.vr["z0"]]) == [0.0, 0.0]
    assert s.getBoolean([fmu.vr["ground_contact"]]) == [True]
    s.freeInstance()


def test_debug_logging_categories(fmu):
    s, log = fmu.slave()
    with pytest.raises(FMICallException):
        s.setDebugLogging(True, ["noSuchCategory"])
    assert 'unknown log category "noSuchCategory"' in log.text()
    s.freeInstance()
    s, log = fmu.slave()
    s.setDebugLogging(True, ["logEvents"])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    assert any(cat == "logEvents" and "initialized" in m for _, cat, m in log.messages)
    s.setDebugLogging(False, [])
    count = len(log.messages)
    s.terminate()
    assert len(log.messages) == count
    s.freeInstance()


def test_platform_and_version(fmu):
    s, _ = fmu.slave()
    assert s.getTypesPlatform() == "default"
    assert s.getVersion() == "2.0"
    s.freeInstance()


def manoeuvre(t):
    w = HOVER_SPEED
    return [w * 1.001, w * (1.0 + 0.002 * math.sin(3 * t)), w * 0.999, w]


def step_and_record(fmu, s, t0, steps, step=1e-3):
    cmd = [fmu.vr[f"omega_cmd[{i}]"] for i in range(1, 5)]
    out = [v.valueReference for v in fmu.md.modelVariables if v.causality == "output"]
    rows = []
    for k in range(steps):
        t = t0 + k * step
        s.setReal(cmd, manoeuvre(t))
        s.doStep(t, step)
        rows.append(s.getReal(out))
    return rows


def test_fmu_state_replays_bit_for_bit(fmu):
    s, _ = initialized(fmu, {"z0": 2.0, "motor_time_constant": 0.02, "rotor_inertia": 3e-5})
    step_and_record(fmu, s, 0.0, 500)
    state = s.getFMUstate()
    first = step_and_record(fmu, s, 0.5, 500)
    s.setFMUstate(state)
    again = step_and_record(fmu, s, 0.5, 500)
    assert first == again  # exact float equality
    blob = s.serializeFMUstate(state)
    s.freeFMUstate(state)
    s.freeInstance()

    # A different instance restores the serialized bytes and replays the same trajectory.
    other, _ = initialized(fmu)
    restored = other.deSerializeFMUstate(blob)
    other.setFMUstate(restored)
    assert step_and_record(fmu, other, 0.5, 500) == first
    other.freeFMUstate(restored)
    other.freeInstance()


def test_corrupt_serialized_state_is_refused(fmu):
    s, log = initialized(fmu)
    expect_error(lambda: s.deSerializeFMUstate(b"garbage bytes"), log, "not a serialized quadfmu FMU state")
    state = s.getFMUstate()
    blob = bytearray(s.serializeFMUstate(state))
    expect_error(lambda: s.deSerializeFMUstate(bytes(blob[:20])), log, "corrupt")
    s.freeFMUstate(state)
    s.freeInstance()


def test_sixteen_instances_on_threads_agree(fmu):
    def one():
        rows = run(fmu, {"z0": 1.0, "dynamics": 2}, manoeuvre, 2.0)
        return [tuple(r.values()) for _, r in rows]

    reference = one()
    results = [None] * 16

    def worker(i):
        results[i] = one()

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(16)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(r == reference for r in results)
    # The manoeuvre really moves the vehicle, so agreement is not trivial.
    assert abs(reference[-1][3]) > 1e-3 or abs(reference[-1][4]) > 1e-3


def test_telemetry_datagrams_and_realtime_pacing(quadrotor_fmu):
    """With telemetry_port set, a run in fmpy sends the pose as 148-byte QFT2 datagrams at
    most ~60 per second of wall clock; realtime_factor paces it to the wall clock."""
    import math
    import socket
    import struct
    import time

    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", 0))
    listener.settimeout(0.2)
    port = listener.getsockname()[1]
    started = time.monotonic()
    r = simulate_fmu(str(quadrotor_fmu), stop_time=1.0, output_interval=1e-3,
                     start_values=dict(HOVER, z0=1.0, telemetry_port=port, realtime_factor=2.0))
    wall = time.monotonic() - started
    frames = []
    while True:
        try:
            frames.append(listener.recv(1024))
        except socket.timeout:
            break
    assert wall >= 0.5, wall  # 1 s simulated at 2x real time
    assert all(len(f) == 148 and f[:4] == b"QFT2" for f in frames)
    # At ~60 Hz over ~0.5 s: about 30 datagrams, far fewer than the 1000 steps.
    assert 10 <= len(frames) <= 60 * wall + 5, len(frames)
    values = [struct.unpack("<18d", f[4:]) for f in frames]
    times = [v[0] for v in values]
    assert times == sorted(times) and times[0] == 0.0
    assert all(abs(v[3] - 1.0) < 1e-9 for v in values)  # z of the hover
    # Then thrust[1..4] and the battery (zeros while the plant has no propulsion model).
    assert all(math.isfinite(x) for v in values for x in v[11:])
    assert r["z"][-1] == pytest.approx(1.0)


def description_with(parameters):
    """The Quadrotor library's own modelDescription for a resources/parameters.txt."""
    import ctypes
    import pathlib

    lib = ctypes.CDLL(str(pathlib.Path(__file__).resolve().parent.parent / "target/dist/libquadrotor_fmu.so"))
    f = lib.quadfmu_model_description_with
    f.restype = ctypes.c_size_t
    n = f(parameters.encode(), None, 0)
    buf = ctypes.create_string_buffer(n + 1)
    f(parameters.encode(), buf, n + 1)
    return buf.value.decode()


def with_parameters(quadrotor_fmu, tmp_path, parameters):
    import zipfile

    out = tmp_path / "Vehicle.fmu"
    xml = description_with(parameters)
    assert not xml.startswith("error:"), xml
    with zipfile.ZipFile(quadrotor_fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.namelist():
            data = xml.encode() if item == "modelDescription.xml" else src.read(item)
            dst.writestr(item, data)
        dst.writestr("resources/parameters.txt", parameters)
    return out


def test_resource_parameters_set_the_vehicle(quadrotor_fmu, tmp_path):
    """One binary, another vehicle: resources/parameters.txt gives the start values, the
    modelDescription (and GUID) is generated with them, and fmi2Reset restores them."""
    fmu_path = with_parameters(quadrotor_fmu, tmp_path, "# a heavier drone\nm = 1.5\nl = 0.3\nJz = 0.045\n")
    assert validate_fmu(str(fmu_path)) == []
    f = Fmu(fmu_path)
    assert float(f.var["m"].start) == 1.5 and float(f.var["l"].start) == 0.3
    assert f.md.guid != Fmu(quadrotor_fmu).md.guid
    w = math.sqrt(1.5 * 9.81 / (4 * 1.5e-5))
    r = simulate_fmu(str(fmu_path), stop_time=5.0, output_interval=0.01,
                     start_values={"z0": 1.0, **{f"omega_cmd[{i}]": w for i in range(1, 5)}})
    assert np.max(np.abs(r["z"] - 1.0)) <= 1e-9  # hovers at the speed its own mass implies
    s, _ = f.slave()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([f.vr["m"]], [2.0])
    s.exitInitializationMode()
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    assert s.getReal([f.vr["m"], f.vr["l"]]) == [1.5, 0.3]
    s.freeInstance()
    f.close()


def test_bad_resource_parameters_fail_instantiation(quadrotor_fmu, tmp_path):
    assert description_with("m = -1\n").startswith("error: parameters.txt line 1: m = -1 must be > 0")
    assert description_with("x = 1\n").startswith("error: parameters.txt line 1: x is not a parameter")
    good = with_parameters(quadrotor_fmu, tmp_path, "m = 1.5\n")
    import zipfile

    broken = tmp_path / "Broken.fmu"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.namelist():
            data = b"m = heavy\n" if item == "resources/parameters.txt" else src.read(item)
            dst.writestr(item, data)
    f = Fmu(broken)
    from fmi_helpers import LogCapture
    from fmpy.fmi2 import FMU2Slave

    log = LogCapture()
    s = FMU2Slave(guid=f.md.guid, unzipDirectory=f.dir, modelIdentifier="Quadrotor", instanceName="q")
    with pytest.raises(Exception):
        s.instantiate(callbacks=log.callbacks)
    assert "parameters.txt line 1: m = heavy: not a number" in log.text()
    f.close()
