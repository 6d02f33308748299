"""Quadrotor.fmu as FMI 2.0 Model Exchange, one archive with Co-Simulation: fmpy's own
solver (CVode) integrates its 19 states. The hover is exact; a drop follows z0 − g·t²/2
and stops on the ground at the touchdown event; a manoeuvre and a lift-off agree with the
Co-Simulation FMU (RK4 at 1 ms), with a motor lag and with ideal motors (the default);
saturation clamps; what Model Exchange cannot do is refused with a message naming the
value that works."""

import pathlib
import re
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import packaged, with_its_stack
from master_helpers import PACKAGE as PACKAGE_BIN

G = 9.81
HOVER = (1.2 * G / (4 * 1.5e-5)) ** 0.5
LAG = {"motor_time_constant": 0.02}
POSE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz"]


def on_grid(r, grid):
    """The rows of `r` at the times of `grid` (fmpy adds a row at each event: the last)."""
    i = np.searchsorted(r["time"], grid["time"], side="right") - 1
    assert np.all(np.abs(r["time"][i] - grid["time"]) < 1e-9)
    return r[i]


def me(start, stop, **kw):
    return simulate_fmu(str(packaged("Quadrotor")), fmi_type="ModelExchange", stop_time=stop,
                        start_values={**LAG, **start}, output_interval=0.01, relative_tolerance=1e-10, **kw)


def cs(start, stop, output):
    return simulate_fmu(str(packaged("Quadrotor")), fmi_type="CoSimulation", stop_time=stop,
                        start_values={**LAG, **start}, output_interval=0.01, step_size=1e-3, output=output)


