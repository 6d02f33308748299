"""`quadfmu run`: the native master, against fmpy, with third-party FMUs, and its errors."""

import os
import pathlib
import re
import sys
import zipfile

import numpy as np
import pytest

from evaluation import masters
from evaluation.metrics import tracking_metrics

from master_helpers import build_pythonfmu, make_ssp, read_csv, rewrite_member, run


def test_run_without_arguments_prints_the_seed_table(quadfmu_bin, tmp_path):
    done = run(quadfmu_bin, "run", "--out", tmp_path / "seed.csv", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "| metric" in done.stdout and "seed Table 3" in done.stdout
    rms_x = float(re.search(r"RMS x error, 3-10 s \[m\]\s*\|\s*0\.0320\s*\|\s*([0-9.]+)", done.stdout).group(1))
    assert 0.01 < rms_x <= 0.04
    csv = read_csv(tmp_path / "seed.csv")
    assert len(csv["time"]) == 10001 and csv["time"][-1] == pytest.approx(10.0)
    for column in ("trajectory.x_ref", "controller.omega_cmd[1]", "controller.u1", "plant.z", "plant.omega[4]"):
        assert column in csv


def native_run(quadfmu_bin, ssp, tmp_path, algorithm, *more):
    out = tmp_path / f"{algorithm}.csv"
    done = run(quadfmu_bin, "run", ssp, "--out", out, "--algorithm", algorithm, "--quiet", *more)
    assert done.returncode == 0, done.stderr
    return read_csv(out)


def agree(native, other, tolerance, expect_columns=60):
    compared = 0
    for column, values in native.items():
        if column in other and column != "time":
            assert np.max(np.abs(values - other[column])) <= tolerance, column
            compared += 1
    assert compared == expect_columns  # every output of the three FMUs
    assert np.max(np.abs(native["time"] - other["time"])) < 1e-12


def test_jacobi_feedthrough_equals_a_plain_fmpy_loop(quadfmu_bin, circle_tracking_ssp, tmp_path):
    native = native_run(quadfmu_bin, circle_tracking_ssp, tmp_path, "jacobi-feedthrough", "--set", "plant.dynamics=seed")
    agree(native, masters.feedthrough_loop(str(circle_tracking_ssp), {"plant.dynamics": 1}), 1e-9)


def test_gauss_seidel_equals_a_plain_fmpy_gauss_seidel_loop(quadfmu_bin, circle_tracking_ssp, tmp_path):
    native = native_run(quadfmu_bin, circle_tracking_ssp, tmp_path, "gauss-seidel")
    agree(native, masters.gauss_seidel(str(circle_tracking_ssp)), 1e-9)


def test_jacobi_equals_libcosim(quadfmu_bin, circle_tracking_ssp, tmp_path):
    """libcosim (written by DNV and NTNU, not here) runs the same SSP with its fixed-step
    Jacobi algorithm, exchanging the connected values at initialization too: quadfmu's
    jacobi gives the same numbers."""
    native = native_run(quadfmu_bin, circle_tracking_ssp, tmp_path, "jacobi")
    other = masters.libcosim(str(circle_tracking_ssp))
    rows = np.searchsorted(native["time"], other["time"] - 1e-9)
    assert len(other["time"]) >= 9999
    compared = 0
    for column, values in other.items():
        if column in native and column != "time":
            assert np.max(np.abs(native[column][rows] - values)) <= 1e-9, column
            compared += 1
    assert compared >= 52


def test_jacobi_agrees_with_fmpy_ssp_after_its_first_step(quadfmu_bin, circle_tracking_ssp, tmp_path):
    """fmpy.ssp starts every connection at 0 and exchanges nothing at initialization, so
    its first step differs; from then on it is the same Jacobi scheme."""
    native = native_run(quadfmu_bin, circle_tracking_ssp, tmp_path, "jacobi")
    other = masters.fmpy_ssp(str(circle_tracking_ssp))
    # fmpy adds up its time (one row more, past 10 s): compare where both have rows.
    rows = np.searchsorted(native["time"], other["time"] - 1e-9)
    inside = rows < len(native["time"])
    for column in ("plant.x", "plant.y", "plant.z"):
        assert np.max(np.abs(native[column][rows[inside]] - other[column][inside])) < 5e-3, column


def test_jacobi_lags_jacobi_feedthrough_by_about_one_step(quadfmu_bin, circle_tracking_ssp, tmp_path):
    ft = native_run(quadfmu_bin, circle_tracking_ssp, tmp_path, "jacobi-feedthrough")
    j = native_run(quadfmu_bin, circle_tracking_ssp, tmp_path, "jacobi")
    diff = np.max(np.abs(ft["plant.z"] - j["plant.z"]))
    assert 1e-7 < diff < 5e-3, diff
    # Jacobi holds each command one step longer: its controller output at step k is the
    # feed-through one computed from the previous step's plant state, to within the
    # loop's small sensitivity.
    lagged = np.max(np.abs(j["controller.u1"][2:2000] - ft["controller.u1"][1:1999]))
    same = np.max(np.abs(j["controller.u1"][2:2000] - ft["controller.u1"][2:2000]))
    assert lagged < same, (lagged, same)


def test_connected_inputs_are_exchanged_during_initialization(quadfmu_bin, circle_tracking_ssp, tmp_path):
    """The rotors start at the controller's first command: the plant's omega_cmd inputs
    got it during initialization (they used to enter it at their start value 0)."""
    native = native_run(quadfmu_bin, circle_tracking_ssp, tmp_path, "jacobi-feedthrough")
    assert native["plant.omega[1]"][0] > 100
    assert native["plant.omega[1]"][0] == native["controller.omega_cmd[1]"][0]


def tracking_run(csv):
    """The metrics' view of a CSV of the seed system: references and plant pose."""
    run_ = {"time": csv["time"]}
    for k in ("x", "y", "z", "psi"):
        run_[k] = csv[f"plant.{k}"]
        run_[f"{k}_ref"] = csv[f"trajectory.{k}_ref"]
    return run_


def test_set_changes_the_outcome(quadfmu_bin, circle_tracking_ssp, tmp_path):
    def rms_z(*sets):
        out = tmp_path / "set.csv"
        args = ["run", circle_tracking_ssp, "--out", out, "--quiet"]
        for s in sets:
            args += ["--set", s]
        done = run(quadfmu_bin, *args)
        assert done.returncode == 0, done.stderr
        return tracking_metrics(tracking_run(read_csv(out)))["rms_z"]

    # The controller still assumes 1.2 kg: at 2 kg the altitude integral hits its
    # anti-windup bound and the vehicle hangs visibly below the reference.
    light, heavy = rms_z(), rms_z("plant.m=2.0")
    assert heavy > 2 * light, (light, heavy)


def test_errors_a_user_can_act_on(quadfmu_bin, circle_tracking_ssp, tmp_path):
    def fails(*args, expect):
        done = run(quadfmu_bin, "run", *args, "--quiet", "--out", tmp_path / "err.csv")
        assert done.returncode != 0
        last = done.stderr.strip().splitlines()[-1]
        assert expect in last, done.stderr
        return last

    fails(tmp_path / "none.ssp", expect="none.ssp: No such file")
    (tmp_path / "junk.ssp").write_bytes(b"not a zip")
    fails(tmp_path / "junk.ssp", expect="neither an FMU nor an SSP")

    ssd = zipfile.ZipFile(circle_tracking_ssp).read("SystemStructure.ssd").decode()

    def variant(name, text, drop=None, corrupt=None):
        path = tmp_path / f"{name}.ssp"
        with zipfile.ZipFile(circle_tracking_ssp) as src, zipfile.ZipFile(path, "w") as dst:
            for item in src.namelist():
                if item == drop:
                    continue
                data = src.read(item)
                if item == "SystemStructure.ssd":
                    data = text.encode()
                if item == corrupt:
                    data = b"garbage"
                dst.writestr(item, data)
        return path

    fails(variant("missing", ssd, drop="resources/CascadedPid.fmu"), expect="controller (")
    fails(variant("missing2", ssd, drop="resources/CascadedPid.fmu"), expect="the FMU file is missing")
    # Messages name the archive member, not where it was unpacked.
    last = fails(variant("corrupt", ssd, corrupt="resources/Quadrotor.fmu"),
                 expect="corrupt.ssp:resources/Quadrotor.fmu): not an FMU archive")
    assert "quadfmu-ssp-" not in last and "fmi-rs" not in last, last
    fails(tmp_path, expect="is a directory; give an SSP archive (.ssp)")
    fails(variant("badroot", ssd.replace("ssd:SystemStructureDescription", "ssd:Nonsense")),
          expect="invalid SSD: the root element must be ssd:SystemStructureDescription")
    unknown = ssd.replace('endElement="controller" endConnector="x_ref"', 'endElement="controller" endConnector="x_rf"')
    fails(variant("unknown", unknown), expect='declares no connector "x_rf"')
    # Declared in the SSD but not in the FMU.
    unknown_var = unknown.replace('<ssd:Connector name="x_ref" kind="input">', '<ssd:Connector name="x_rf" kind="input">')
    fails(variant("unknownvar", unknown_var), expect='controller has no variable "x_rf"')
    backwards = ssd.replace(
        'startElement="trajectory" startConnector="x_ref" endElement="controller" endConnector="x_ref"',
        'startElement="controller" startConnector="x_ref" endElement="trajectory" endConnector="x_ref"')
    fails(variant("causality", backwards), expect="controller.x_ref is input, not an output")
    fails(circle_tracking_ssp, "--set", "plant.nope=1", expect="plant.nope: plant has no variable nope")
    fails(circle_tracking_ssp, "--set", "plant.x=1", expect="plant.x: cannot be set, it is a continuous output")
    fails(circle_tracking_ssp, "--set", "plant.dynamics=quantum", expect='plant.dynamics: "quantum" is not one of seed, rigid_body')
    fails(circle_tracking_ssp, "--set", "plant.m=-1", expect="fmi2SetReal failed")
    done = run(quadfmu_bin, "run", circle_tracking_ssp, "--algorithm", "magic")
    assert done.returncode == 2 and "invalid value 'magic' for '--algorithm" in done.stderr, done.stderr


@pytest.fixture(scope="module")
def python_fmu(tmp_path_factory):
    """A PD altitude controller FMU built with pythonfmu, which we did not write the
    export layer of."""
    return build_pythonfmu("AltitudeP.py", tmp_path_factory.mktemp("pythonfmu"))


def test_a_pythonfmu_controller_flies_our_plant(quadfmu_bin, quadrotor_fmu, python_fmu, tmp_path):
    ssp = make_ssp(tmp_path / "Hover.ssp", plant=quadrotor_fmu, altitude=python_fmu)
    out = tmp_path / "hover.csv"
    # The embedded interpreter needs libpython loaded globally: quadfmu finds it through
    # the python3 on PATH (the one pythonfmu ran with).
    env = dict(os.environ, PATH=f"{pathlib.Path(sys.executable).parent}:{os.environ['PATH']}")
    done = run(quadfmu_bin, "run", ssp, "--out", out, "--stop", "4", "--quiet", env=env)
    assert done.returncode == 0, done.stderr
    csv = read_csv(out)
    assert abs(csv["plant.z"][-1] - 1.0) < 0.02, csv["plant.z"][-1]
    assert csv["altitude.omega_cmd[1]"][-1] > 0
    done = run(quadfmu_bin, "run", ssp, "--out", out, "--stop", "4", "--quiet", "--set", "altitude.z_target=2.0", env=env)
    assert done.returncode == 0, done.stderr
    assert abs(read_csv(out)["plant.z"][-1] - 2.0) < 0.05


def test_a_pythonfmu_whose_import_fails_is_an_error_not_a_crash(quadfmu_bin, quadrotor_fmu, tmp_path):
    """pythonfmu logs the ImportError during fmi2Instantiate with a NULL category: the
    master's logger takes it (it used to dereference the NULL: SIGSEGV, no output) and
    the error quotes the FMU's reason."""
    where = tmp_path / "broken"
    where.mkdir()
    (where / "quadfmu_build_time_only.py").write_text("")
    broken = build_pythonfmu("BrokenImport.py", where)
    ssp = make_ssp(tmp_path / "Broken.ssp", plant=quadrotor_fmu, altitude=broken)
    env = dict(os.environ, PATH=f"{pathlib.Path(sys.executable).parent}:{os.environ['PATH']}")
    for quiet in ([], ["--quiet"]):
        done = run(quadfmu_bin, "run", ssp, "--out", tmp_path / "b.csv", "--stop", "1", *quiet, env=env)
        assert done.returncode == 1, (done.returncode, done.stderr)
        last = done.stderr.strip().split("quadfmu: error: ")[-1]
        assert last.startswith(f"altitude ({ssp}:resources/BrokenImport.fmu): fmi2Instantiate failed"), done.stderr
        assert "No module named 'quadfmu_build_time_only'" in last, done.stderr


OPTIONAL = {
    'generationTool="quadfmu': 'author="A. Tester" version="3.1" copyright="(c) nobody" license="MIT" '
                               'generationDateAndTime="2026-12-12T10:00:00Z" generationTool="quadfmu',
    '<Unit name="m"><BaseUnit m="1"/></Unit>': '<Unit name="m"><BaseUnit m="1" factor="1" offset="0"/>'
                                               '<DisplayUnit name="mm" factor="1000"/></Unit>',
    '<Real unit="m"/>': '<Real unit="m" displayUnit="mm" relativeQuantity="false" nominal="1.0" unbounded="false"/>',
    '  <ModelVariables>': '  <VendorAnnotations><Tool name="SomeTool"><Setting x="1"/></Tool></VendorAnnotations>\n  <ModelVariables>',
    '<TypeDefinitions>': '<TypeDefinitions>\n    <SimpleType name="Length" description="a length"><Real quantity="Length" unit="m"/></SimpleType>',
    '<Real unit="m" displayUnit': '<Real declaredType="Length" unit="m" displayUnit',
}


def test_an_fmu_with_optional_attributes_runs(quadfmu_bin, quadrotor_fmu, controller_fmu, trajectory_fmu, tmp_path):
    """The Quadrotor's modelDescription rewritten with optional FMI 2.0 attributes and
    elements quadfmu's own generator never writes; the GUID is untouched."""
    def optional(text):
        for old, new in OPTIONAL.items():
            assert old in text, old
            text = text.replace(old, new)
        return text
    fancy = rewrite_member(quadrotor_fmu, tmp_path / "Quadrotor.fmu", "modelDescription.xml", optional)
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fancy)) == []
    ssp = make_ssp(tmp_path / "Fancy.ssp", trajectory=trajectory_fmu, controller=controller_fmu, plant=fancy)
    done = run(quadfmu_bin, "run", ssp, "--out", tmp_path / "fancy.csv", "--quiet")
    assert done.returncode == 0, done.stderr
    assert "| RMS z error" in done.stdout


