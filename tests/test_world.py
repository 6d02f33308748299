"""The World FMU in a system of nine vehicles among obstacles (`FormationWorld.ssp`, built
by `make fmus`): every master runs it; each vehicle's clearance, nearest obstacle point and
normal, nearest neighbour and range-finder rays are what an independent computation
(numpy, from the course's TOML) gives for the states the master itself produced; the one
vehicle flown into the crate collides there, the others never; and `quadfmu run` reports
the collision with who and what."""

import json
import pathlib
import re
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


def nearest(o, p):
    """The nearest surface point of obstacle o to points p (n x 3) and its outward normal."""
    def box(local, h):
        q = np.abs(local) - h
        outside = np.any(q > 0, axis=1)
        clamped = np.clip(local, -h, h)
        diff = local - clamped
        normal = diff / np.maximum(np.linalg.norm(diff, axis=1, keepdims=True), 1e-300)
        # Inside: out through the face of the largest q (the first of equals).
        i = np.argmax(q, axis=1)
        sign = np.where(local[np.arange(len(p)), i] < 0, -1.0, 1.0)
        face = local.copy()
        face[np.arange(len(p)), i] = sign * h[i]
        inward = np.zeros_like(local)
        inward[np.arange(len(p)), i] = sign
        return (np.where(outside[:, None], clamped, face),
                np.where(outside[:, None], normal, inward))

    if o["shape"] == "sphere":
        c = np.asarray(o["center"])
        n = (p - c) / np.linalg.norm(p - c, axis=1, keepdims=True)
        return c + o["radius"] * n, n
    if o["shape"] == "cylinder":
        bottom, top = o.get("bottom", 0.0), o["top"]
        mid = (bottom + top) / 2
        d = p[:, :2] - np.asarray(o["center"])
        r = np.linalg.norm(d, axis=1)
        u = d / r[:, None]
        pt, n = box(np.stack([r, p[:, 2] - mid], axis=1), np.array([o["radius"], (top - bottom) / 2]))
        point = np.column_stack([o["center"][0] + pt[:, 0] * u[:, 0], o["center"][1] + pt[:, 0] * u[:, 1], mid + pt[:, 1]])
        return point, np.column_stack([n[:, 0] * u[:, 0], n[:, 0] * u[:, 1], n[:, 1]])
    yaw = np.radians(o.get("yaw", 0.0))
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])  # box frame to inertial
    pt, n = box((p - np.asarray(o["center"])) @ rot, np.asarray(o["size"]) / 2)
    return pt @ rot.T + np.asarray(o["center"]), n @ rot.T


def ray_hits(o, origin, d):
    """Distance along unit rays d from origin (n x 3) to obstacle o; inf for a miss, 0
    from inside."""
    n = len(origin)
    inside = distance(o, origin) <= 0
    with np.errstate(divide="ignore", invalid="ignore"):
        if o["shape"] == "sphere":
            oc = origin - np.asarray(o["center"])
            b = np.sum(oc * d, axis=1)
            disc = b * b - (np.sum(oc * oc, axis=1) - o["radius"] ** 2)
            t = -b - np.sqrt(np.maximum(disc, 0))
            t = np.where((disc >= 0) & (t >= 0), t, np.inf)
        elif o["shape"] == "box":
            yaw = np.radians(o.get("yaw", 0.0))
            c, s = np.cos(yaw), np.sin(yaw)
            rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
            lo, ld = (origin - np.asarray(o["center"])) @ rot, d @ rot
            h = np.asarray(o["size"]) / 2
            t1, t2 = (-h - lo) / ld, (h - lo) / ld
            parallel = ld == 0
            near = np.where(parallel, np.where(np.abs(lo) <= h, -np.inf, np.inf), np.minimum(t1, t2))
            far = np.where(parallel, np.where(np.abs(lo) <= h, np.inf, -np.inf), np.maximum(t1, t2))
            enter, leave = np.maximum(near.max(axis=1), 0), far.min(axis=1)
            t = np.where(enter <= leave, enter, np.inf)
        else:
            bottom, top, rad = o.get("bottom", 0.0), o["top"], o["radius"]
            oc = origin[:, :2] - np.asarray(o["center"])
            a = np.sum(d[:, :2] ** 2, axis=1)
            b = np.sum(oc * d[:, :2], axis=1)
            disc = b * b - a * (np.sum(oc * oc, axis=1) - rad ** 2)
            side = (-b - np.sqrt(np.maximum(disc, 0))) / a
            z = origin[:, 2] + side * d[:, 2]
            side = np.where((a > 0) & (disc >= 0) & (side >= 0) & (z >= bottom) & (z <= top), side, np.inf)
            caps = [side]
            for cap in (bottom, top):
                tc = (cap - origin[:, 2]) / d[:, 2]
                q = origin[:, :2] + tc[:, None] * d[:, :2] - np.asarray(o["center"])
                caps.append(np.where((d[:, 2] != 0) & (tc >= 0) & (np.linalg.norm(q, axis=1) <= rad), tc, np.inf))
            t = np.min(caps, axis=0)
    return np.where(inside, 0.0, t) if n else t


