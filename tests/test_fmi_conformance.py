"""The three FMUs against the letter of FMI 2.0, through fmpy's low-level API and ctypes.

Each test names the rule it checks. The Rust tests of the export layer (fmu/tests/) cover
the same state machine with a tiny model; these check the packaged binaries."""

import ctypes
import math
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2FMUstate

from fmi_helpers import HOVER_SPEED, Fmu, LogCapture, expect_error, in_initialization, initialized

DISCARD = 2
NAMES = ("CascadedPid", "Trajectory", "Quadrotor")


@pytest.fixture(scope="module")
def fmus(quadrotor_fmu, controller_fmu, trajectory_fmu):
    made = {"Quadrotor": Fmu(quadrotor_fmu), "CascadedPid": Fmu(controller_fmu), "Trajectory": Fmu(trajectory_fmu)}
    yield made
    for f in made.values():
        f.close()


def outputs(f):
    return [v.valueReference for v in f.md.modelVariables if v.causality == "output" and v.type == "Real"]


def inputs(f):
    return [v for v in f.md.modelVariables if v.causality == "input"]


# --- 1. outputs are those of the current state and inputs -------------------------------

def test_cascaded_pid_outputs_after_a_step_are_fresh(fmus):
    """The issue's case: x_ref = 1, one 0.5 s step; theta_des read right after the step must
    be what the controller computes from its new integrator state (0.257390), not the value
    of the sample before it (0.254842)."""
    f = fmus["CascadedPid"]
    s, _ = initialized(f, {"x_ref": 1.0})
    s.doStep(0.0, 0.5)
    after = s.getReal([f.vr["theta_des"]])[0]
    s.setReal([f.vr["x_ref"]], [1.0])
    again = s.getReal([f.vr["theta_des"]])[0]
    assert after == again
    assert after == pytest.approx(0.257390, abs=1e-6)
    s.freeInstance()


@pytest.mark.parametrize("name", NAMES)
def test_every_output_equals_a_recomputation_after_every_step(fmus, name):
    """Reading the outputs, re-setting the unchanged inputs and reading again gives the
    same values, bit for bit, after every step: no output is left from an earlier state."""
    f = fmus[name]
    values = {v.name: 0.3 + 0.01 * i for i, v in enumerate(inputs(f))}
    if name == "Quadrotor":
        values = {f"omega_cmd[{i}]": HOVER_SPEED * (1 + 0.01 * i) for i in range(1, 5)}
    s, _ = initialized(f, values)
    vrs = [f.vr[n] for n in values]
    out = outputs(f)
    for k in range(20):
        s.doStep(k * 0.05, 0.05)
        first = s.getReal(out)
        if vrs:
            s.setReal(vrs, list(values.values()))
        assert s.getReal(out) == first, k
    s.freeInstance()


# --- 2. time: stopTime, startTime, step size --------------------------------------------

def test_a_step_past_the_defined_stop_time_is_an_error(fmus):
    f = fmus["Quadrotor"]
    s, log = initialized(f, stop=1.0)
    s.doStep(0.0, 0.5)
    s.doStep(0.5, 0.5)  # ends exactly at stopTime
    expect_error(lambda: s.doStep(1.0, 1e-3), log, "past stopTime 1")
    s.freeInstance()


def test_setup_experiment_refuses_a_stop_before_the_start(fmus):
    f = fmus["Trajectory"]
    s, log = f.slave()
    expect_error(lambda: s.setupExperiment(startTime=2.0, stopTime=1.0), log, "stopTime 1 is before startTime 2")
    s.freeInstance()


@pytest.mark.parametrize("h", [0.0, -1e-3])
def test_the_communication_step_must_be_positive(fmus, h):
    f = fmus["Quadrotor"]
    s, log = initialized(f)
    expect_error(lambda: s.doStep(0.0, h), log, "communicationStepSize")
    assert "must be > 0" in log.text()
    s.freeInstance()


# --- 3. the Error state -----------------------------------------------------------------

