"""The sixteen models as FMI 3.0 FMUs (target/fmu3: the same binaries, an FMI 3.0
modelDescription from the same table): fmpy's validation and the FMI 3.0 schema pass;
fmpy simulates each as FMI 3.0 Co-Simulation and Model Exchange with the values of its
FMI 2.0 twin; the hover is exact; the seed scenario, flown by an fmpy loop over FMI 3.0
slaves, is the FMI 2.0 run; and the FMI 3.0 calls the layer adds behave as the standard
says (nValues, Int64 enumerations, time, event indicators, dependencies, FMU state,
refusals)."""

import contextlib
import ctypes
import pathlib
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

from conftest import ROOT, packaged, with_its_stack

FMU3_DIR = ROOT / "target" / "fmu3"
NAMES = sorted(f.stem for f in packaged("Quadrotor").parent.glob("*.fmu"))
G = 9.81
HOVER = (1.2 * G / (4 * 1.5e-5)) ** 0.5
LAG = {"motor_time_constant": 0.02}
STARTS = {
    "Quadrotor": {**LAG, "z0": 1.0, "omega_cmd[1]": 1.01 * HOVER, "omega_cmd[2]": HOVER,
                  "omega_cmd[3]": HOVER, "omega_cmd[4]": HOVER},
    "Wind": {"w20": 15.4, "z": 10.0},
    "CascadedPid": {"x_ref": 0.3, "z_ref": 1.0},
}


def fmu3(name):
    path = FMU3_DIR / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `make fmus` (or `make test`) first")
    return path


