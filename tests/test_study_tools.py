"""`compare` and `run` as study tools: `--set` on the controllers and the trajectory, a
plot per condition, one name per trajectory (the Trajectory FMU's), the CSV in the
table's units; `run`'s metrics as JSON and CSV with peak tilt and rotor saturation, the
seed's Table 3 column only for the seed scenario; the sweep summary's run counts and no
plot against a seed."""

import csv
import json

import pytest

from conftest import FMU_DIR
from master_helpers import run


def compare(quadfmu_bin, out, *args):
    done = run(quadfmu_bin, "compare", "--out", out, "--quiet", *args)
    assert done.returncode == 0, done.stderr
    with open(out / "compare.csv") as f:
        return done, list(csv.DictReader(f))


def test_a_heavier_vehicle_the_controller_knows_about(quadfmu_bin, tmp_path):
    """SlidingMode has no altitude integral: +30 % unmodelled mass leaves a steady
    altitude error; told the mass (`--set controller.m`), it has none."""
    args = ["--controllers", "SlidingMode", "--trajectories", "circle", "--conditions", "mass+30%"]
    _, unknown = compare(quadfmu_bin, tmp_path / "a", *args)
    done, known = compare(quadfmu_bin, tmp_path / "b", *args, "--set", "controller.m=1.56")
    assert float(unknown[0]["rms_z"]) > 0.1 and float(known[0]["rms_z"]) < 0.01, (unknown, known)
    assert "every run has controller.m=1.56" in (tmp_path / "b" / "compare.md").read_text()


def test_a_2_m_circle(quadfmu_bin, tmp_path):
    _, unit = compare(quadfmu_bin, tmp_path / "a", "--controllers", "Lqr", "--trajectories", "circle",
                      "--conditions", "nominal")
    _, wide = compare(quadfmu_bin, tmp_path / "b", "--controllers", "Lqr", "--trajectories", "circle",
                      "--conditions", "nominal", "--set", "trajectory.radius=2")
    # Twice the radius at the same rate: twice the speed and four times the acceleration.
    assert wide[0]["error"] == "" and float(wide[0]["effort"]) > float(unit[0]["effort"])
    assert float(wide[0]["max_tilt_deg"]) > float(unit[0]["max_tilt_deg"])


@pytest.mark.parametrize("args, message", [
    (["--set", "controller.nope=1"], "--set controller.nope=1: CascadedPid has no parameter or input nope; "
                                     "--set controller.nope=1: Lqr has no parameter or input nope"),
    (["--set", "wind.w20=1"], "a study's instances are trajectory, controller, plant"),
    (["--set", "trajectory.radius"], "expected INSTANCE.VARIABLE=VALUE"),
])
def test_bad_sets_are_refused_before_any_run(quadfmu_bin, tmp_path, args, message):
    done = run(quadfmu_bin, "compare", "--controllers", "CascadedPid,Lqr", "--out", tmp_path / "out", *args)
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()