def test_after_an_error_only_getters_state_reset_and_free_are_allowed(fmus):
    f = fmus["Quadrotor"]
    s, log = initialized(f, {"z0": 1.0})
    z = f.vr["z"]
    expect_error(lambda: s.setReal([9999], [1.0]), log, "no variable with value reference 9999")
    assert "now in the Error state" in log.text()
    expect_error(lambda: s.doStep(0.0, 1e-3), log, "fmi2DoStep is not allowed in state Error")
    expect_error(lambda: s.setReal([f.vr["omega_cmd[1]"]], [1.0]), log, "fmi2SetReal is not allowed in state Error")
    expect_error(lambda: s.terminate(), log, "fmi2Terminate is not allowed in state Error")
    expect_error(lambda: s.enterInitializationMode(), log, "not allowed in state Error")
    expect_error(lambda: s.setupExperiment(startTime=0.0), log, "not allowed in state Error")
    assert s.getReal([z]) == [1.0]
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 1e-3)
    s.freeInstance()


def test_an_earlier_fmu_state_recovers_from_the_error_state(fmus):
    f = fmus["Quadrotor"]
    s, log = initialized(f, {"z0": 2.0, "ground_contact": False})
    s.doStep(0.0, 0.1)
    state = s.getFMUstate()
    expect_error(lambda: s.doStep(0.5, 0.1), log, "does not match the FMU's time")
    expect_error(lambda: s.doStep(0.1, 0.1), log, "not allowed in state Error")
    s.setFMUstate(state)
    s.doStep(0.1, 0.1)
    assert s.getReal([f.vr["z"]])[0] == pytest.approx(2.0 - 9.81 * 0.2**2 / 2, abs=1e-12)
    s.freeFMUstate(state)
    s.freeInstance()


def test_a_refused_set_writes_nothing(fmus):
    f = fmus["Quadrotor"]
    s, log = in_initialization(f)
    vrs = [f.vr["z0"], f.vr["m"]]
    expect_error(lambda: s.setReal(vrs, [5.0, -1.0]), log, "m = -1 must be > 0")
    assert s.getReal([f.vr["z0"]]) == [0.0]
    s.freeInstance()


# --- 4. FMU states -----------------------------------------------------------------------

def test_serialize_accepts_a_larger_buffer(fmus):
    f = fmus["Quadrotor"]
    s, _ = initialized(f, {"z0": 1.5})
    state = s.getFMUstate()
    size = ctypes.c_size_t()
    s.fmi2SerializedFMUstateSize(s.component, state, ctypes.byref(size))
    buffer = ctypes.create_string_buffer(b"\xaa" * (size.value + 64), size.value + 64)
    s.fmi2SerializeFMUstate(s.component, state, buffer, size.value + 64)
    exact = s.serializeFMUstate(state)
    assert buffer.raw[: size.value] == exact
    assert buffer.raw[size.value:] == b"\xaa" * 64  # the rest is left as it was
    # The whole larger vector deserializes too: the bytes say how long they are.
    restored = s.deSerializeFMUstate(buffer.raw)
    s.setFMUstate(restored)
    assert s.getReal([f.vr["z"]]) == [1.5]
    s.freeFMUstate(restored)
    s.freeFMUstate(state)
    s.freeInstance()


def test_a_state_of_another_fmu_is_expect_error(fmus):
    """Used to dereference the Trajectory's state as a Quadrotor state (SIGSEGV)."""
    q, t = fmus["Quadrotor"], fmus["Trajectory"]
    a, _ = initialized(t)
    foreign = a.getFMUstate()
    s, log = initialized(q)
    with pytest.raises(FMICallException):
        s._call("fmi2SetFMUstate", s.component, foreign)
    assert "not an FMU state of this instance" in log.text()
    with pytest.raises(FMICallException):
        s._call("fmi2FreeFMUstate", s.component, ctypes.byref(foreign))
    s.freeInstance()
    a.freeFMUstate(foreign)
    a.freeInstance()


def test_a_state_freed_twice_or_never_made_is_expect_error(fmus):
    f = fmus["Trajectory"]
    s, log = initialized(f)
    state = s.getFMUstate()
    stale = fmi2FMUstate(state.value)
    s.freeFMUstate(state)
    assert state.value is None
    with pytest.raises(FMICallException):
        s.setFMUstate(stale)
    assert "not an FMU state of this instance" in log.text()
    s.freeInstance()