def test_an_fmu_error_mid_run_stops_with_results_kept(quadfmu_bin, quadrotor_fmu, python_fmu, tmp_path):
    """The pythonfmu controller commands NaN from `nan_after` on, which the plant refuses:
    quadfmu stops there, names the FMU and the call, and keeps the rows before the
    failure."""
    ssp = make_ssp(tmp_path / "Failing.ssp", plant=quadrotor_fmu, altitude=python_fmu)
    out = tmp_path / "failing.csv"
    env = dict(os.environ, PATH=f"{pathlib.Path(sys.executable).parent}:{os.environ['PATH']}")
    done = run(quadfmu_bin, "run", ssp, "--out", out, "--stop", "4", "--quiet", "--set", "altitude.nan_after=2.5", env=env)
    assert done.returncode != 0
    last = done.stderr.strip().splitlines()[-1]
    assert "plant: fmi2SetReal failed" in last and "is not a finite number" in last, done.stderr
    assert "results up to the failure" in last, done.stderr
    csv = read_csv(out)
    assert csv["time"][-1] == pytest.approx(2.5) and len(csv["time"]) == 2501


def test_an_fmu_that_asks_to_end_the_simulation_ends_the_run(quadfmu_bin, quadrotor_fmu, python_fmu, tmp_path):
    """The pythonfmu controller refuses to step past `end_after`: fmi2Discard with
    fmi2Terminated, its last successful time 2.5 s — by FMI 2.0 the slave asks to end
    the simulation there. The run ends at 2.5 s (exit 0, the FMU named), its rows kept."""
    ssp = make_ssp(tmp_path / "Ending.ssp", plant=quadrotor_fmu, altitude=python_fmu)
    out = tmp_path / "ending.csv"
    env = dict(os.environ, PATH=f"{pathlib.Path(sys.executable).parent}:{os.environ['PATH']}")
    done = run(quadfmu_bin, "run", ssp, "--out", out, "--stop", "4", "--set", "altitude.end_after=2.5", env=env)
    assert done.returncode == 0, done.stderr
    assert "ended at t = 2.5 s after 2500 of 4000 steps: altitude asked to end the simulation at t = 2.5 s" in done.stdout
    csv = read_csv(out)
    assert csv["time"][-1] == pytest.approx(2.5) and len(csv["time"]) == 2501


