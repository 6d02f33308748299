"""Guidance that acts on the World's perception (`make fmus` builds both systems):

- `FormationWorldAvoid.ssp`: the nine of `FormationWorld.ssp` among its obstacle course,
  each with an Avoidance filter between its Trajectory and its CascadedPid: no collision
  (the unfiltered system has two), every vehicle's tracking beside the unfiltered run's,
  and the reference passed through untouched wherever a vehicle is far from everything.
- `SwarmSwap.ssp`: eight vehicles on a circle of 4 m, each bound for the antipodal point,
  their references from one Swarm (ORCA), Downwash on and off: no collision, the minimum
  separation and every vehicle's arrival.

In `quadfmu run` at the systems' own 1 ms step; in fmpy.ssp and libcosim (Jacobi: every
input is the output of the step before) at 10 ms, which those masters step ten times
faster, checked against `quadfmu run --algorithm jacobi --step 0.01`.
"""

import json
import pathlib
import re
import sys

import numpy as np
import pytest

from conftest import packaged
from master_helpers import read_csv, run

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from evaluation import masters  # noqa: E402

AVOID = "FormationWorldAvoid"
PLAIN = "FormationWorld"
SWAP = "SwarmSwap"
# The other masters' step, and how long they fly each system.
COARSE = 0.01
STOPS = {AVOID: 10.0, SWAP: 16.0}
GOAL_RADIUS = 4.0


def clearances(r, vehicles):
    """Each vehicle's World clearance (obstacles and other vehicles), after the first
    0.05 s (fmpy.ssp gives the World its inputs' start values, every vehicle at the origin,
    for the first step)."""
    later = r["time"] > 0.05
    return {k: r[f"world.clearance_{k}"][later] for k in range(1, vehicles + 1)}


def arrivals(r):
    """When each swap vehicle came within 0.1 m of its antipodal goal (and stayed)."""
    out = {}
    for k in range(1, 9):
        a = 2 * np.pi * (k - 1) / 8
        goal = -GOAL_RADIUS * np.array([np.cos(a), np.sin(a), 0.0]) + [0, 0, 1]
        p = np.stack([r[f"plant_{k}.{v}"] for v in "xyz"], axis=1)
        near = np.linalg.norm(p - goal, axis=1) < 0.1
        out[k] = r["time"][np.argmax(near)] if near[-1] else None
    return out


@pytest.fixture(scope="module")
def native(quadfmu_bin, tmp_path_factory):
    """quadfmu run: each system at 1 ms (the swap with Downwash on and off), and at the
    other masters' 10 ms Jacobi."""
    where = tmp_path_factory.mktemp("guidance")
    # What the tests read, not the World's 1000-odd outputs (a CSV of hundreds of MB).
    patterns = {AVOID: ("trajectory_*", "avoidance_*"), PLAIN: ("trajectory_*",),
                SWAP: ("downwash.downwash_force_?", "swarm.*")}
    runs = {}
    for label, system, extra in [
        (AVOID, AVOID, []),
        (PLAIN, PLAIN, []),
        (SWAP, SWAP, []),
        ("swap_still", SWAP, ["--set", "downwash.enabled=false"]),
        ("avoid_jacobi", AVOID, ["--algorithm", "jacobi", "--step", str(COARSE)]),
        ("swap_jacobi", SWAP, ["--algorithm", "jacobi", "--step", str(COARSE), "--stop", str(STOPS[SWAP])]),
    ]:
        out = where / f"{label}.csv"
        record = [a for p in ("world.clearance_?", "plant_*", *patterns[system]) for a in ("--record", p)]
        done = run(quadfmu_bin, "run", packaged(system, ".ssp"), "--out", out, *record, *extra)
        assert done.returncode == 0, done.stderr
        runs[label] = (read_csv(out), done.stdout, json.loads(out.with_suffix(".world.json").read_text()))
    return runs


def test_the_filter_avoids_both_collisions_of_the_unfiltered_formation(native):
    r, printed, world = native[AVOID]
    _, plain_printed, plain_world = native[PLAIN]
    assert len(plain_world["collisions"]) == 2, plain_printed
    assert "world: no collision" in printed, printed
    assert world["collisions"] == [] and world["crashes"] == []
    closest = min(c["clearance"] for c in world["closest"])
    assert closest > 0.15, world["closest"]  # the filter's margin, give or take its lag
    # Every vehicle's tracking, beside the unfiltered run's: the eight that meet only the
    # poles within the seed scenario's bounds, vehicle 9 (whose reference runs through the
    # crate) off it while it goes round.
    table = printed[printed.index("| vehicle | RMS x [m]"):]
    rows = {line.split("|")[1].strip(): [float(v) for v in line.split("|")[2:5]]
            for line in table.splitlines()[2:11]}
    assert len(rows) == 9, printed
    for vehicle, rms in rows.items():
        bound = [0.6, 0.6, 0.03] if vehicle == "plant_9" else [0.08, 0.05, 0.03]
        assert all(a < b for a, b in zip(rms, bound)), (vehicle, rms)
    assert rows["plant_9"][0] > 0.1, "vehicle 9 went round the crate"