def test_states_left_at_free_instance_are_freed(fmus):
    """fmi2FreeInstance frees the states the master did not (the Rust tests count the
    bytes); here: many states left behind, then a clean free."""
    f = fmus["CascadedPid"]
    s, _ = initialized(f)
    for _ in range(100):
        s.getFMUstate()
    s.freeInstance()


# --- 5. state checks, instance name, resource location ------------------------------------

def test_status_queries_respect_the_call_sequence(fmus):
    f = fmus["Quadrotor"]
    s, log = f.slave()
    value = ctypes.c_double()
    with pytest.raises(FMICallException):
        s.fmi2GetRealStatus(s.component, 2, ctypes.byref(value))  # fmi2LastSuccessfulTime
    assert "fmi2GetRealStatus is not allowed in state Instantiated" in log.text()
    s.freeInstance()
    s, log = initialized(f)
    s.doStep(0.0, 0.25)
    s.fmi2GetRealStatus(s.component, 2, ctypes.byref(value))
    assert value.value == 0.25
    s.freeInstance()


def test_directional_derivatives_and_serialization_check_the_state(fmus):
    f = fmus["Quadrotor"]
    s, log = f.slave()
    vr = (ctypes.c_uint * 1)(f.vr["z"])
    known = (ctypes.c_uint * 1)(f.vr["omega_cmd[1]"])
    dv = (ctypes.c_double * 1)(1.0)
    out = (ctypes.c_double * 1)()
    with pytest.raises(FMICallException):
        s.fmi2GetDirectionalDerivative(s.component, vr, 1, known, 1, dv, out)
    assert "fmi2GetDirectionalDerivative is not allowed in state Instantiated" in log.text()
    s.freeInstance()
    # The Quadrotor provides them (tests/test_directional_derivatives.py): in Co-Simulation
    # a command moves no output at once.
    s, log = initialized(f)
    s.fmi2GetDirectionalDerivative(s.component, vr, 1, known, 1, dv, out)
    assert out[0] == 0.0
    s.freeInstance()
    # The others but CascadedPid provide none.
    c = fmus["Trajectory"]
    s, log = initialized(c)
    vr[0], known[0] = c.vr["x_ref"], c.vr["z_ref"]
    with pytest.raises(FMICallException):
        s.fmi2GetDirectionalDerivative(s.component, vr, 1, known, 1, dv, out)
    assert "does not provide directional derivatives" in log.text()
    s.freeInstance()


def raw_instantiate(f, name, resources):
    log = LogCapture()
    from fmpy.fmi2 import FMU2Slave

    s = FMU2Slave(guid=f.md.guid, unzipDirectory=f.dir, modelIdentifier=f.md.coSimulation.modelIdentifier,
                  instanceName="x")
    c = s.fmi2Instantiate(name, 1, f.md.guid.encode(), resources, ctypes.byref(log.callbacks), 0, 0)
    return s, c, log


def test_an_empty_instance_name_is_expect_error(fmus):
    f = fmus["Trajectory"]
    s, c, log = raw_instantiate(f, b"", f"file://{f.dir}/resources".encode())
    assert c is None
    assert "instanceName is empty" in log.text()


def test_a_resource_location_that_is_not_a_file_uri_is_expect_error(fmus):
    f = fmus["Quadrotor"]
    s, c, log = raw_instantiate(f, b"q", b"http://example.com/Quadrotor/resources")
    assert c is None
    assert "fmuResourceLocation http://example.com/Quadrotor/resources is not a file: URI" in log.text()
    assert "GUID" not in log.text()


# --- 6. logging categories ----------------------------------------------------------------

def test_switching_off_log_status_error_silences_errors(fmus):
    f = fmus["Quadrotor"]
    s, log = initialized(f)
    s.setDebugLogging(False, ["logStatusError"])
    with pytest.raises(FMICallException):
        s.setReal([9999], [1.0])
    assert "9999" not in log.text()
    s.freeInstance()