def test_a_bad_start_value_is_refused_by_the_fmu_and_reported(quadfmu_bin, circle_tracking_ssp, tmp_path):
    done = run(quadfmu_bin, "run", circle_tracking_ssp, "--quiet", "--out", tmp_path / "x.csv", "--set", "controller.kp_z=nan")
    assert done.returncode != 0
    assert "controller: fmi2SetReal failed" in done.stderr and "kp_z = NaN is not a finite number" in done.stderr


def test_native_metrics_equal_the_python_metrics(quadfmu_bin, circle_tracking_ssp, tmp_path):
    """`quadfmu run` computes the tracking metrics in Rust; evaluation/metrics.py in Python. Same CSV,
    same numbers (to the printed precision)."""
    out = tmp_path / "m.csv"
    done = run(quadfmu_bin, "run", circle_tracking_ssp, "--out", out, "--quiet")
    assert done.returncode == 0, done.stderr
    expected = tracking_metrics(tracking_run(read_csv(out)))
    rows = {
        "RMS x error": "rms_x", "RMS y error": "rms_y", "RMS z error": "rms_z",
        "max abs yaw error": "max_yaw", "altitude overshoot": "overshoot_pct", "z settling time": "settling_s",
    }
    for line in done.stdout.splitlines():
        for label, key in rows.items():
            if line.startswith(f"| {label}"):
                printed = float(line.split("|")[3])
                digits = 2 if abs(expected[key]) >= 1 or expected[key] == 0 else 4
                assert printed == pytest.approx(round(expected[key], digits), abs=1.5 * 10**-digits), (key, printed, expected[key])
                rows[label] = None
    assert all(v is None for v in rows.values()), rows