def test_every_condition_is_plotted_and_the_csv_is_in_the_tables_units(quadfmu_bin, tmp_path):
    done, rows = compare(quadfmu_bin, tmp_path, "--controllers", "Lqr", "--trajectories", "step",
                         "--conditions", "nominal,mass+30%&motor-lag-40ms", "--stop", "4")
    for name in ("compare_step.png", "compare_step_mass+30pct_motor-lag-40ms.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG", name
        assert f"({name})" in (tmp_path / "compare.md").read_text()
    table = [line for line in done.stdout.splitlines() if line.startswith("| Lqr |")]
    for line, row in zip(table, rows):
        # max tilt [deg] is the 8th cell; the CSV has the same in degrees, unrounded.
        assert line.split("|")[8].strip() == f"{float(row['max_tilt_deg']):.1f}", (line, row)


def test_one_name_per_trajectory_the_old_one_an_alias(quadfmu_bin, tmp_path):
    done, rows = compare(quadfmu_bin, tmp_path, "--controllers", "Lqr", "--trajectories", "figure8",
                         "--conditions", "nominal", "--stop", "4")
    assert "note: trajectory figure8 is figure_eight" in done.stderr
    assert rows[0]["trajectory"] == "figure_eight" and (tmp_path / "compare_figure_eight.png").exists()
    assert "## figure_eight " in done.stdout


def test_run_writes_its_metrics_and_shows_the_seed_only_for_the_seed_scenario(quadfmu_bin, circle_tracking_ssp,
                                                                              tmp_path):
    out = tmp_path / "seed.csv"
    done = run(quadfmu_bin, "run", circle_tracking_ssp, "--out", out, "--quiet")
    assert done.returncode == 0, done.stderr
    assert "seed Table 3" in done.stdout
    lines = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
             for line in done.stdout.splitlines() if line.startswith("| ")}
    assert lines["max tilt, whole run [deg]"][0] == "-" and lines["rotor command at a limit [s]"][0] == "-"
    saved = json.loads((tmp_path / "seed.metrics.json").read_text())
    (vehicle,) = saved["vehicles"]
    assert vehicle["vehicle"] == "plant"
    assert f"{vehicle['rms_x']:.4f}" == lines["RMS x error, 3-10 s [m]"][1]
    assert f"{vehicle['max_tilt_deg']:.1f}" == lines["max tilt, whole run [deg]"][1]
    # The seed's PID keeps its rotors inside their limits (compare's circle table: 0).
    assert vehicle["saturated_s"] == 0
    (row,) = csv.DictReader(open(tmp_path / "seed.metrics.csv"))
    assert float(row["rms_z"]) == vehicle["rms_z"] and float(row["max_tilt_deg"]) == vehicle["max_tilt_deg"]
    # Another scenario: the seed's figures compare with nothing.
    done = run(quadfmu_bin, "run", circle_tracking_ssp, "--out", out, "--quiet", "--set", "controller.kp_z=1")
    assert done.returncode == 0, done.stderr
    assert "seed Table 3" not in done.stdout and "| RMS x error" in done.stdout


def test_run_reports_saturation_like_compare(quadfmu_bin, tmp_path):
    """Mpc on the circle saturates at take-off; run and compare count the same time."""
    _, rows = compare(quadfmu_bin, tmp_path / "c", "--controllers", "Mpc", "--trajectories", "circle",
                      "--conditions", "nominal")
    ssp = tmp_path / "Mpc.ssp"
    made = run(FMU_DIR.parent / "release" / "quadfmu-package", "ssp", ssp, f"trajectory={FMU_DIR / 'Trajectory.fmu'}",
               f"controller={FMU_DIR / 'Mpc.fmu'}", f"plant={FMU_DIR / 'Quadrotor.fmu'}")
    assert made.returncode == 0, made.stderr
    done = run(quadfmu_bin, "run", ssp, "--out", tmp_path / "mpc.csv", "--quiet")
    assert done.returncode == 0, done.stderr
    saved = json.loads((tmp_path / "mpc.metrics.json").read_text())["vehicles"][0]
    assert saved["saturated_s"] > 0
    assert saved["saturated_s"] == pytest.approx(float(rows[0]["saturated"]), abs=1e-9)
    assert saved["max_tilt_deg"] == pytest.approx(float(rows[0]["max_tilt_deg"]), abs=1e-9)


def test_the_sweep_summary_counts_its_runs_and_plots_nothing_against_a_seed(quadfmu_bin, tmp_path):
    c = tmp_path / "gusts.toml"
    c.write_text(f'system = "{FMU_DIR / "CircleTrackingWind.ssp"}"\nstop = 4.0\n'
                 '[grid]\n"plant.m" = [1.2, 1.3]\n"wind.seed" = [1, 2]\n')
    done = run(quadfmu_bin, "sweep", c, "--out", tmp_path / "out", "-q")
    assert done.returncode == 0, done.stderr
    md = (tmp_path / "out" / "gusts.md").read_text()
    assert "| metric | runs |" in md and "| RMS x error, 3-10 s [m] | 4 |" in md
    # In 4 s of gusts the seed's PID (6.28 s in still air) does not always settle.
    with open(tmp_path / "out" / "gusts.csv") as f:
        never = sum(float(r["settling_s"]) == float("inf") for r in csv.DictReader(f))
    assert 0 < never < 4
    assert f"| z settling time, 2 % band [s] | {4 - never} |" in md
    assert f"leaves out the {never} run(s) that never settled" in md
    assert (tmp_path / "out" / "gusts_vs_plant.m.png").exists()
    assert not (tmp_path / "out" / "gusts_vs_wind.seed.png").exists()
