"""The seed scenario: CascadedPid + Trajectory + Quadrotor wired by CircleTracking.ssp,
run in three masters and both plant dynamics modes."""

import math
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from evaluation import masters
from evaluation.metrics import tracking_metrics
from evaluation.seed_scenario import MODES, run_all
from fmi_helpers import HOVER_SPEED, Fmu, in_initialization

# Issue bounds for the seed scenario over 3-10 s.
BOUNDS = {"rms_x": 0.04, "rms_y": 0.04, "rms_z": 0.03, "max_yaw": 0.05}


@pytest.fixture(scope="module")
def runs(circle_tracking_ssp):
    return run_all(circle_tracking_ssp)


@pytest.fixture(scope="module")
def results(runs):
    return {key: tracking_metrics(run) for key, run in runs.items()}


@pytest.mark.parametrize("name", ["CascadedPid", "Trajectory", "Quadrotor"])
def test_fmpy_validation_is_clean(name, controller_fmu, trajectory_fmu, quadrotor_fmu):
    path = {"CascadedPid": controller_fmu, "Trajectory": trajectory_fmu, "Quadrotor": quadrotor_fmu}[name]
    assert validate_fmu(str(path)) == []


def test_model_descriptions_pass_xmllint_with_fmpys_schema(controller_fmu, trajectory_fmu, quadrotor_fmu, tmp_path):
    import fmpy

    xsd = pathlib_of(fmpy) / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    for fmu in (controller_fmu, trajectory_fmu, quadrotor_fmu):
        xml = tmp_path / f"{fmu.stem}.xml"
        xml.write_bytes(zipfile.ZipFile(fmu).read("modelDescription.xml"))
        done = subprocess.run(["xmllint", "--noout", "--schema", str(xsd), str(xml)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr


def pathlib_of(module):
    import pathlib

    return pathlib.Path(module.__file__).parent


def test_ssp_validates_against_the_ssp_schema(circle_tracking_ssp, tmp_path):
    from pyssp_standard.ssp import SSP

    copy = tmp_path / "CircleTracking.ssp"
    shutil.copy(circle_tracking_ssp, copy)
    with SSP(copy, mode="r") as ssp:
        with ssp.system_structure as ssd:
            ssd.__check_compliance__()  # raises on a schema violation
            problems = ssd.check_connections(unconnected_inputs=True, connector_not_in_system=True)
            # The only open inputs are the plant's wind and ESC throttles, whose values the
            # system states.
            assert problems == ([f"Input connector has no inbound connections: plant.wind_{a}" for a in "xyz"]
                                + [f"Input connector has no inbound connections: plant.throttle[{i}]" for i in range(1, 5)])
            assert len(ssd.connections()) == 26
    text = zipfile.ZipFile(circle_tracking_ssp).read("SystemStructure.ssd").decode()
    for a in "xyz":
        assert f'<ssv:Parameter name="wind_{a}"><ssv:Real value="0.0" unit="m/s"/></ssv:Parameter>' in text
    for i in range(1, 5):
        assert f'<ssv:Parameter name="throttle[{i}]"><ssv:Real value="0.0" unit="1"/></ssv:Parameter>' in text
    # fmpy's own reader validates against its bundled XSD as well.
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(circle_tracking_ssp), validate=True)
    assert [e.name for e in ssd.system.elements] == ["trajectory", "controller", "plant"]


def test_ssp_carries_the_masters_annotations(circle_tracking_ssp):
    text = zipfile.ZipFile(circle_tracking_ssp).read("SystemStructure.ssd").decode()
    assert '<oms:FixedStepMaster description="oms-ma" stepSize="0.001"' in text
    assert '<osp:FixedStepAlgorithm baseStepSize="0.001"/>' in text
    assert 'startTime="0.0" stopTime="10.0"' in text
    names = zipfile.ZipFile(circle_tracking_ssp).namelist()
    assert {"resources/Quadrotor.fmu", "resources/CascadedPid.fmu", "resources/Trajectory.fmu"} <= set(names)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("master", masters.MASTERS)
def test_seed_scenario_meets_the_bounds(results, mode, master):
    r = results[(mode, master)]
    for key, bound in BOUNDS.items():
        assert r[key] <= bound, f"{key} = {r[key]:.4f} > {bound} ({mode}, {master})"
    # The climb reaches 1 m and settles within the run.
    assert 0.0 < r["overshoot_pct"] < 30.0
    assert r["settling_s"] < 10.0


def test_masters_agree_within_the_coupling_band(runs, results):
    """The feed-through-resolved loop vs the Jacobi masters differ by one 1 ms step of delay per connection.
    At the circle's 1 m/s that shifts the reference by 1 mm and adds ~0.02 rad of phase at
    the attitude loop's ~20 rad/s; the trajectories stay within 5 mm / 1 mrad, and the
    metrics within 1 mm (RMS) and 0.2 s (settling)."""
    t = np.linspace(0.01, 10.0, 2000)
    for mode in MODES:
        reference = runs[(mode, "feedthrough_loop")]
        for master in ("fmpy_ssp", "libcosim"):
            run = runs[(mode, master)]
            for var, band in (("x", 5e-3), ("y", 5e-3), ("z", 5e-3), ("psi", 1e-3)):
                a = np.interp(t, reference["time"], reference[var])
                b = np.interp(t, run["time"], run[var])
                assert np.max(np.abs(a - b)) < band, f"{mode} {master} {var}"
            for key in ("rms_x", "rms_y", "rms_z"):
                assert abs(results[(mode, master)][key] - results[(mode, "feedthrough_loop")][key]) < 1e-3
            assert abs(results[(mode, master)]["settling_s"] - results[(mode, "feedthrough_loop")]["settling_s"]) < 0.2
    # The masters are not trivially identical: Jacobi really does add a delay.
    a, b = runs[("rigid_body", "feedthrough_loop")], runs[("rigid_body", "fmpy_ssp")]
    assert np.max(np.abs(np.interp(t, a["time"], a["z"]) - np.interp(t, b["time"], b["z"]))) > 1e-6


def test_the_dynamics_modes_differ_where_the_models_do(results):
    # With Jx = Jy the seed's yaw equation has no coupling, so yaw stays exactly 0; the
    # rigid body's kinematics couple roll and pitch into yaw.
    assert results[("seed", "feedthrough_loop")]["max_yaw"] < 1e-12
    assert results[("rigid_body", "feedthrough_loop")]["max_yaw"] > 1e-5


def test_without_accel_feedforward_the_circle_lags_as_design_predicts(circle_tracking_ssp):
    """Seed erratum 3 (docs/conventions.md): without the reference acceleration a 1 rad/s unit circle lags by about
    0.3 m. For the linearised loop E/R = s³/(s³ + Kd s² + Kp s + Ki) at s = j·1 rad/s."""
    run = masters.feedthrough_loop(str(circle_tracking_ssp), {"controller.accel_feedforward": False})
    r = tracking_metrics(run)
    kp, ki, kd, w = 2.5, 0.05, 1.8, 1.0
    predicted = w**3 / math.hypot(ki - kd * w * w, kp * w - w**3) / math.sqrt(2)
    for key in ("rms_x", "rms_y"):
        assert abs(r[key] - predicted) < 0.15 * predicted, (key, r[key], predicted)
    assert r["rms_x"] > 5 * BOUNDS["rms_x"]


@pytest.fixture(scope="module")
def controller(controller_fmu):
    f = Fmu(controller_fmu)
    yield f
    f.close()


def initialized(fmu):
    s, log = in_initialization(fmu)
    s.exitInitializationMode()
    return s


def test_controller_at_zero_error_commands_hover_through_the_fmu(controller):
    s = initialized(controller)
    vr = controller.vr
    s.setReal([vr["x_ref"], vr["x"], vr["z_ref"], vr["z"]], [0.7, 0.7, 1.5, 1.5])
    cmd = s.getReal([vr[f"omega_cmd[{i}]"] for i in range(1, 5)])
    assert np.allclose(cmd, HOVER_SPEED, rtol=0, atol=1e-9), cmd
    s.freeInstance()


def test_controller_feeds_through_without_a_step(controller):
    s = initialized(controller)
    vr = controller.vr
    before = s.getReal([vr["theta_des"], vr["u1"]])
    s.setReal([vr["x_ref"], vr["z_ref"]], [1.0, 1.0])
    after = s.getReal([vr["theta_des"], vr["u1"]])
    assert before[0] == 0.0 and after[0] > 0.2  # +e_x pitches toward +x at once
    assert after[1] > before[1]  # +e_z raises the thrust at once
    s.freeInstance()


def test_controller_declares_its_feedthrough(controller):
    """fmpy reads the exact dependencies: the rotor commands depend on every input, the
    yaw moment on three (test_fmi_conformance perturbs each input to check them all)."""
    md = controller.md
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    # Less the six error integrals every output also lists (its Model Exchange states).
    deps = {u.variable.name: {d.name for d in u.dependencies if not d.name.startswith("integral_")}
            for u in md.outputs}
    assert all(deps[f"omega_cmd[{i}]"] == inputs for i in range(1, 5))
    assert deps["u4"] == {"psi_ref", "psi", "r"}
    assert deps["u1"] == {"z_ref", "vz_ref", "az_ref", "z", "vz", "phi", "theta"}
