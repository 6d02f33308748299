"""The World FMU in a system of nine vehicles among obstacles (`FormationWorld.ssp`, built
by `make fmus`): every master runs it; each vehicle's clearance is what an independent
signed-distance computation (numpy, from the course's TOML) gives for the positions the
master itself produced; the one vehicle flown into the crate collides there, the others
never; and `quadfmu run` reports the collision with who and what."""

import json
import pathlib
import subprocess
import sys
import tomllib
import zipfile

import numpy as np
import pytest

from conftest import packaged
from master_helpers import read_csv, run

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from evaluation import masters  # noqa: E402

SYSTEM = ROOT / "target" / "fmu" / "FormationWorld.ssp"
# How long the masters but quadfmu run fly the system.
OTHERS_STOP = 3.0
COURSE = ROOT / "environment" / "world" / "resources" / "course.toml"
RADIUS = 0.45  # the World's default vehicle_radius
VEHICLES = 9


def box_distance(q):
    """Signed distance given per-axis excess over the half extents (last axis)."""
    outside = np.sqrt(np.sum(np.maximum(q, 0.0) ** 2, axis=-1))
    inside = np.minimum(np.max(q, axis=-1), 0.0)
    return outside + inside


def distance(o, p):
    """Signed distance from points p (n x 3) to obstacle o, as the course describes it."""
    if o["shape"] == "sphere":
        return np.linalg.norm(p - np.asarray(o["center"]), axis=1) - o["radius"]
    if o["shape"] == "cylinder":
        bottom, top = o.get("bottom", 0.0), o["top"]
        r = np.hypot(p[:, 0] - o["center"][0], p[:, 1] - o["center"][1])
        q = np.stack([r - o["radius"], np.abs(p[:, 2] - (bottom + top) / 2) - (top - bottom) / 2], axis=1)
        return box_distance(q)
    yaw = np.radians(o.get("yaw", 0.0))
    d = p - np.asarray(o["center"])
    local = np.stack([np.cos(yaw) * d[:, 0] + np.sin(yaw) * d[:, 1],
                      -np.sin(yaw) * d[:, 0] + np.cos(yaw) * d[:, 1], d[:, 2]], axis=1)
    return box_distance(np.abs(local) - np.asarray(o["size"]) / 2)


def expected(r):
    """Obstacle and vehicle clearances of every vehicle from the run's own positions."""
    obstacles = tomllib.loads(COURSE.read_text())["obstacle"]
    pos = [np.stack([r[f"plant_{k}.{a}"] for a in "xyz"], axis=1) for k in range(1, VEHICLES + 1)]
    out = {}
    for k in range(VEHICLES):
        to_obstacles = np.min([distance(o, pos[k]) for o in obstacles], axis=0) - RADIUS
        to_vehicles = np.min([np.linalg.norm(pos[k] - pos[j], axis=1) for j in range(VEHICLES) if j != k], axis=0) - 2 * RADIUS
        out[k + 1] = (np.minimum(to_obstacles, 100.0), np.minimum(to_vehicles, 100.0))
    return out