def rotation(phi, theta, psi):
    """R = Rz(psi) Ry(theta) Rx(phi), body to inertial, one per sample (n x 3 x 3)."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.stack([
        np.stack([cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf], axis=-1),
        np.stack([sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf], axis=-1),
        np.stack([-st, ct * sf, ct * cf], axis=-1)], axis=-2)


# ArduPilot's rng_1..6: forward, right, back, left, up, down (body x forward, y left, z up).
RAYS = np.array([[1, 0, 0], [0, -1, 0], [-1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]], float)
RAY_MAX = 10.0


def perceived(r):
    """Per vehicle, from the run's states: the nearest obstacle's vector and normal, the
    nearest neighbour's relative position and velocity, and the six rays' ranges."""
    obstacles = tomllib.loads(COURSE.read_text())["obstacle"]
    state = {k: {a: np.stack([r[f"plant_{k}.{v}"] for v in vs], axis=1) for a, vs in
                 (("p", "xyz"), ("v", ("vx", "vy", "vz")))} for k in range(1, VEHICLES + 1)}
    out = {}
    for k in range(1, VEHICLES + 1):
        p, v = state[k]["p"], state[k]["v"]
        d = np.array([distance(o, p) for o in obstacles])
        j = np.argmin(d, axis=0)
        points, normals = zip(*[nearest(o, p) for o in obstacles])
        idx = np.arange(len(p))
        vector = np.array(points)[j, idx] - p
        normal = np.array(normals)[j, idx]
        others = [i for i in range(1, VEHICLES + 1) if i != k]
        gaps = np.array([np.linalg.norm(state[i]["p"] - p, axis=1) for i in others])
        i = np.array(others)[np.argmin(gaps, axis=0)]
        dp = np.array([state[n]["p"][t] for t, n in enumerate(i)]) - p
        dv = np.array([state[n]["v"][t] for t, n in enumerate(i)]) - v
        rot = rotation(*(r[f"plant_{k}.{a}"] for a in ("phi", "theta", "psi")))
        rays = []
        for body in RAYS:
            ray = rot @ body
            hits = [ray_hits(o, p, ray) for o in obstacles]
            with np.errstate(divide="ignore"):
                hits.append(np.where(p[:, 2] <= 0, 0.0, np.where(ray[:, 2] < 0, -p[:, 2] / ray[:, 2], np.inf)))
            for n in others:
                hits.append(ray_hits({"shape": "sphere", "center": [0, 0, 0], "radius": RADIUS}, p - state[n]["p"], ray))
            rays.append(np.minimum(np.min(hits, axis=0), RAY_MAX))
        out[k] = {"obstacle_d": vector, "obstacle_n": normal, "neighbor_d": dp, "neighbor_dv": dv, "ray": rays}
    return out


def test_perception_is_the_geometry_of_the_flown_states(flight):
    """What the World perceives for each vehicle equals numpy's computation from the states
    the master produced, to 1e-9: nearest obstacle point and normal, nearest neighbour's
    relative position and velocity, each ray's range (obstacles, ground, other vehicles,
    turned by the vehicle's attitude)."""
    master, r, _, _ = flight
    later = r["time"] > 0.01
    r = {name: values[later] for name, values in r.items()}
    for k, want in perceived(r).items():
        got = {f"{name}{a}": r[f"world.{name}{a}_{k}"] for name in ("obstacle_d", "obstacle_n", "neighbor_d")
               for a in "xyz"}
        got.update({f"neighbor_dv{a}": r[f"world.neighbor_dv{a}_{k}"] for a in "xyz"})
        expect = {f"{name}{a}": want[name][:, i] for name in ("obstacle_d", "obstacle_n", "neighbor_d", "neighbor_dv")
                  for i, a in enumerate("xyz")}
        for j in range(6):
            got[f"ray_{j + 1}"] = r[f"world.ray_{j + 1}_{k}"]
            expect[f"ray_{j + 1}"] = want["ray"][j]
        for name, values in got.items():
            e = expect[name]
            # Either alignment: a Jacobi master gives the World the states of the step before.
            errors = [np.max(np.abs(values[s:] - e[:len(e) - s])) for s in (0, 1)]
            assert min(errors) < 1e-9, (master, k, name, errors)
        # The two spare rays are not in use: they read the maximum range.
        assert np.all(r[f"world.ray_7_{k}"] == RAY_MAX), (master, k)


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
        # Slots 1 to 9 of the World's outputs (not the 23 unused ones) and the vehicles'.
        done = run(quadfmu_bin, "run", SYSTEM, "--strict", "--out", out, "--record", "world.*_?",
                   "--record", "plant_*", "--record", "trajectory_*", "--record", "controller_*")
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
    rows = [line for line in printed.splitlines() if line.startswith("| plant_")][:VEHICLES]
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
    # Then each vehicle's closest approach, its collisions and (without contact) no crash.
    assert re.search(r"world: minimum clearance -0\.4\d\d m, 0 crash\(es\)", printed), printed
    assert re.search(r"\| plant_9 \| -0\.4\d\d \| [0-9.]+ \| 2 \| - \|", printed), printed
    closest = {c["vehicle"]: c["clearance"] for c in scene["closest"]}
    assert len(closest) == VEHICLES and closest["plant_9"] == min(closest.values())
    assert all(v > 0.1 for k, v in closest.items() if k != "plant_9"), closest
    assert scene["crashes"] == []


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