def test_far_from_everything_the_reference_passes_bit_for_bit(native):
    r, _, _ = native[AVOID]
    for k in range(1, 10):
        a, t = f"avoidance_{k}", f"trajectory_{k}"
        for name in ("x_ref", "y_ref", "z_ref", "vx_ref", "psi_ref", "jx_ref", "sz_ref"):
            assert np.array_equal(r[f"{a}.{name}"], r[f"{t}.{name}"]), (k, name)
        # Well clear of everything (the filter acts within 1.51 m here), no correction:
        # the acceleration the trajectory's own. Every vehicle is that far at times but
        # the centre one, under the balloon, and vehicle 9, by the crate.
        far = r[f"world.clearance_{k}"] > 1.6
        assert far.any() or k in (5, 9), k
        for axis in "xyz":
            assert np.all(r[f"{a}.correction_{axis}"][far] == 0.0), (k, axis)
            assert np.array_equal(r[f"{a}.a{axis}_ref"][far], r[f"{t}.a{axis}_ref"][far]), (k, axis)
        # And where it corrects, the output is the trajectory's plus the correction.
        for axis in "xyz":
            assert np.array_equal(r[f"{a}.a{axis}_ref"], r[f"{t}.a{axis}_ref"] + r[f"{a}.correction_{axis}"])


def test_the_swap_keeps_every_pair_apart_and_brings_every_vehicle_home(native):
    r, printed, world = native[SWAP]
    assert "world: no collision" in printed and world["crashes"] == [], printed
    closest = min(c["clearance"] for c in world["closest"])
    # ORCA keeps the references 2 x 0.55 m apart; the vehicles within their tracking.
    assert 0.1 < closest < 0.25, world["closest"]
    match = re.search(r"swarm: every vehicle at its goal by t = ([0-9.]+) s", printed)
    assert match and float(match.group(1)) < 15.0, printed
    got = arrivals(r)
    assert all(t is not None and t < 15.0 for t in got.values()), got


def test_downwash_changes_nothing_where_orca_keeps_the_vehicles_side_by_side(native):
    """Planar ORCA keeps the vehicles 1.07 m apart or more horizontally, all at one
    altitude; gym-pybullet-drones' wake is centimetres wide a few millimetres below a
    vehicle, so the Downwash pushes with 0.2 mN at most (measured) and the swap with it off
    flies the same to a micrometre."""
    on, _, world_on = native[SWAP]
    off, _, world_off = native["swap_still"]
    forces = [np.max(np.abs(on[f"downwash.downwash_force_{k}"])) for k in range(1, 9)]
    assert 0 < max(forces) < 1e-3, forces
    assert all(np.all(off[f"downwash.downwash_force_{k}"] == 0) for k in range(1, 9))
    for k in range(1, 9):
        for v in "xyz":
            assert np.max(np.abs(on[f"plant_{k}.{v}"] - off[f"plant_{k}.{v}"])) < 1e-6, (k, v)
    closest = [min(c["clearance"] for c in w["closest"]) for w in (world_on, world_off)]
    assert abs(closest[0] - closest[1]) < 1e-6, closest


@pytest.mark.parametrize("master", ["fmpy_ssp", "libcosim"])
@pytest.mark.parametrize("system", [AVOID, SWAP])
def test_other_masters_fly_the_guidance_systems_clear(master, system, native):
    """fmpy.ssp and libcosim at 10 ms: no collision, and each vehicle's minimum clearance
    within 1 cm of quadfmu run's Jacobi at the same step (fmpy.ssp's first step is its own:
    it hands every component its inputs' start values, and its flight departs from the
    others' by millimetres)."""
    r = masters.RUNNERS[master](str(packaged(system, ".ssp")), stop=STOPS[system], step=COARSE)
    reference, _, _ = native["avoid_jacobi" if system == AVOID else "swap_jacobi"]
    vehicles = 9 if system == AVOID else 8
    got = clearances(r, vehicles)
    want = clearances(reference, vehicles)
    for k in got:
        assert got[k].min() > 0.1, (master, system, k, got[k].min())
        assert abs(got[k].min() - want[k].min()) < 0.01, (master, system, k, got[k].min(), want[k].min())
    if system == SWAP:
        assert all(t is not None and t < 15.0 for t in arrivals(r).values()), arrivals(r)
