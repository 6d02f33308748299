"""`quadfmu compare`: the default study (every drop-in controller x 4 trajectories x 3 plant
conditions) in one process; its tables, CSV, report and plots, and a failed run kept as a
row instead of ending the study."""

import csv

import pytest

from conftest import DROP_IN as CONTROLLERS
from master_helpers import run


@pytest.fixture(scope="module")
def study(quadfmu_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    done = run(quadfmu_bin, "compare", "--out", out)
    assert done.returncode == 0, done.stderr
    with open(out / "compare.csv") as f:
        rows = list(csv.DictReader(f))
    return out, done, rows


def test_every_combination_ran(study):
    _, _, rows = study
    assert len(rows) == len(CONTROLLERS) * 4 * 3
    assert {r["controller"] for r in rows} == set(CONTROLLERS)
    assert {r["trajectory"] for r in rows} == {"circle", "figure_eight", "waypoints", "step"}
    assert {r["condition"] for r in rows} == {"nominal", "mass+30%", "motor-lag-40ms"}
    assert all(r["error"] == "" for r in rows), [r for r in rows if r["error"]]


def test_new_controllers_meet_the_tracking_bound_on_the_seed_circle(study):
    _, _, rows = study
    for r in rows:
        if r["trajectory"] == "circle" and r["condition"] == "nominal" and r["controller"] != "CascadedPid":
            for axis in "xyz":
                assert float(r[f"rms_{axis}"]) <= 0.02, r


def test_every_controller_stays_stable_under_the_perturbed_plants(study):
    _, _, rows = study
    for r in rows:
        if r["trajectory"] == "circle":
            assert float(r["rms_3d"]) < 0.2 and float(r["max_tilt_deg"]) < 68.7, r


def test_the_plant_conditions_change_the_plant_only(study):
    """+30 % mass needs +30 % thrust: the effort (sum of squared rotor speeds) grows by
    that much, whichever controller flies; a 40 ms motor lag changes it little."""
    _, _, rows = study
    by = {(r["controller"], r["trajectory"], r["condition"]): float(r["effort"]) for r in rows}
    for c in CONTROLLERS:
        nominal = by[(c, "waypoints", "nominal")]
        assert abs(by[(c, "waypoints", "mass+30%")] / nominal - 1.3) < 0.01, c
        assert abs(by[(c, "waypoints", "motor-lag-40ms")] / nominal - 1.0) < 0.01, c


def test_tables_report_and_plots(study):
    out, done, _ = study
    for t in ("circle", "figure_eight", "waypoints", "step"):
        assert f"## {t} " in done.stdout
        png = out / f"compare_{t}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"(compare_{t}.png)" in (out / "compare.md").read_text()
    assert done.stdout.count("| Mpc | motor-lag-40ms |") == 4
    assert "72 runs in" in done.stderr


def test_a_failed_run_is_a_row_not_the_end(quadfmu_bin, tmp_path):
    args = ["compare", "--controllers", "Lqr", "--trajectories", "step",
            "--conditions", "nominal,omega_max=-5", "--stop", "4", "--out", tmp_path]
    done = run(quadfmu_bin, *args)
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(tmp_path / "compare.csv")))
    assert rows[0]["error"] == "" and "omega_max" in rows[1]["error"], rows
    # Without --world the CSV has the columns it always had.
    assert "collisions" not in rows[0], rows[0]
    assert "failed:" in done.stdout
    assert run(quadfmu_bin, *args, "--strict").returncode == 1


@pytest.mark.parametrize("args, message", [
    (["--trajectories", "spiral"], "choose from"),
    (["--conditions", "wind"], "expected nominal"),
    (["--controllers", "Nope"], "Nope.fmu is not in the folder"),
    # It said "is missing … run `make fmus`" with every FMU built (exit 1).
    (["--controllers", "Lqrr"], "controller Lqrr (did you mean Lqr?)"),
    (["--controllers", "Lqrr"], ": " + ", ".join(CONTROLLERS)),
    (["--controllers", "Trajectory"], "is not a drop-in controller"),
    (["--stop", "-1"], "-1 must be above 0"),
    (["--fmus", "/nonexistent"], "/nonexistent/Trajectory.fmu is missing"),
    (["--world", "/nonexistent/course.toml"], "--world /nonexistent/course.toml: "),
    (["--avoid"], "--world <COURSE>"),
])
def test_bad_arguments_are_refused_with_a_reason(quadfmu_bin, tmp_path, args, message):
    done = run(quadfmu_bin, "compare", "--out", tmp_path / "out", *args)
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()


# A pole on the seed circle at (-1, 0), where the reference passes at t = pi s.
POLE = """[[obstacle]]
name = "pole"
shape = "cylinder"
center = [-1.0, 0.0]
radius = 0.15
top = 3.0
"""


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    path = tmp_path_factory.mktemp("course") / "pole.toml"
    path.write_text(POLE)
    return path


def fly_course(quadfmu_bin, out, course, *extra):
    done = run(quadfmu_bin, "compare", "--controllers", "CascadedPid,Lqr", "--trajectories", "circle",
               "--conditions", "nominal", "--world", course, "--stop", "6", "--out", out, *extra)
    assert done.returncode == 0, done.stderr
    with open(out / "compare.csv") as f:
        reader = csv.DictReader(f)
        return done, reader.fieldnames, {r["controller"]: r for r in reader}


def test_a_course_counts_collisions_and_the_filter_avoids_them(quadfmu_bin, tmp_path, course):
    done, columns, plain = fly_course(quadfmu_bin, tmp_path / "plain", course)
    assert columns[-4:] == ["collisions", "min_clearance", "crashes", "error"], columns
    assert "| settled [s] | collisions | min clearance [m] | crashes |" in done.stdout
    assert str(course) in (tmp_path / "plain" / "compare.md").read_text()
    for name, r in plain.items():
        assert r["error"] == "" and int(r["collisions"]) >= 1 and float(r["min_clearance"]) < 0, r
        assert r["crashes"] == "0", r
    _, _, avoid = fly_course(quadfmu_bin, tmp_path / "avoid", course, "--avoid")
    # The filter models CascadedPid's position loop: that controller keeps clear.
    pid = avoid["CascadedPid"]
    assert pid["collisions"] == "0" and float(pid["min_clearance"]) > 0, pid
    for name, r in avoid.items():
        assert float(r["min_clearance"]) > float(plain[name]["min_clearance"]), (r, plain[name])
    # The errors are against the trajectory's reference, which the filter leaves.
    assert float(pid["rms_3d"]) > float(plain["CascadedPid"]["rms_3d"]) + 0.1, (pid, plain["CascadedPid"])


def test_a_course_the_world_cannot_read_is_refused_naming_it(quadfmu_bin, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[obstacle]]\nshape = "cone"\n')
    done = run(quadfmu_bin, "compare", "--world", bad, "--out", tmp_path / "out")
    assert done.returncode == 2 and f"--world {bad}: world (TOML)" in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()