def test_with_contact_the_crate_is_a_crash_that_ends_the_run(quadfmu_bin, tmp_path):
    """`world.contact = true`: vehicle 9 flying into the crate faster than crash_speed is
    marked crashed (the World's log says at what speed), and `--stop-on-crash` ends the run
    there, its results kept."""
    out = tmp_path / "crash.csv"
    done = run(quadfmu_bin, "run", SYSTEM, "--out", out, "--stop-on-crash",
               "--set", "world.contact=true", "--set", "world.crash_speed=0.5")
    assert done.returncode == 0, done.stderr
    said = done.stdout + done.stderr
    assert "plant_9 crashed at t = 2.46" in said and "(--stop-on-crash)" in said, said
    assert re.search(r"vehicle 9 crashed into obstacle \"crate\" at [0-9.]+ m/s", said), said
    r = read_csv(out)
    assert abs(r["time"][-1] - 2.461) < 0.002 and r["world.crashed_9"][-1] == 1
    assert all(r[f"world.crashed_{k}"][-1] == 0 for k in range(1, VEHICLES))
    scene = json.loads(out.with_suffix(".world.json").read_text())
    assert [c["vehicle"] for c in scene["crashes"]] == ["plant_9"]
    # Without contact the same run flies on through the crate.
    done = run(quadfmu_bin, "run", SYSTEM, "--out", out, "--stop", "3", "--stop-on-crash")
    assert done.returncode == 0 and "0 crash(es)" in done.stdout and "--stop-on-crash)" not in done.stdout, done.stdout