def test_discard_messages_go_to_log_status_discard(fmus):
    f = fmus["Quadrotor"]
    s, log = initialized(f)
    value = ctypes.c_int()
    with pytest.raises(FMICallException) as e:
        s.fmi2GetIntegerStatus(s.component, 0, ctypes.byref(value))
    assert e.value.status == DISCARD
    assert [c for st, c, _ in log.messages if st == DISCARD] == ["logStatusDiscard"]
    s.freeInstance()


def test_an_unknown_category_applies_none_of_the_others(fmus):
    f = fmus["Quadrotor"]
    s, log = f.slave()
    expect_error(lambda: s.setDebugLogging(True, ["logEvents", "noSuchCategory"]), log,
            'unknown log category "noSuchCategory"')
    before = len(log.messages)
    s.reset()  # a logEvents message, had logEvents been switched on
    assert len(log.messages) == before, log.messages[before:]
    s.freeInstance()


def test_declared_categories_are_the_ones_used(fmus):
    for f in fmus.values():
        text = zipfile.ZipFile(f.path).read("modelDescription.xml").decode()
        names = [c.get("name") for c in ET.fromstring(text).find("LogCategories")]
        assert names == ["logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError", "logAll"]


# --- 7. cross-parameter checks on every change ---------------------------------------------

def test_a_tunable_parameter_is_checked_after_initialization_too(fmus):
    f = fmus["CascadedPid"]
    s, log = initialized(f)
    expect_error(lambda: s.setReal([f.vr["max_tilt"]], [3.0]), log, "max_tilt")
    s.freeInstance()
    s, log = in_initialization(f)
    expect_error(lambda: s.setReal([f.vr["max_tilt"]], [math.pi / 2]), log, "max_tilt = 1.5707963267948966 must be below pi/2")
    s.freeInstance()


def test_a_non_positive_definite_inertia_is_refused_when_set(fmus):
    f = fmus["Quadrotor"]
    s, log = in_initialization(f)
    expect_error(lambda: s.setReal([f.vr["Jxy"]], [0.05]), log, "not positive definite")
    s.freeInstance()
    s, log = in_initialization(f)
    s.setReal([f.vr["Jx"], f.vr["Jy"], f.vr["Jxy"]], [0.1, 0.1, 0.05])  # together: fine
    s.exitInitializationMode()
    s.freeInstance()


# --- 8. no panic, no backtrace --------------------------------------------------------------