def test_world_validates_in_fmpy_and_against_the_schema(tmp_path):
    import fmpy
    from fmpy.validation import validate_fmu

    world = packaged("World")
    assert validate_fmu(str(world)) == []
    xsd = pathlib.Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    xml = tmp_path / "World.xml"
    xml.write_bytes(zipfile.ZipFile(world).read("modelDescription.xml"))
    done = subprocess.run(["xmllint", "--noout", "--schema", str(xsd), str(xml)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "resources/course.toml" in zipfile.ZipFile(world).namelist()


def test_the_world_alone_in_fmpy_with_an_inline_json_world():
    """One FMU, no system: a vehicle climbing past a sphere, its clearance the geometry's."""
    from fmpy import simulate_fmu

    world = '{"obstacle": [{"shape": "sphere", "center": [1, 0, 1], "radius": 0.25}]}'
    r = simulate_fmu(str(packaged("World")), stop_time=1.0, step_size=0.1, output_interval=0.1,
                     start_values={"world": world, "x_1": 0.5, "z_1": 1.0, "vehicle_radius": 0.2})
    assert np.allclose(r["obstacle_clearance_1"], 0.5 - 0.25 - 0.2)
    assert not np.any(r["collision_1"])
    assert np.all(r["nearest_obstacle_1"] == 1) and np.all(r["clearance_2"] == 100.0)


@pytest.fixture(scope="module", params=["native", "fmpy_ssp", "libcosim"])
def flight(request, quadfmu_bin, tmp_path_factory):
    if request.param == "native":
        out = tmp_path_factory.mktemp("world") / "formation.csv"
        done = run(quadfmu_bin, "run", SYSTEM, "--strict", "--out", out)
        assert done.returncode == 0, done.stderr
        return request.param, read_csv(out), done.stdout, out
    # The other masters fly through the first collision (2.46 s) only: nine vehicles in
    # fmpy.ssp take a minute and a half for the whole 10 s, which `quadfmu run` covers.
    return request.param, masters.RUNNERS[request.param](str(SYSTEM), stop=OTHERS_STOP), None, None


def test_clearances_are_the_geometry_of_the_flown_positions(flight):
    master, r, _, _ = flight
    for k, (obstacle, vehicle) in expected(r).items():
        got_o, got_v = r[f"world.obstacle_clearance_{k}"], r[f"world.vehicle_clearance_{k}"]
        # A Jacobi master gives the World the positions of the step before: either
        # alignment, but the same one for the whole run.
        errors = [max(np.max(np.abs(got_o[s:] - obstacle[:len(obstacle) - s])),
                      np.max(np.abs(got_v[s:] - vehicle[:len(vehicle) - s]))) for s in (0, 1)]
        assert min(errors) < 1e-9, (master, k, errors)
        assert np.all(r[f"world.clearance_{k}"] == np.minimum(got_o, got_v)), (master, k)


def test_only_the_vehicle_flown_into_the_crate_collides(flight):
    master, r, _, _ = flight
    # fmpy.ssp hands the World its inputs' start values (every vehicle at the origin) for
    # the first step: from the second on, the positions.
    later = r["time"] > 0.01
    r = {name: values[later] for name, values in r.items()}
    t = r["time"]
    for k in range(1, VEHICLES + 1):
        hit = r[f"world.clearance_{k}"] <= 0
        if k != 9:
            assert not hit.any(), (master, k, t[hit][:3])
            # Near misses stay near misses (vehicle 8 passes the crate 0.16 m clear).
            assert r[f"world.clearance_{k}"][t > 0.5].min() > 0.1, (master, k)
    hit = r["world.clearance_9"] <= 0
    starts = t[1:][hit[1:] & ~hit[:-1]]
    crashes = [2.46, 8.628] if t[-1] > 9.0 else [2.46]
    assert len(starts) == len(crashes) and np.all(np.abs(starts - crashes) < 0.01), (master, starts)
    if "world.collision_9" in r:  # Booleans: not recorded by the libcosim runner
        assert np.all((r["world.collision_9"] != 0) == hit)


def test_the_native_master_reports_who_hit_what(flight):
    master, r, printed, out = flight
    if master != "native":
        pytest.skip("the report is quadfmu run's")
    assert "world: 2 collision(s)" in printed
    assert '| 2.460 | 3.898 | plant_9 | obstacle "crate" |' in printed
    # One metrics row per vehicle, each within the seed scenario's bounds.
    rows = [line for line in printed.splitlines() if line.startswith("| plant_")]
    assert len(rows) == VEHICLES
    for row in rows:
        rms = [float(v) for v in row.split("|")[2:5]]
        assert rms[0] < 0.04 and rms[1] < 0.04 and rms[2] < 0.03, row
    scene = json.loads(out.with_suffix(".world.json").read_text())
    assert [o["name"] for o in scene["scene"]["obstacles"]] == \
        [o.get("name") for o in tomllib.loads(COURSE.read_text())["obstacle"]]
    assert scene["scene"]["vehicles"][8] == [9, "plant_9"]
    assert [c["vehicle"] for c in scene["collisions"]] == ["plant_9", "plant_9"]
    assert scene["collisions"][0]["deepest"] < -0.3


def test_an_inline_world_with_comments_and_lines_reaches_the_fmu_through_an_ssp(quadfmu_bin, tmp_path):
    """`quadfmu-package ssp --set w.world=…` stores the text in the World FMU's copy as its
    start value (resources/parameters.txt): a TOML course of several lines with `#`
    comments arrives whole (the file's format once cut values at `#` and at line ends),
    and the vehicle at the origin, inside the sphere, collides."""
    from master_helpers import PACKAGE, read_csv, run
    course = '# one sphere at the origin\n[[obstacle]]\nname = "ball # 1"\nshape = "sphere"\n' \
             'center = [0.0, 0.0, 0.0]  # where vehicle 1 starts\nradius = 1.0\n'
    ssp = tmp_path / "w.ssp"
    done = run(PACKAGE, "ssp", ssp, f"w={packaged('World')}", "--set", f"w.world={course}")
    assert done.returncode == 0, done.stderr
    done = run(quadfmu_bin, "run", ssp, "--stop", "0.01", "--out", tmp_path / "w.csv")
    assert done.returncode == 0, done.stderr
    assert 'vehicle 1 collides with obstacle "ball # 1"' in done.stdout + done.stderr, done.stdout + done.stderr
    assert read_csv(tmp_path / "w.csv")["w.collision_1"][-1] == 1
