"""The Sensors and Ekf FMUs in fmpy, and the systems that fly on them.

- Sensors through fmpy's FMU2Slave: a static IMU's Allan deviation at short averaging
  times is the configured noise density; each GPS fix shows exactly `gps_latency` after
  its time of validity.
- CircleTrackingWind.ssp and CircleTrackingSensors.ssp in fmpy.ssp, libcosim and the
  native master: the wind reaches the plant; CascadedPid flying on the Ekf's estimate
  stays within 0.15 m RMS per axis, the estimate within 3 cm of the truth.
"""

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from conftest import packaged
from fmi_helpers import Fmu, initialized
from master_helpers import read_csv, run

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from evaluation import masters  # noqa: E402

G = 9.81


@pytest.mark.parametrize("name", ["Sensors", "Ekf"])
def test_validates_in_fmpy_and_against_the_schema(name, tmp_path):
    fmu = packaged(name)
    assert validate_fmu(str(fmu)) == []
    import fmpy

    xsd = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    xml = tmp_path / "md.xml"
    xml.write_bytes(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    done = subprocess.run(["xmllint", "--noout", "--schema", str(xsd), str(xml)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_the_ekf_takes_the_sensors_outputs_and_gives_the_plants():
    sensors, ekf, plant = (Fmu(packaged(n)) for n in ("Sensors", "Ekf", "Quadrotor"))
    out = lambda f: {v.name for v in f.md.modelVariables if v.causality == "output"}
    ins = lambda f: {v.name for v in f.md.modelVariables if v.causality == "input"}
    assert ins(ekf) == out(sensors)
    assert {"x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"} <= out(ekf) & out(plant)
    assert ins(sensors) <= out(plant)


def allan(y, dt, m):
    theta = np.concatenate([[0.0], np.cumsum(y) * dt])
    tau = m * dt
    d = theta[2 * m:] - 2 * theta[m:-m] + theta[:-2 * m]
    return np.sqrt(np.mean(d**2) / (2 * tau**2))


def test_a_static_imu_in_fmpy_has_the_configured_noise_density():
    f = Fmu(packaged("Sensors"))
    n_accel, n_gyro = 0.004, 3.394e-4
    s, _ = initialized(f, {"specific_force_z": G, "accel_turn_on_bias": 0.0, "gyro_turn_on_bias": 0.0})
    vr = [f.vr[n] for n in ("accel_x", "accel_y", "gyro_x", "gyro_z")]
    dt = 1 / 250
    samples = []
    for k in range(30_000):  # 120 s
        samples.append(s.getReal(vr))
        s.doStep(k * dt, dt)
    y = np.array(samples)
    for c, n in enumerate([n_accel, n_accel, n_gyro, n_gyro]):
        m = 25  # τ = 0.1 s: white noise dominates the drift by far
        estimate = allan(y[:, c], dt, m) * np.sqrt(m * dt)
        assert estimate == pytest.approx(n, rel=0.05), (c, estimate, n)
    s.terminate()
    s.freeInstance()


def test_gps_fixes_arrive_their_latency_late():
    f = Fmu(packaged("Sensors"))
    quiet = {"gps_noise_horizontal": 0.0, "gps_noise_vertical": 0.0, "gps_velocity_noise": 0.0}
    s, _ = initialized(f, quiet)
    h = 1e-3
    names = ["gps_x", "gps_time"]
    shown = []
    for k in range(800):
        t = k * h
        s.setReal([f.vr["x"]], [3.0 * t])
        x, time = s.getReal([f.vr[n] for n in names])
        count = s.getInteger([f.vr["gps_count"]])[0]
        shown.append((t, x, time, count))
        s.doStep(t, h)
    for t, x, time, count in shown:
        newest = np.floor((t - 0.11 + 1e-9) / 0.1)
        if newest < 0:
            assert count == 0
        else:
            assert count == newest + 1 and time == pytest.approx(0.1 * newest, abs=1e-12)
            assert x == pytest.approx(3.0 * time, abs=1e-12)
    s.terminate()
    s.freeInstance()


SYSTEMS = ROOT / "target" / "fmu"


def figures(r):
    t = r["time"]
    w = (t >= 3.0 - 1e-9) & (t <= 10.0 + 1e-9)
    rms = [float(np.sqrt(np.mean((r[f"plant.{a}"][w] - r[f"trajectory.{a}_ref"][w]) ** 2))) for a in "xyz"]
    return rms, w


def native(quadfmu_bin, ssp, tmp_path):
    out = tmp_path / f"{ssp.stem}.csv"
    done = run(quadfmu_bin, "run", ssp, "--strict", "--quiet", "--out", out)
    assert done.returncode == 0 and "warning" not in done.stderr, done.stderr
    return read_csv(out)


@pytest.fixture(scope="module")
def sensor_runs(quadfmu_bin, tmp_path_factory):
    ssp = SYSTEMS / "CircleTrackingSensors.ssp"
    tmp = tmp_path_factory.mktemp("sensors")
    return {
        "native": native(quadfmu_bin, ssp, tmp),
        "fmpy_ssp": masters.fmpy_ssp(str(ssp)),
        "libcosim": masters.libcosim(str(ssp)),
    }


@pytest.mark.parametrize("master", ["native", "fmpy_ssp", "libcosim"])
def test_cascaded_pid_flies_on_the_estimate_within_15_cm(sensor_runs, master):
    r = sensor_runs[master]
    rms, w = figures(r)
    assert all(e < 0.15 for e in rms), rms
    estimate = np.sqrt(np.mean(sum((r[f"ekf.{a}"][w] - r[f"plant.{a}"][w]) ** 2 for a in "xyz")))
    assert estimate < 0.03, estimate
    # The controller's inputs are the estimate, not the truth: it sees the estimate's
    # error, and the wind blows.
    assert np.abs(r["wind.wind_x"]).max() > 0.05
    assert not np.array_equal(r["ekf.x"], r["plant.x"])


def test_the_native_master_and_fmpy_ssp_agree_on_the_sensor_system(sensor_runs):
    a, b = sensor_runs["native"], sensor_runs["fmpy_ssp"]
    # fmpy.ssp delays every connection by a step, the native master resolves the
    # feed-through: the same flight to a few millimetres.
    n = min(len(a["time"]), len(b["time"]))
    assert np.max(np.abs(a["plant.x"][:n] - b["plant.x"][:n])) < 0.01


@pytest.mark.parametrize("master", ["native", "fmpy_ssp", "libcosim"])
def test_the_wind_system_blows_the_vehicle_off_the_circle(quadfmu_bin, master, tmp_path):
    ssp = SYSTEMS / "CircleTrackingWind.ssp"
    r = native(quadfmu_bin, ssp, tmp_path) if master == "native" else masters.RUNNERS[master](str(ssp))
    rms, _ = figures(r)
    # Moderate Dryden turbulence (σ_u ≈ 3 m/s near the ground): Table 2's gains leave
    # tenths of a metre, ten times the ideal world's 3 cm.
    assert max(rms) > 0.3, rms
    speed = np.sqrt(sum(r[f"wind.wind_{a}"] ** 2 for a in "xyz"))
    assert 1.0 < speed.std() < 6.0 and speed.max() > 5.0
