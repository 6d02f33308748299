"""The further control laws as FMUs: each validates in fmpy and against fmpy's schema,
and flies the seed circle from an SSP (the CascadedPid swapped out by name) in fmpy.ssp,
libcosim and the native master within RMS 0.02 m per axis over 3-10 s."""

import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import DROP_IN, packaged
from evaluation import masters
from evaluation.metrics import tracking_metrics
from master_helpers import make_ssp, read_csv, run

# Every drop-in law beside the seed's, which the SSPs swap out.
CONTROLLERS = [name for name in DROP_IN if name != "CascadedPid"]
BOUND = 0.02


@pytest.fixture(scope="module")
def systems(tmp_path_factory, trajectory_fmu, quadrotor_fmu):
    where = tmp_path_factory.mktemp("controllers")
    return {
        name: make_ssp(where / f"{name}.ssp", trajectory=trajectory_fmu, controller=packaged(name),
                       plant=quadrotor_fmu)
        for name in CONTROLLERS
    }


@pytest.mark.parametrize("name", CONTROLLERS)
def test_fmpy_validation_is_clean(name):
    assert validate_fmu(str(packaged(name))) == []


@pytest.mark.parametrize("name", CONTROLLERS)
def test_model_description_passes_xmllint_with_fmpys_schema(name, tmp_path):
    import pathlib

    import fmpy

    xsd = pathlib.Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    xml = tmp_path / f"{name}.xml"
    xml.write_bytes(zipfile.ZipFile(packaged(name)).read("modelDescription.xml"))
    done = subprocess.run(["xmllint", "--noout", "--schema", str(xsd), str(xml)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("name", CONTROLLERS)
def test_the_ports_are_those_of_cascaded_pid(name, controller_fmu):
    """A drop-in: every CascadedPid input and output exists with the same causality."""
    from fmpy import read_model_description

    ports = lambda path: {v.name: v.causality for v in read_model_description(str(path)).modelVariables
                          if v.causality in ("input", "output")}
    theirs, ours = ports(controller_fmu), ports(packaged(name))
    assert {k: ours.get(k) for k in theirs} == theirs


@pytest.mark.parametrize("master", ["fmpy_ssp", "libcosim"])
@pytest.mark.parametrize("name", CONTROLLERS)
def test_flies_the_seed_circle_in_an_independent_master(name, master, systems):
    metrics = tracking_metrics(masters.RUNNERS[master](systems[name]))
    for axis in "xyz":
        assert metrics[f"rms_{axis}"] <= BOUND, (name, master, metrics)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_flies_the_seed_circle_in_the_native_master(name, systems, quadfmu_bin, tmp_path):
    out = tmp_path / f"{name}.csv"
    done = run(quadfmu_bin, "run", systems[name], "--out", out)
    assert done.returncode == 0, done.stderr
    rows = read_csv(out)
    metrics = tracking_metrics({
        "time": rows["time"],
        **{f"{a}_ref": rows[f"trajectory.{a}_ref"] for a in ("x", "y", "z", "psi")},
        **{a: rows[f"plant.{a}"] for a in ("x", "y", "z", "psi")},
    })
    for axis in "xyz":
        assert metrics[f"rms_{axis}"] <= BOUND, (name, metrics)


def test_mpc_reports_its_solve_time(quadfmu_bin, systems, tmp_path):
    out = tmp_path / "mpc.csv"
    done = run(quadfmu_bin, "run", systems["Mpc"], "--out", out, "--stop", "1")
    assert done.returncode == 0, done.stderr
    solve = read_csv(out)["controller.solve_time"]
    assert (solve[1:] > 0).all() and np.median(solve[1:]) < 0.01


def test_min_snap_waypoints_come_from_the_fmus_resources(trajectory_fmu):
    """shape = min_snap reads resources/waypoints.csv of the FMU: at each waypoint time the
    reference is at the waypoint, at rest at both ends."""
    waypoints = np.loadtxt(zipfile.ZipFile(trajectory_fmu).open("resources/waypoints.csv"), delimiter=",",
                           skiprows=3)
    r = simulate_fmu(str(trajectory_fmu), stop_time=10.0, step_size=0.01, output_interval=0.01,
                     start_values={"shape": 7})
    for t, x, y, z in waypoints:
        i = int(round(t / 0.01))
        assert abs(r["time"][i] - t) < 1e-9
        assert np.allclose([r["x_ref"][i], r["y_ref"][i], r["z_ref"][i]], [x, y, z], atol=1e-6)
    for i in (0, -1):
        assert abs(r["vx_ref"][i]) < 1e-6 and abs(r["jy_ref"][i]) < 1e-6


def test_min_snap_inline_waypoints_and_a_missing_file(trajectory_fmu):
    r = simulate_fmu(str(trajectory_fmu), stop_time=4.0, step_size=0.01, output_interval=0.01,
                     start_values={"shape": 7, "waypoints": "0 0 0 1; 4 2 0 1"})
    assert abs(r["x_ref"][200] - 1.0) < 1e-9 and abs(r["x_ref"][-1] - 2.0) < 1e-9
    with pytest.raises(Exception):
        simulate_fmu(str(trajectory_fmu), stop_time=1.0, step_size=0.01,
                     start_values={"shape": 7, "waypoints_file": "missing.csv"})