def test_one_archive_is_both_and_validates(tmp_path):
    import fmpy

    fmu = packaged("Quadrotor")
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.numberOfEventIndicators == 10 and len(md.derivatives) == 19
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states[:3] == ["body.x", "body.y", "body.z"] and states[-1] == "battery.v1"
    xsd = pathlib.Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    xml = tmp_path / "md.xml"
    xml.write_bytes(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    done = subprocess.run(["xmllint", "--noout", "--schema", str(xsd), str(xml)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    # The inputs keep their value references: the Model Exchange rows come after them all.
    vr = {v.name: v.valueReference for v in md.modelVariables}
    assert vr["omega_cmd[1]"] == 0 and vr["wind_z"] < vr["body.x"]


def test_the_hover_is_exact():
    speeds = {f"omega_cmd[{i}]": HOVER for i in range(1, 5)}
    r = me({"z0": 1.0, **speeds}, 5.0, output=POSE)
    assert np.all(r["z"] == 1.0) and np.all(r["x"] == 0.0) and np.all(r["y"] == 0.0)
    assert np.all(r["phi"] == 0.0) and np.all(r["vz"] == 0.0)


def test_a_drop_is_free_fall_then_rests_on_the_ground():
    r = me({"z0": 10.0}, 2.0, output=["z", "vz", "az"])
    t, z = r["time"], r["z"]
    touchdown = np.sqrt(2 * 10.0 / G)
    flying = t < touchdown - 1e-3
    assert np.max(np.abs(z[flying] - (10.0 - G * t[flying] ** 2 / 2))) < 1e-6
    after = t > touchdown + 1e-3
    assert np.all(z[after] == 0.0) and np.all(r["vz"][after] == 0.0) and np.all(r["az"][after] == 0.0)


def test_a_manoeuvre_agrees_with_co_simulation():
    # More thrust on the counter-clockwise pair: a climb and a yaw spin-up; a tilt from
    # rotors 2 and 4 over 1 and 3.
    # (Gentle: it stays off the ground, where the Co-Simulation contact acts at step ends.)
    start = {"z0": 1.0, "omega_cmd[1]": 1.002 * HOVER, "omega_cmd[2]": 1.004 * HOVER,
             "omega_cmd[3]": 0.999 * HOVER, "omega_cmd[4]": 1.0 * HOVER}
    b = cs(start, 2.0, POSE)
    a = on_grid(me(start, 2.0, output=POSE), b)
    for k in POSE:
        scale = max(1.0, np.max(np.abs(b[k])))
        assert np.max(np.abs(a[k] - b[k])) < 1e-6 * scale, (k, np.max(np.abs(a[k] - b[k])))
    assert abs(b["psi"][-1]) > 0.05 and abs(b["theta"][-1]) > 0.01 and b["z"].min() > 0.5  # it moved


def test_it_lifts_off_the_ground_when_the_rotors_can():
    start = {f"omega_cmd[{i}]": 1.05 * HOVER for i in range(1, 5)}
    b = cs(start, 1.5, ["z", "vz"])
    a = on_grid(me(start, 1.5, output=["z", "vz"]), b)
    assert a["z"][0] == 0.0 and a["z"][-1] > 0.1
    assert np.max(np.abs(a["z"] - b["z"])) < 1e-6


def test_commands_beyond_omega_max_are_clamped():
    start = {"z0": 50.0, "omega_max": 500.0, **{f"omega_cmd[{i}]": 900.0 for i in range(1, 5)}}
    r = me(start, 1.0, output=["omega[1]", "omega[4]"])
    assert abs(r["omega[1]"][-1] - 500.0) < 1e-6 and np.all(r["omega[4]"] <= 500.0 + 1e-9)


def test_the_default_parameters_run_as_model_exchange():
    """Every ME importer starts here: the FMU with its own start values (ideal motors, on
    the ground, rotors off) simulates, and rests where it stands."""
    r = simulate_fmu(str(packaged("Quadrotor")), fmi_type="ModelExchange", stop_time=1.0)
    assert np.all(r["z"] == 0.0) and np.all(r["x"] == 0.0) and np.all(r["vz"] == 0.0)


def test_ideal_motors_follow_the_command_at_once_and_agree_with_co_simulation():
    """motor_time_constant = 0 (the default) as Model Exchange: the rotor speeds are the
    clamped commands at every instant (a feed-through the ModelStructure declares), and a
    manoeuvre is the Co-Simulation one."""
    ideal = {"motor_time_constant": 0.0}
    start = {**ideal, "z0": 1.0, "omega_cmd[1]": 1.002 * HOVER, "omega_cmd[2]": 1.004 * HOVER,
             "omega_cmd[3]": 0.999 * HOVER, "omega_cmd[4]": 1.0 * HOVER}
    b = cs(start, 2.0, POSE + ["omega[1]"])
    a = on_grid(me(start, 2.0, output=POSE + ["omega[1]"]), b)
    for k in POSE:
        scale = max(1.0, np.max(np.abs(b[k])))
        assert np.max(np.abs(a[k] - b[k])) < 1e-6 * scale, (k, np.max(np.abs(a[k] - b[k])))
    assert np.all(a["omega[1]"] == 1.002 * HOVER)
    md = read_model_description(str(packaged("Quadrotor")))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    assert "omega_cmd[1]" in deps["omega[1]"] and "omega_cmd[2]" not in deps["omega[1]"]
    assert {f"omega_cmd[{i}]" for i in range(1, 5)} <= set(deps["az"])


@pytest.mark.parametrize("start, why", [
    ({"dynamics": 1}, "dynamics = seed integrates Euler angles and is Co-Simulation only; "
                      "Model Exchange integrates the rigid body (dynamics = rigid_body)"),
])
def test_what_model_exchange_cannot_do_is_refused_with_a_reason(start, why):
    messages = []
    with pytest.raises(Exception):
        simulate_fmu(str(packaged("Quadrotor")), fmi_type="ModelExchange", stop_time=0.1,
                     start_values={**LAG, **start}, debug_logging=True,
                     logger=lambda *args: messages.append(args[-1].decode() if isinstance(args[-1], bytes) else str(args[-1])))
    assert any(why in m for m in messages), messages


def model(tmp_path):
    """A Model Exchange instance of the Quadrotor through fmpy's low-level API, its log
    collected."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Model

    from fmi_helpers import LogCapture

    fmu = packaged("Quadrotor")
    md = read_model_description(str(fmu))
    m = FMU2Model(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path)),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    log = LogCapture()
    m.instantiate(callbacks=log.callbacks)
    m.log = log
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return m, vr


def test_the_call_sequence_of_model_exchange(tmp_path):
    """By hand, as FMI 2.0 §3.2.3 orders it: states, derivatives and event indicators in
    their modes; an explicit Euler step of the master's own; wrong modes and sizes refused."""
    from ctypes import c_double

    from fmpy.fmi1 import FMICallException

    m, vr = model(tmp_path)
    array = lambda n: (c_double * n)()
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.setReal([vr["z0"], vr["motor_time_constant"]], [2.0, 0.02])
    m.exitInitializationMode()
    m.newDiscreteStates()
    m.enterContinuousTimeMode()
    x, dx, z = array(19), array(19), array(10)
    m.getContinuousStates(x, 19)
    assert x[2] == 2.0 and x[6] == 1.0  # z, quaternion w
    m.getDerivatives(dx, 19)
    assert dx[5] == pytest.approx(-G) and dx[2] == 0.0  # falling from rest
    # A master's explicit Euler step of 10 ms.
    m.setTime(0.01)
    stepped = array(19)
    for k in range(19):
        stepped[k] = x[k] + 0.01 * dx[k]
    m.setContinuousStates(stepped, 19)
    assert m.getReal([vr["vz"]])[0] == pytest.approx(-G * 0.01)
    m.getEventIndicators(z, 10)
    assert z[0] == pytest.approx(2.0)  # height above the ground
    enter, terminate = m.completedIntegratorStep()
    assert not enter and not terminate
    with pytest.raises(FMICallException):
        m.getDerivatives(dx, 16)  # the wrong number of states
    assert "16 derivatives announced; Quadrotor has 19" in m.log.text()
    m.freeInstance()
    m, vr = model(tmp_path / "again")
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.setReal([vr["motor_time_constant"]], [0.02])
    m.exitInitializationMode()
    with pytest.raises(FMICallException):
        m.setContinuousStates(x, 19)  # Event Mode: only in Continuous-Time Mode
    assert "not allowed in state EventMode; allowed in: ContinuousTimeMode" in m.log.text()
    m.freeInstance()


def test_a_co_simulation_instance_has_no_model_exchange_functions(tmp_path):
    from ctypes import c_double, c_size_t, c_void_p

    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    fmu = packaged("Quadrotor")
    md = read_model_description(str(fmu))
    from fmi_helpers import LogCapture

    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cs")
    log = LogCapture()
    s.instantiate(callbacks=log.callbacks)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    status = s.dll.fmi2GetDerivatives(c_void_p(s.component), (c_double * 19)(), c_size_t(19))
    assert status == 3  # fmi2Error
    assert "is a Model Exchange function; this instance was made for Co-Simulation" in log.text()
    s.freeInstance()


def test_the_trajectory_is_model_exchange_too():
    fmu = str(packaged("Trajectory"))
    assert validate_fmu(fmu) == []
    a = simulate_fmu(fmu, fmi_type="ModelExchange", stop_time=10, output_interval=0.01)
    b = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=10, output_interval=0.01)
    for k in ("x_ref", "y_ref", "z_ref", "vx_ref", "ax_ref"):
        assert np.array_equal(a[k], b[k]), k


def seed_system(tmp_path, name, *extra):
    from master_helpers import PACKAGE

    fmus = packaged("Quadrotor").parent
    out = tmp_path / f"{name}.ssp"
    done = subprocess.run([str(PACKAGE), "ssp", str(out), "--name", name, f"trajectory={fmus / 'Trajectory.fmu'}",
                           f"controller={fmus / 'CascadedPid.fmu'}", f"plant={fmus / 'Quadrotor.fmu'}",
                           "--set", "plant.motor_time_constant=0.02", *extra], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return out


def test_the_native_master_integrates_a_model_exchange_plant(quadfmu_bin, tmp_path):
    """The seed scenario with the plant as Model Exchange (implementation="ModelExchange",
    the master's RK4 at 1 ms) flies as the Co-Simulation plant does, to 1e-8 m."""
    from master_helpers import read_csv, run

    me_ssp = seed_system(tmp_path, "SeedME", "--exchange", "plant")
    assert 'implementation="ModelExchange"' in zipfile.ZipFile(me_ssp).read("SystemStructure.ssd").decode()
    cs_ssp = seed_system(tmp_path, "SeedCS")
    runs = {}
    for label, ssp in (("me", me_ssp), ("cs", cs_ssp)):
        done = run(quadfmu_bin, "run", ssp, "--strict", "--out", tmp_path / f"{label}.csv")
        assert done.returncode == 0, done.stderr
        runs[label] = (read_csv(tmp_path / f"{label}.csv"), done.stdout)
    (a, printed), (b, _) = runs["me"], runs["cs"]
    for k in ("plant.x", "plant.y", "plant.z", "plant.phi", "plant.theta", "plant.psi"):
        assert np.max(np.abs(a[k] - b[k])) < 1e-8, k
    t = a["time"]
    w = (t >= 3.0 - 1e-9) & (t <= 10.0 + 1e-9)
    for axis, bound in (("x", 0.04), ("y", 0.04), ("z", 0.03)):
        e = a[f"plant.{axis}"][w] - a[f"trajectory.{axis}_ref"][w]
        assert np.sqrt(np.mean(e ** 2)) < bound, axis
    assert "RMS x error" in printed


ALL = sorted(packaged("Quadrotor").parent.glob("*.fmu"))
STARTS = {
    "Quadrotor": {**LAG, "z0": 1.0, "omega_cmd[1]": 1.01 * HOVER, "omega_cmd[2]": HOVER,
                  "omega_cmd[3]": HOVER, "omega_cmd[4]": HOVER},
    "Wind": {"w20": 15.4, "z": 10.0},  # Dryden turbulence: random numbers drawn per step
    "CascadedPid": {"x_ref": 0.3, "z_ref": 1.0},  # an error to integrate
}


@pytest.mark.parametrize("fmu", ALL, ids=[f.stem for f in ALL])
def test_every_fmu_is_model_exchange_and_gives_its_co_simulation_values(fmu):
    """Every FMU validates as Model Exchange too and, simulated so by fmpy, gives at each
    sample the values of its Co-Simulation at 1 ms: the sampled-data models (the other
    controllers, wind, sensors, estimator, world) step once per time event; the Quadrotor,
    CascadedPid's integrals and the Trajectory are integrated and evaluated."""
    assert validate_fmu(str(fmu)) == []
    assert read_model_description(str(fmu)).modelExchange is not None
    fmu = with_its_stack(fmu)
    start = STARTS.get(fmu.stem, {})
    a = simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=0.2, output_interval=1e-3,
                     start_values=start, relative_tolerance=1e-10)
    b = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=0.2, output_interval=1e-3,
                     start_values=start, step_size=1e-3)
    a = on_grid(a, b)
    # The Quadrotor: CVode against RK4. CascadedPid: its integrals are continuous states in
    # ME, Euler sums of held errors in CS (the pitch integral grows quadratically here: 2e-7).
    # The others step the same way in both.
    scale = 1e-6 if fmu.stem in ("Quadrotor", "CascadedPid") else 1e-12
    for name in b.dtype.names:
        if name in ("time", "solve_time"):
            continue
        x, y = a[name].astype(float), b[name].astype(float)
        assert np.max(np.abs(x - y)) <= scale * max(1.0, np.max(np.abs(y))), (fmu.stem, name)


def co_simulation_only(tmp_path):
    """CascadedPid.fmu without its <ModelExchange> element: a Co-Simulation-only FMU."""
    from master_helpers import rewrite_member

    return rewrite_member(packaged("CascadedPid"), tmp_path / "CascadedPid.fmu", "modelDescription.xml",
                          lambda text: re.sub(r"\s*<ModelExchange [^>]*/>", "", text))


def test_co_simulation_only_fmus_refuse_model_exchange(tmp_path):
    fmu = co_simulation_only(tmp_path)
    assert read_model_description(str(fmu)).modelExchange is None
    done = subprocess.run([str(PACKAGE_BIN), "ssp", str(tmp_path / "x.ssp"), f"controller={fmu}",
                           "--exchange", "controller"], capture_output=True, text=True)
    assert done.returncode != 0 and "is not a Model Exchange FMU" in done.stderr


def test_the_master_refuses_model_exchange_of_a_co_simulation_only_fmu(quadfmu_bin, tmp_path):
    """A hand-written SSD asking for Model Exchange of an FMU without it."""
    from master_helpers import run

    fmu = co_simulation_only(tmp_path)
    fmus = packaged("Quadrotor").parent
    good = tmp_path / "Seed.ssp"
    done = subprocess.run([str(PACKAGE_BIN), "ssp", str(good), f"trajectory={fmus / 'Trajectory.fmu'}",
                           f"controller={fmu}", f"plant={fmus / 'Quadrotor.fmu'}"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    bad = tmp_path / "Bad.ssp"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                data = data.replace(b'<ssd:Component name="controller" type="application/x-fmu-sharedlibrary"',
                                    b'<ssd:Component name="controller" type="application/x-fmu-sharedlibrary" '
                                    b'implementation="ModelExchange"')
            dst.writestr(item, data)
    done = run(quadfmu_bin, "run", bad, "--quiet")
    assert done.returncode == 1
    assert "asks for Model Exchange" in done.stderr and "no <ModelExchange>" in done.stderr, done.stderr


def test_the_pid_integrals_are_continuous_states():
    """CascadedPid as Model Exchange: six error integrals as states (d/dt ∫e = e), the
    anti-windup bound an event. With a held 0.3 m x error and a 1 m z error, ∫e_x = 0.3·t
    and ∫e_z = t until it meets integral_limit_z = 0.5 at t = 0.5 s, where it stays."""
    fmu = packaged("CascadedPid")
    md = read_model_description(str(fmu))
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states == [f"integral_{c}" for c in ("x", "y", "z", "phi", "theta", "psi")]
    assert md.numberOfEventIndicators == 12
    r = simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=1.0, output_interval=0.01,
                     start_values={"x_ref": 0.3, "z_ref": 1.0}, relative_tolerance=1e-10,
                     output=["integral_x", "integral_z", "integral_y", "omega_cmd[1]"])
    t = r["time"]
    assert np.allclose(r["integral_x"], 0.3 * t, rtol=1e-9, atol=1e-12)
    assert np.allclose(r["integral_z"], np.minimum(t, 0.5), rtol=1e-9, atol=1e-9)
    assert np.all(r["integral_z"][t > 0.5 + 1e-9] == 0.5) and np.all(r["integral_y"] == 0.0)


def test_the_native_master_integrates_the_controller_as_model_exchange(quadfmu_bin, tmp_path):
    """The seed scenario with the controller's integrals integrated by the master (RK4 in
    1 ms sub-steps, inputs held) flies as the Co-Simulation controller does (its Euler
    integrals), and with the plant as Model Exchange too."""
    from master_helpers import read_csv, run

    runs = {}
    for label, extra in (("cs", ()), ("me", ("--exchange", "controller")),
                         ("both", ("--exchange", "controller", "--exchange", "plant"))):
        ssp = seed_system(tmp_path, f"Seed_{label}", *extra)
        done = run(quadfmu_bin, "run", ssp, "--strict", "--out", tmp_path / f"{label}.csv")
        assert done.returncode == 0, done.stderr
        runs[label] = read_csv(tmp_path / f"{label}.csv")
    for label in ("me", "both"):
        for k in ("plant.x", "plant.y", "plant.z"):
            assert np.max(np.abs(runs[label][k] - runs["cs"][k])) < 1e-5, (label, k)  # 1.2e-6 m
        t = runs[label]["time"]
        w = (t >= 3.0 - 1e-9) & (t <= 10.0 + 1e-9)
        for axis, bound in (("x", 0.04), ("y", 0.04), ("z", 0.03)):
            e = runs[label][f"plant.{axis}"][w] - runs[label][f"trajectory.{axis}_ref"][w]
            assert np.sqrt(np.mean(e ** 2)) < bound, (label, axis)


def test_a_sampled_error_derivative_is_refused_in_model_exchange():
    with pytest.raises(Exception):
        simulate_fmu(str(packaged("CascadedPid")), fmi_type="ModelExchange", stop_time=0.01,
                     start_values={"derivative_on_measurement": False})


def test_dopri5_locates_the_touchdown_event(quadfmu_bin, tmp_path):
    """A drop from 10 m at 2 m/s sideways: the touchdown stops the body where it lands,
    x = 2·√(2·10/g). `--solver dopri5` locates the event to 1e-10 s (x to 1e-9 m); rk4
    takes it at the end of its 1 ms sub-step (x 0.3 mm long)."""
    from master_helpers import PACKAGE, read_csv, run

    ssp = tmp_path / "drop.ssp"
    done = subprocess.run([str(PACKAGE), "ssp", str(ssp), f"plant={packaged('Quadrotor')}", "--exchange", "plant",
                           "--set", "plant.z0=10", "--set", "plant.vx0=2", "--set", "plant.motor_time_constant=0.02"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    landed = 2.0 * np.sqrt(2 * 10.0 / G)
    error = {}
    for solver in ("rk4", "dopri5"):
        out = tmp_path / f"{solver}.csv"
        done = run(quadfmu_bin, "run", ssp, "--solver", solver, "--stop", "2", "--out", out, "--quiet")
        assert done.returncode == 0, done.stderr
        r = read_csv(out)
        assert r["plant.z"][-1] == 0.0 and r["plant.vx"][-1] == 0.0
        error[solver] = r["plant.x"][-1] - landed
    assert abs(error["dopri5"]) < 1e-9, error
    assert 1e-4 < error["rk4"] < 2e-3 * 2.0, error


def test_dopri5_flies_the_seed_scenario_as_rk4(quadfmu_bin, tmp_path):
    from master_helpers import read_csv, run

    ssp = seed_system(tmp_path, "SeedME", "--exchange", "plant", "--exchange", "controller")
    runs = {}
    for solver in ("rk4", "dopri5"):
        out = tmp_path / f"{solver}.csv"
        done = run(quadfmu_bin, "run", ssp, "--solver", solver, "--tolerance", "1e-9", "--out", out, "--quiet")
        assert done.returncode == 0, done.stderr
        runs[solver] = read_csv(out)
    for k in ("plant.x", "plant.y", "plant.z", "plant.psi"):
        assert np.max(np.abs(runs["dopri5"][k] - runs["rk4"][k])) < 1e-6, k
