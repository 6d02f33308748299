"""`quadfmu import`: a Quadrotor FMU of a CAD vehicle (URDF, Simscape Multibody XML in SI
and in millimetres and grams), checked against the analytic mass properties of the
generated test assembly."""

import json
import math
import pathlib
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

ROOT = pathlib.Path(__file__).resolve().parent.parent
CAD = ROOT / "tests" / "cad"


def run(binary, *args):
    return subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)


SOURCES = ["quad.urdf", "quad_si.xml", "quad_mm_g.xml"]


@pytest.fixture(scope="module", params=SOURCES)
def imported(request, quadfmu_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("import") / "TestQuad.fmu"
    done = run(quadfmu_bin, "import", CAD / request.param, "-o", out, "--name", "TestQuad")
    assert done.returncode == 0, done.stderr
    return out, done


def test_the_generator_reproduces_the_committed_assemblies(tmp_path):
    subprocess.run([sys.executable, str(CAD / "make_assemblies.py"), str(tmp_path)], check=True)
    for path in tmp_path.rglob("*"):
        if not path.is_file():
            continue
        committed = CAD / path.relative_to(tmp_path)
        if path.suffix == ".json":
            # The analytic values, to rounding: numpy's 3x3 products may differ in the last
            # bit between its releases and the machine's vector units.
            a, b = json.loads(committed.read_text()), json.loads(path.read_text())
            assert a.keys() == b.keys(), f"{committed} is stale: rerun make_assemblies.py"
            for k in a:
                assert np.allclose(a[k], b[k], rtol=1e-14, atol=1e-18), (k, a[k], b[k])
        else:
            assert committed.read_bytes() == path.read_bytes(), f"{committed} is stale: rerun make_assemblies.py"


def parameters(fmu):
    text = zipfile.ZipFile(fmu).read("resources/parameters.txt").decode()
    values = {}
    for line in text.splitlines():
        if "=" in line and not line.startswith("#"):
            k, v = line.split("=")
            values[k.strip()] = float(v)
    return values


def test_mass_properties_equal_the_analytic_values(imported):
    fmu, done = imported
    expected = json.loads((CAD / "expected.json").read_text())
    got = parameters(fmu)
    for key in ("m", "Jx", "Jy", "Jz", "Jxy", "Jxz", "Jyz", "l", "rotor_inertia"):
        scale = max(abs(expected[key]), abs(expected["Jz"]) if key.startswith("J") else 0.0)
        assert abs(got[key] - expected[key]) <= 1e-9 * scale, (key, got[key], expected[key])
    # The centre of mass is off the origin (the battery), and the summary says where.
    assert abs(expected["com"][0]) > 1e-3
    assert "centre of mass      (0.007031, -0.002344, -0.008047)" in done.stdout
    for i, hub in enumerate(expected["hubs"]):
        assert f"{i + 1}                 ({hub[0]:+.4f}, {hub[1]:+.4f}, {hub[2]:+.4f})" in done.stdout
    assert "CCW" in done.stdout.splitlines()[-4] and "CW" in done.stdout.splitlines()[-2]
    assert "no spin directions: assumed" in done.stderr
    assert "not symmetric about the centre of mass" in done.stderr


def test_the_imported_fmu_validates_and_hovers_at_its_own_hover_speed(imported):
    fmu, _ = imported
    assert validate_fmu(str(fmu)) == []
    m = parameters(fmu)["m"]
    w = math.sqrt(m * 9.81 / (4 * 1.5e-5))
    r = simulate_fmu(str(fmu), stop_time=3.0, output_interval=1e-2,
                     start_values={"z0": 1.0, **{f"omega_cmd[{i}]": w for i in range(1, 5)}})
    assert np.max(np.abs(r["z"] - 1.0)) <= 1e-9
    names = set(zipfile.ZipFile(fmu).namelist())
    assert {"resources/body.stl", "resources/rotor.stl"} <= names


def test_the_imported_fmu_flies_the_seed_scenario(quadfmu_bin, imported, controller_fmu, trajectory_fmu, tmp_path):
    fmu, _ = imported
    package = ROOT / "target" / "release" / "quadfmu-package"
    ssp = tmp_path / "Imported.ssp"
    done = subprocess.run([str(package), "ssp", str(ssp), f"trajectory={trajectory_fmu}",
                           f"controller={controller_fmu}", f"plant={fmu}"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    p = parameters(fmu)
    done = run(quadfmu_bin, "run", ssp, "--quiet", "--out", tmp_path / "r.csv", "--set", f"controller.m={p['m']}",
               "--set", f"controller.l={p['l']}")
    assert done.returncode == 0, done.stderr
    # Not the seed scenario (another plant, values set): no seed column, ours is the last.
    rms = {line.split("|")[1].strip(): float(line.split("|")[-2]) for line in done.stdout.splitlines()
           if line.startswith("| RMS")}
    assert rms["RMS x error, 3-10 s [m]"] <= 0.04 and rms["RMS y error, 3-10 s [m]"] <= 0.04, rms
    assert rms["RMS z error, 3-10 s [m]"] <= 0.03, rms


@pytest.mark.parametrize("case, words", [
    ("malformed.urdf", "not well-formed XML"),
    ("missing_mesh.urdf", "meshes/nowhere.stl: No such file"),
    ("three_rotors.urdf", "four rotor joints with axes along the body z axis; found 3"),
    ("tilted_rotor.urdf", "found 3 among: rotor1_spin (axis 0.000 -0.199 0.980)"),
    ("three_rotors.xml", "four rotor joints with axes along the body z axis; found 3"),
    ("unknown_unit.xml", 'unknown length unit "furlong"'),
])
def test_bad_assemblies_fail_clearly_and_leave_no_fmu(quadfmu_bin, tmp_path, case, words):
    out = tmp_path / "Bad.fmu"
    done = run(quadfmu_bin, "import", CAD / case, "-o", out)
    assert done.returncode != 0
    assert words in done.stderr, done.stderr
    assert not out.exists() and not list(tmp_path.iterdir())