def test_every_model_has_an_fmi3_twin():
    assert sorted(f.stem for f in FMU3_DIR.glob("*.fmu")) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_validates_and_keeps_names_with_positions_for_value_references(name, tmp_path):
    import fmpy

    path = fmu3(name)
    assert validate_fmu(str(path)) == []
    xsd = pathlib.Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"
    xml = tmp_path / "md.xml"
    xml.write_bytes(zipfile.ZipFile(path).read("modelDescription.xml"))
    done = subprocess.run(["xmllint", "--noout", "--schema", str(xsd), str(xml)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    md3, md2 = read_model_description(str(path)), read_model_description(str(packaged(name)))
    assert md3.fmiVersion == "3.0" and md3.guid == md2.guid  # instantiationToken = FMI 2.0 GUID
    assert md3.coSimulation and md3.modelExchange
    # Value references are 1-based positions (what tools that read FMI 3.0 dependencies
    # as FMI 2.0's positions, OMSimulator 3.0 among them, need): the FMI 2.0 ones + 1.
    assert [v.valueReference for v in md3.modelVariables] == list(range(1, len(md3.modelVariables) + 1))
    assert {v.name: v.valueReference + 1 for v in md2.modelVariables}.items() <= {
        v.name: v.valueReference for v in md3.modelVariables}.items()
    extra = [v.name for v in md3.modelVariables if v.name not in {w.name for w in md2.modelVariables}]
    assert extra == ["time"] + [f"event_indicator[{k + 1}]" for k in range(md2.numberOfEventIndicators)]
    assert md3.numberOfEventIndicators == md2.numberOfEventIndicators
    assert md3.numberOfContinuousStates == md2.numberOfContinuousStates
    names = zipfile.ZipFile(path).namelist()
    assert f"binaries/x86_64-linux/{md3.coSimulation.modelIdentifier}.so" in names


def columns(r):
    return [n for n in r.dtype.names if n not in ("time", "solve_time")]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_fmpy_simulates_fmi3_as_it_does_fmi2(name, interface):
    """The same binary behind both descriptions: fmpy's FMI 3.0 and FMI 2.0 runs agree to
    the last bit that fmpy's two code paths leave (1e-12)."""
    kw = dict(fmi_type=interface, stop_time=0.2, output_interval=1e-3, start_values=STARTS.get(name, {}))
    kw.update(relative_tolerance=1e-10) if interface == "ModelExchange" else kw.update(step_size=1e-3)
    a = simulate_fmu(str(with_its_stack(fmu3(name))), **kw)
    b = simulate_fmu(str(with_its_stack(packaged(name))), **kw)
    assert len(a) == len(b) and columns(a) == columns(b)
    for c in columns(b):
        x, y = a[c].astype(float), b[c].astype(float)
        assert np.max(np.abs(x - y)) <= 1e-12 * max(1.0, np.max(np.abs(y))), (name, c)


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_the_hover_is_exact(interface):
    start = {**LAG, "z0": 1.0, **{f"omega_cmd[{i}]": HOVER for i in range(1, 5)}}
    r = simulate_fmu(str(fmu3("Quadrotor")), fmi_type=interface, stop_time=5.0, output_interval=0.01,
                     start_values=start)
    for k in ("x", "y", "phi", "theta", "psi", "vx", "vy", "vz"):
        assert np.all(r[k] == 0.0), k
    assert np.all(r["z"] == 1.0)


def test_a_drop_meets_the_ground_event_in_fmi3_model_exchange():
    r = simulate_fmu(str(fmu3("Quadrotor")), fmi_type="ModelExchange", stop_time=2.0, output_interval=0.01,
                     start_values={**LAG, "z0": 10.0}, relative_tolerance=1e-10)
    free = r["time"] < np.sqrt(2 * 10.0 / G) - 0.02
    assert np.max(np.abs(r["z"][free] - (10.0 - G * r["time"][free] ** 2 / 2))) < 1e-6
    assert r["z"][-1] == 0.0 and r["vz"][-1] == 0.0


def fmi3_system(tmp_path):
    """CircleTracking.ssp with the FMI 3.0 twins of its three FMUs."""
    src = packaged("CircleTracking", ".ssp")
    out = tmp_path / "CircleTracking3.ssp"
    with zipfile.ZipFile(src) as a, zipfile.ZipFile(out, "w") as b:
        for item in a.infolist():
            data = a.read(item.filename)
            stem = pathlib.PurePosixPath(item.filename).stem
            if item.filename.endswith(".fmu"):
                data = fmu3(stem).read_bytes()
            b.writestr(item, data)
    return out


def test_the_seed_scenario_in_fmi3_is_the_fmi2_one(tmp_path):
    """An fmpy loop over FMU3Slave instances (Jacobi, feed-through resolved) flies the
    seed's 10 s exactly as over the FMI 2.0 slaves."""
    from evaluation.masters import feedthrough_loop

    three = feedthrough_loop(str(fmi3_system(tmp_path)))
    two = feedthrough_loop(str(packaged("CircleTracking", ".ssp")))
    for k in ("plant.x", "plant.y", "plant.z", "plant.phi", "plant.theta", "plant.psi"):
        assert np.array_equal(three[k], two[k]), k
    t = three["time"]
    w = (t >= 3.0 - 1e-9) & (t <= 10.0 + 1e-9)
    for axis, bound in (("x", 0.04), ("y", 0.04), ("z", 0.03)):
        e = three[f"plant.{axis}"][w] - three[f"trajectory.{axis}_ref"][w]
        assert np.sqrt(np.mean(e ** 2)) < bound, axis


class Messages:
    def __init__(self):
        self.lines = []

    def __call__(self, env, status, category, message):
        self.lines.append((status, message.decode()))

    def text(self):
        return "\n".join(m for _, m in self.lines)


@pytest.fixture
def unpacked():
    dirs = []

    def make(name):
        fmu = with_its_stack(fmu3(name))
        d = extract(str(fmu))
        dirs.append(d)
        return read_model_description(str(fmu)), d

    yield make
    for d in dirs:
        shutil.rmtree(d, ignore_errors=True)


def slave(md, d, log, **kw):
    s = FMU3Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="probe")
    s.instantiate(logMessage=log, **kw)
    return s


@contextlib.contextmanager
def probe(md, d):
    """A fresh FMI 3.0 Co-Simulation instance and its log, freed however the block ends."""
    log = Messages()
    s = slave(md, d, log)
    try:
        yield s, log
    finally:
        s.freeInstance()


def vr_of(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def test_the_layer_checks_what_fmi3_adds(unpacked):
    from fmpy.fmi3 import fmi3Float64, fmi3ValueReference

    md, d = unpacked("Quadrotor")
    with probe(md, d) as (s, log):
        s.enterInitializationMode(startTime=0.5)
        s.exitInitializationMode()
        # time: the independent variable, readable, not settable.
        assert s.getFloat64([vr_of(md, "time")]) == [0.5]
        with pytest.raises(Exception):
            s.setFloat64([vr_of(md, "time")], [1.0])
        assert "time is the independent variable" in log.text()

    with probe(md, d) as (s, log):
        # nValues must equal nValueReferences: every variable is a scalar.
        s.enterInitializationMode()
        vrs = (fmi3ValueReference * 1)(vr_of(md, "z0"))
        values = (fmi3Float64 * 2)()
        with pytest.raises(Exception):
            s.fmi3GetFloat64(s.component, vrs, 1, values, 2)
        assert "nValues = 2 but nValueReferences = 1" in log.text()

    with probe(md, d) as (s, log):
        # Enumerations are Int64 in FMI 3.0; Int32 names them.
        s.enterInitializationMode()
        dyn = vr_of(md, "dynamics")
        assert s.getInt64([dyn]) == [2]
        s.setInt64([dyn], [1])
        assert s.getInt64([dyn]) == [1]
        with pytest.raises(Exception):
            s.getInt32([dyn])
        assert "is an Enumeration" in log.text()

    with probe(md, d) as (s, log):
        with pytest.raises(Exception):
            s.getFloat32([vr_of(md, "z0")])
        assert "this FMU has no Float32 variables" in log.text()

    # A value reference of another type is refused in FMI 3.0's words (before, the
    # function read the variable as its own type).
    for call, name, words in [
        ("getFloat64", "ground_contact", "is ground_contact of type Boolean, not Float64"),
        ("setFloat64", "telemetry_port", "is telemetry_port of type Int32, not Float64"),
        ("getBoolean", "z0", "is z0 of type Float64, not Boolean"),
        ("getInt32", "event_indicator[1]", "is event_indicator[1] of type Float64, not Int32"),
    ]:
        with probe(md, d) as (s, log):
            s.enterInitializationMode()
            args = ([vr_of(md, name)], [1.0]) if call.startswith("set") else ([vr_of(md, name)],)
            with pytest.raises(Exception):
                getattr(s, call)(*args)
            assert f"value reference {vr_of(md, name)} {words}" in log.text(), log.text()

    log = Messages()
    with pytest.raises(Exception):
        slave(md, d, log, eventModeUsed=True)
    assert "hasEventMode" in log.text()


def dependencies(s, vr):
    """fmi3GetNumberOfVariableDependencies and fmi3GetVariableDependencies (fmpy 0.3's own
    getNumberOfVariableDependencies passes a type where an instance belongs)."""
    from fmpy.fmi3 import fmi3DependencyKind, fmi3ValueReference

    n = ctypes.c_size_t()
    s.fmi3GetNumberOfVariableDependencies(s.component, fmi3ValueReference(vr), ctypes.byref(n))
    k = n.value
    arrays = ((ctypes.c_size_t * k)(), (fmi3ValueReference * k)(), (ctypes.c_size_t * k)(),
              (fmi3DependencyKind * k)())
    s.fmi3GetVariableDependencies(s.component, fmi3ValueReference(vr), *arrays, k)
    return [list(a) for a in arrays]


def test_variable_dependencies_are_the_model_structures(unpacked):
    md, d = unpacked("CascadedPid")
    with probe(md, d) as (s, log):
        by_vr = {v.valueReference: v for v in md.modelVariables}
        for u in md.outputs:
            declared = sorted(v.valueReference for v in u.dependencies)
            _, independents, _, kinds = dependencies(s, u.variable.valueReference)
            assert sorted(independents) == declared, u.variable.name
            assert all(k == 5 for k in kinds)  # fmi3Dependent
        assert by_vr


def test_fmu_state_serializes_and_restores(unpacked):
    md, d = unpacked("Quadrotor")
    with probe(md, d) as (s, log):
        s.enterInitializationMode()
        s.setFloat64([vr_of(md, f"omega_cmd[{i}]") for i in range(1, 5)], [1.02 * HOVER] * 4)
        s.exitInitializationMode()
        for k in range(100):
            s.doStep(k * 1e-3, 1e-3)
        state = s.getFMUState()
        blob = s.serializeFMUState(state)
        s.freeFMUState(state)
        z = vr_of(md, "z")
        for k in range(100, 200):
            s.doStep(k * 1e-3, 1e-3)
        after = s.getFloat64([z])
        restored = s.deserializeFMUState(blob)
        s.setFMUState(restored)
        for k in range(100, 200):
            s.doStep(k * 1e-3, 1e-3)
        assert s.getFloat64([z]) == after and after[0] > 0.0
        s.freeFMUState(restored)


def test_model_exchange_event_indicators_are_variables(unpacked):
    """The event indicators fmi3GetEventIndicators returns are the values of the
    event_indicator[k] variables."""
    md, d = unpacked("Quadrotor")
    m = FMU3Model(guid=md.guid, unzipDirectory=d, modelIdentifier=md.modelExchange.modelIdentifier,
                  instanceName="me")
    m.instantiate(logMessage=Messages())
    try:
        m.enterInitializationMode()
        m.setFloat64([vr_of(md, "motor_time_constant"), vr_of(md, "z0")], [0.02, 3.0])
        m.exitInitializationMode()
        assert m.getNumberOfEventIndicators() == 10 and m.getNumberOfContinuousStates() == 19
        z = (ctypes.c_double * 10)()
        m.getEventIndicators(z, 10)
        vrs = [vr_of(md, f"event_indicator[{k}]") for k in range(1, 11)]
        assert m.getFloat64(vrs) == list(z)
        assert z[0] == 3.0  # the height above the ground
    finally:
        m.terminate()
        m.freeInstance()


def test_unsupported_calls_are_refused_with_a_reason(unpacked):
    md, d = unpacked("Trajectory")
    with probe(md, d) as (s, log):
        with pytest.raises(Exception):
            s.fmi3EnterConfigurationMode(s.component)
        assert "no structural parameters" in log.text()
    with probe(md, d) as (s, log):
        s.enterInitializationMode()
        s.exitInitializationMode()
        with pytest.raises(Exception):
            s.fmi3EnterStepMode(s.component)
        assert "hasEventMode" in log.text()


def test_the_native_master_flies_fmi3_co_simulation_as_fmi2(quadfmu_bin, tmp_path):
    """target/fmu3/CircleTracking.ssp (the three FMI 3.0 FMUs) in `quadfmu run`: the
    FMI 2.0 system's results, value for value."""
    from master_helpers import read_csv, run

    runs = {}
    for label, ssp in (("3", FMU3_DIR / "CircleTracking.ssp"), ("2", packaged("CircleTracking", ".ssp"))):
        done = run(quadfmu_bin, "run", ssp, "--strict", "--out", tmp_path / f"{label}.csv")
        assert done.returncode == 0, done.stderr
        runs[label] = (read_csv(tmp_path / f"{label}.csv"), done.stdout)
    (a, printed), (b, _) = runs["3"], runs["2"]
    assert set(a) == set(b)
    for k in b:
        assert np.array_equal(a[k], b[k]), k
    assert "RMS x error" in printed


def test_the_native_master_mixes_fmi3_co_simulation_and_fmi2_model_exchange(quadfmu_bin, tmp_path):
    """Trajectory and controller as FMI 3.0 Co-Simulation, the plant as FMI 2.0 Model
    Exchange integrated by the master: the all-FMI 2.0 system with the ME plant."""
    from master_helpers import PACKAGE, read_csv, run

    fmu2 = packaged("Quadrotor").parent
    systems = {}
    for label, (traj, ctrl) in {"mixed": (FMU3_DIR, FMU3_DIR), "fmi2": (fmu2, fmu2)}.items():
        ssp = tmp_path / f"{label}.ssp"
        done = subprocess.run([str(PACKAGE), "ssp", str(ssp), f"trajectory={traj / 'Trajectory.fmu'}",
                               f"controller={ctrl / 'CascadedPid.fmu'}", f"plant={fmu2 / 'Quadrotor.fmu'}",
                               "--exchange", "plant", "--set", "plant.motor_time_constant=0.02"],
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        done = run(quadfmu_bin, "run", ssp, "--strict", "--out", tmp_path / f"{label}.csv")
        assert done.returncode == 0, done.stderr
        systems[label] = read_csv(tmp_path / f"{label}.csv")
    for k in ("plant.x", "plant.y", "plant.z", "plant.phi", "plant.theta", "plant.psi"):
        assert np.array_equal(systems["mixed"][k], systems["fmi2"][k]), k


def test_the_native_master_integrates_fmi3_model_exchange_as_fmi2(quadfmu_bin, tmp_path):
    """The seed scenario with plant and controller as FMI 3.0 Model Exchange (a 20 ms
    motor lag), integrated by the master with each solver: the FMI 2.0 Model Exchange run,
    value for value (the same binaries through the other version's functions)."""
    from master_helpers import PACKAGE, read_csv, run

    fmu2 = packaged("Quadrotor").parent
    for solver in ("rk4", "dopri5"):
        runs = {}
        for label, folder in (("fmi3", FMU3_DIR), ("fmi2", fmu2)):
            ssp = tmp_path / f"{label}.ssp"
            done = subprocess.run([str(PACKAGE), "ssp", str(ssp), "--stop", "2",
                                   f"trajectory={folder / 'Trajectory.fmu'}",
                                   f"controller={folder / 'CascadedPid.fmu'}", f"plant={folder / 'Quadrotor.fmu'}",
                                   "--exchange", "plant", "--exchange", "controller",
                                   "--set", "plant.motor_time_constant=0.02"], capture_output=True, text=True)
            assert done.returncode == 0, done.stderr
            out = tmp_path / f"{label}-{solver}.csv"
            done = run(quadfmu_bin, "run", ssp, "--quiet", "--strict", "--solver", solver, "--out", out)
            assert done.returncode == 0, done.stderr
            runs[label] = read_csv(out)
        for k in ("plant.x", "plant.y", "plant.z", "plant.phi", "plant.theta", "plant.psi", "controller.u1"):
            assert np.array_equal(runs["fmi3"][k], runs["fmi2"][k]), (solver, k)


GETTERS = {"Float64": "getFloat64", "Int32": "getInt32", "Enumeration": "getInt64",
           "Boolean": "getBoolean", "String": "getString"}


@pytest.mark.parametrize("name", NAMES)
def test_a_co_simulation_instance_answers_a_get_of_every_variable(name, unpacked):
    """fmusim and OMSimulator read every variable a modelDescription declares, the event
    indicators too, from a Co-Simulation instance: each gets an answer (its value at the
    state the instance is in) in Initialization Mode and after steps, and the instance
    stays usable."""
    md, d = unpacked(name)
    with probe(md, d) as (s, log):
        s.enterInitializationMode()
        by_type = {}
        for v in md.modelVariables:
            by_type.setdefault(v.type, []).append(v.valueReference)
        for ty, vrs in by_type.items():
            getattr(s, GETTERS[ty])(vrs)
        s.exitInitializationMode()
        for k in range(3):
            s.doStep(k * 1e-3, 1e-3)
        values = {ty: getattr(s, GETTERS[ty])(vrs) for ty, vrs in by_type.items()}
        assert all(np.isfinite(values["Float64"])), name
        s.doStep(3e-3, 1e-3)
        assert not [m for status, m in log.lines if status >= 3], log.text()
    if md.numberOfEventIndicators:
        # The ground's indicator of a Quadrotor at rest on it: the upward acceleration it
        # would have (-g with the rotors off), as in Model Exchange.
        with probe(md, d) as (s, log):
            s.enterInitializationMode()
            s.exitInitializationMode()
            first = s.getFloat64([vr_of(md, "event_indicator[1]")])[0]
            if name == "Quadrotor":
                assert first == -G


def test_value_references_outside_the_model_are_refused_by_number(unpacked):
    md, d = unpacked("Trajectory")
    last = max(v.valueReference for v in md.modelVariables)
    for bad in (0, last + 1):
        with probe(md, d) as (s, log):
            s.enterInitializationMode()
            with pytest.raises(Exception):
                s.getFloat64([bad])
            assert f"value reference {bad} is no variable of this FMU; its value references are 1 to {last}" \
                in log.text(), log.text()


def test_fmi3_messages_name_fmi3_functions_and_keep_what_the_user_wrote(unpacked):
    """Each version names its own functions over one core; nothing else is reworded
    (FMI 3.0 messages were FMI 2.0 text rewritten, which turned a path holding "fmi2"
    into one holding "fmi3")."""
    md, d = unpacked("Trajectory")
    with probe(md, d) as (s, log):
        s.setInt64([vr_of(md, "shape")], [7])  # min_snap
        with pytest.raises(Exception):
            s.setString([vr_of(md, "waypoints_file")], ["fmi2_tours/none.csv"])
        text = log.text()
        assert "fmi2_tours/none.csv: No such file" in text and "fmi3_tours" not in text, text
        assert "fmi3SetString: waypoints_file" in text and "fmi2" not in text.replace("fmi2_tours", ""), text
        assert "only fmi3Get…, fmi3GetFMUState, fmi3SetFMUState, fmi3Reset and fmi3FreeInstance" in text, text
    md, d = unpacked("Quadrotor")
    with probe(md, d) as (s, log):
        s.enterInitializationMode()
        s.exitInitializationMode()
        with pytest.raises(Exception):
            s.setFloat64([vr_of(md, "m")], [2.0])
        assert "m is a fixed parameter; it can only be set before fmi3ExitInitializationMode" in log.text()
    with probe(md, d) as (s, log):
        with pytest.raises(Exception):
            s.doStep(0.0, 1e-3)
        assert "fmi3DoStep is not allowed in state Instantiated; allowed in: StepMode" in log.text(), log.text()