def test_a_tiny_realtime_factor_fails_cleanly(quadrotor_fmu):
    script = textwrap.dedent(f"""
        from fmpy import simulate_fmu
        try:
            simulate_fmu({str(quadrotor_fmu)!r}, stop_time=0.01, output_interval=1e-3,
                         start_values={{"realtime_factor": 1e-300}}, debug_logging=False)
        except Exception as e:
            print("failed:", e)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    assert "panicked" not in done.stderr and "backtrace" not in done.stderr, done.stderr
    assert "realtime_factor" in done.stdout + done.stderr, (done.stdout, done.stderr)
    assert "failed:" in done.stdout


# --- 9. dependencies ---------------------------------------------------------------------

def structure(f):
    root = ET.fromstring(zipfile.ZipFile(f.path).read("modelDescription.xml"))
    names = [v.get("name") for v in root.find("ModelVariables")]
    ms = root.find("ModelStructure")

    def deps(section):
        out = {}
        for u in ms.find(section):
            assert u.get("dependencies") is not None, (section, names[int(u.get("index")) - 1])
            d = u.get("dependencies").split()
            assert len(d) == len(u.get("dependenciesKind", "").split()), u.attrib
            out[names[int(u.get("index")) - 1]] = {names[int(i) - 1] for i in d}
        return out

    return deps("Outputs"), deps("InitialUnknowns")


def structure_names(f):
    root = ET.fromstring(zipfile.ZipFile(f.path).read("modelDescription.xml"))
    return [v.get("name") for v in root.find("ModelVariables")]


def test_every_unknown_declares_its_dependencies(fmus):
    for f in fmus.values():
        outs, initial = structure(f)
        assert set(outs) <= set(initial)
    outs, initial = structure(fmus["CascadedPid"])
    # Each output also lists the six Model Exchange states (the error integrals).
    integrals = {f"integral_{c}" for c in ("x", "y", "z", "phi", "theta", "psi")}
    assert outs["u4"] == {"psi_ref", "psi", "r"} | integrals
    assert outs["omega_cmd[1]"] == {v.name for v in inputs(fmus["CascadedPid"])} | integrals
    outs, initial = structure(fmus["Quadrotor"])
    # The acceleration feels the wind at once (through the drag) and, as Model Exchange
    # with ideal motors, the commands, as do the rotor speeds; nothing else feels an input.
    # (Each output also lists the 19 Model Exchange states: a superset, set aside here.)
    states = {n for n in structure_names(fmus["Quadrotor"]) if n.startswith(("body.", "rotor.", "battery."))}
    assert len(states) == 19
    outs = {o: d - states for o, d in outs.items() if o not in states and not o.startswith("der(")}
    commands = {f"omega_cmd[{i}]" for i in range(1, 5)}
    feel_load = {"ax", "ay", "az", "specific_force_x", "specific_force_y", "specific_force_z"}
    rotors = {f"omega[{i}]" for i in range(1, 5)}
    thrusts = {f"thrust[{i}]" for i in range(1, 5)}
    bus = {"battery_voltage", "battery_current", "battery_power"}
    assert all(d == set() for o, d in outs.items() if o not in feel_load | rotors | thrusts | bus)
    wind = {"wind_x", "wind_y", "wind_z"}
    assert all(outs[f"thrust[{i}]"] == {f"omega_cmd[{i}]"} | wind for i in range(1, 5))
    throttles = {f"throttle[{i}]" for i in range(1, 5)}
    assert all(outs[o] == commands | wind | throttles for o in bus)
    assert all(outs[o] == {"wind_x", "wind_y", "wind_z"} | commands for o in feel_load)
    assert all(outs[f"omega[{i}]"] == {f"omega_cmd[{i}]"} for i in range(1, 5))
    assert initial["z"] == {"z0"} and initial["omega[2]"] == {"omega_cmd[2]", "omega_max"}


def test_perturbing_each_input_moves_exactly_its_declared_outputs(fmus):
    """The controller after a few steps of a non-trivial flight: each input nudged alone
    moves exactly the outputs that declare it (and nothing else)."""
    f = fmus["CascadedPid"]
    declared, _ = structure(f)
    names = [v.name for v in inputs(f)]
    base = {n: 0.05 * math.sin(1.7 * i + 0.3) for i, n in enumerate(names)}
    base["psi_ref"] = 0.01  # small enough that no rotor command saturates
    s, _ = initialized(f, base)
    for k in range(10):
        s.doStep(k * 0.01, 0.01)
    out_names = list(declared)
    out_vrs = [f.vr[n] for n in out_names]
    ref = s.getReal(out_vrs)
    for n in names:
        s.setReal([f.vr[n]], [base[n] + 1e-3])
        moved = {o for o, a, b in zip(out_names, ref, s.getReal(out_vrs)) if a != b}
        s.setReal([f.vr[n]], [base[n]])
        expected = {o for o in out_names if n in declared[o]}
        assert moved == expected, (n, moved ^ expected)
    s.freeInstance()


def test_display_units_and_gain_units(fmus):
    root = ET.fromstring(zipfile.ZipFile(fmus["Quadrotor"].path).read("modelDescription.xml"))
    units = {u.get("name"): [d.get("name") for d in u.findall("DisplayUnit")] for u in root.find("UnitDefinitions")}
    assert "deg" in units["rad"] and "rpm" in units["rad/s"]
    by_name = {v.get("name"): v for v in root.find("ModelVariables")}
    assert by_name["phi"].find("Real").get("displayUnit") == "deg"
    assert by_name["omega[1]"].find("Real").get("displayUnit") == "rpm"
    root = ET.fromstring(zipfile.ZipFile(fmus["CascadedPid"].path).read("modelDescription.xml"))
    for v in root.find("ModelVariables"):
        if v.get("name").startswith(("kp_", "ki_", "kd_")):
            assert v.find("Real").get("unit"), v.get("name")
