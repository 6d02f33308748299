"""`quadfmu sweep`: a campaign's runs are exactly `quadfmu run --set`; failed runs are
rows; an interrupted campaign resumes; shards add up to the whole; the Parquet table is
the CSV; and on a local Ray cluster (127.0.0.1, started and stopped here) the same
200-run campaign gives the same table."""

import pathlib
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from master_helpers import run, started

ROOT = pathlib.Path(__file__).resolve().parents[1]
SSP = ROOT / "target" / "fmu" / "CircleTracking.ssp"


def campaign(tmp_path, name, body):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\nsystem = "{SSP}"\n' + body)
    return path


MASS = """
samples = 3
seed = 5
time_series = true
[grid]
"plant.m" = [1.1, 1.3]
[random]
"plant.Jx" = { uniform = [0.02, 0.026] }
"""


def table(path):
    return pd.read_csv(path, keep_default_na=False)


def test_a_run_in_a_sweep_is_quadfmu_run_with_its_values(quadfmu_bin, tmp_path):
    c = campaign(tmp_path, "mass", MASS)
    done = run(quadfmu_bin, "sweep", c, "--out", tmp_path / "out", "-j", "2")
    assert done.returncode == 0, done.stderr
    assert "| RMS x error, 3-10 s [m] | 6 |" in done.stdout
    t = table(tmp_path / "out" / "mass.csv")
    assert list(t["run"]) == list(range(6)) and set(t["status"]) == {"ok"}
    # Every run (on fresh and on reset instances): the same series, byte for byte, and
    # the same metrics as `quadfmu run --set` prints.
    for _, row in t.iterrows():
        k = int(row["run"])
        out = tmp_path / f"direct{k}.csv"
        direct = run(quadfmu_bin, "run", SSP, "--set", f"plant.m={row['plant.m']}",
                     "--set", f"plant.Jx={row['plant.Jx']}", "--out", out)
        assert direct.returncode == 0, direct.stderr
        assert out.read_bytes() == (tmp_path / "out" / "mass" / f"run_{k:06d}.csv").read_bytes(), k
        printed = [line for line in direct.stdout.splitlines() if line.startswith("| RMS x")][0]
        assert printed.split("|")[-2].strip() == f"{row['rms_x']:.4f}"
    # The Parquet table is the CSV's.
    p = pd.read_parquet(tmp_path / "out" / "mass.parquet")
    assert list(p.columns) == list(t.columns)
    assert np.array_equal(p["rms_z"].to_numpy(), t["rms_z"].to_numpy())
    assert np.array_equal(p["plant.Jx"].to_numpy(), t["plant.Jx"].to_numpy())
    md = (tmp_path / "out" / "mass.md").read_text()
    assert "| RMS z error, 3-10 s [m] | 6 |" in md and "mass_histograms.png" in md
    assert (tmp_path / "out" / "mass_vs_plant.m.png").stat().st_size > 10_000


def test_a_failed_run_is_a_row_with_its_error(quadfmu_bin, tmp_path):
    c = campaign(tmp_path, "bad", '[grid]\n"plant.m" = [1.2, -1.0, 1.3]\n')
    done = run(quadfmu_bin, "sweep", c, "--out", tmp_path, "-q")
    assert done.returncode == 0, done.stderr
    t = table(tmp_path / "bad.csv")
    assert list(t["status"]) == ["ok", "failed", "ok"]
    assert "plant.m" in t["error"][1] and t["rms_x"][1] == ""
    assert run(quadfmu_bin, "sweep", c, "--out", tmp_path, "-q", "--strict").returncode == 1


def test_shards_add_up_to_the_whole_campaign(quadfmu_bin, tmp_path):
    c = campaign(tmp_path, "mc", 'samples = 7\n[random]\n"plant.kb" = { normal = [1.5e-5, 3e-7] }\n')
    assert run(quadfmu_bin, "sweep", c, "--count").stdout.strip() == "7"
    assert run(quadfmu_bin, "sweep", c, "--out", tmp_path, "-q").returncode == 0
    for a, b in [(0, 3), (3, 7)]:
        done = run(quadfmu_bin, "sweep", c, "--runs", f"{a}..{b}", "--table", tmp_path / f"s{a}.csv", "-j", "1")
        assert done.returncode == 0, done.stderr
    whole = (tmp_path / "mc.csv").read_text().splitlines()
    parts = (tmp_path / "s0.csv").read_text().splitlines() + (tmp_path / "s3.csv").read_text().splitlines()[1:]
    assert parts == whole
    bad = run(quadfmu_bin, "sweep", c, "--runs", "5..9", "--table", tmp_path / "x.csv")
    assert bad.returncode != 0 and "0..7" in bad.stderr


def test_an_interrupted_campaign_resumes_where_it_stopped(quadfmu_bin, tmp_path):
    body = 'samples = 40\nstop = 20.0\n[random]\n"plant.m" = { uniform = [1.1, 1.3] }\n'
    c = campaign(tmp_path, "long", body)
    out = tmp_path / "out"
    progress = out / "long.progress.csv"
    with started(quadfmu_bin, "sweep", c, "--out", out, "-j", "1", "-q") as child:
        # Interrupt once a few runs are recorded (however long that takes here).
        while not (progress.exists() and len(progress.read_text().splitlines()) >= 4):
            assert child.poll() is None, child.communicate()
            time.sleep(0.05)
        child.send_signal(signal.SIGINT)
        _, err = child.communicate()
    assert child.returncode == 130, err
    assert "the same command resumes" in err
    assert not (out / "long.csv").exists()
    done_before = len(progress.read_text().splitlines()) - 1
    resumed = run(quadfmu_bin, "sweep", c, "--out", out, "-q")
    assert resumed.returncode == 0, resumed.stderr
    assert f"{40 - done_before} runs" in resumed.stderr and f"({done_before} done before, resumed)" in resumed.stderr
    assert not progress.exists()
    # The same table as a campaign never interrupted.
    fresh = run(quadfmu_bin, "sweep", c, "--out", tmp_path / "fresh", "-q")
    assert fresh.returncode == 0
    assert (out / "long.csv").read_text() == (tmp_path / "fresh" / "long.csv").read_text()
    # A changed campaign does not mix with an old progress file.
    shutil.copy(tmp_path / "fresh" / "long.csv", out / "long.progress.csv")
    (out / "long.progress.toml").write_text("other")
    changed = run(quadfmu_bin, "sweep", c, "--out", out, "-q")
    assert changed.returncode != 0 and "another version" in changed.stderr


def test_campaign_errors_are_usage_errors(quadfmu_bin, tmp_path):
    c = campaign(tmp_path, "e", '[grid]\n"m" = [1]\n')
    done = run(quadfmu_bin, "sweep", c)
    assert done.returncode == 2 and "INSTANCE.VARIABLE" in done.stderr


WIND_SSP = ROOT / "target" / "fmu" / "CircleTrackingWind.ssp"


@pytest.mark.parametrize("body, words", [
    ('[random]\n"plant.m" = { uniform = [0, inf] }\n', "plant.m: uniform needs finite a < b (got 0.0, inf)"),
    ('[random]\n"plant.mass" = { uniform = [1, 2] }\n', "plant.mass: plant has no variable mass (did you mean `m` (Mass)?)"),
    ('[grid]\n"controler.kp_x" = [1, 2]\n', "the system's components are trajectory, controller, plant, wind"),
    ('[random]\n"wind.seed" = { uniform = [0, 1000] }\n',
     "wind.seed: its draws are Real numbers; draw whole numbers with { integers = [low, high] } (wind.seed is an Integer)"),
    ('[set]\n"plant.drag_x" = "strong"\n', 'plant.drag_x: "strong" is not a number (plant.drag_x is a Real)'),
    ('stop = -1.0\n', "the campaign's plan: the stop time must be after the start time"),
    ('time_series = true\nstep = 1e-5\nstop = 100.0\n', "more than the 10 GB quadfmu writes without --force"),
])
def test_a_campaign_that_cannot_run_is_refused_before_anything_is_written(quadfmu_bin, tmp_path, body, words):
    """Each used to run every run to failure and exit 0, or to panic (uniform on [0, inf],
    exit 101), leaving progress files behind; now exit 2 and nothing written."""
    path = tmp_path / "c.toml"
    path.write_text(f'system = "{WIND_SSP}"\nsamples = 2\n' + body)
    out = tmp_path / "out"
    done = run(quadfmu_bin, "sweep", path, "--out", out)
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert words in done.stderr, done.stderr
    assert "panicked" not in done.stderr
    assert not out.exists(), list(out.iterdir())
    # Corrected, the campaign runs: nothing of the refused one is in its way.
    path.write_text(f'system = "{WIND_SSP}"\nsamples = 2\nstop = 0.2\n[random]\n"wind.seed" = {{ integers = [0, 1000] }}\n')
    done = run(quadfmu_bin, "sweep", path, "--out", out, "-q")
    assert done.returncode == 0, done.stderr


def test_integer_draws_seed_the_wind(quadfmu_bin, tmp_path):
    c = tmp_path / "seeds.toml"
    c.write_text(f'system = "{WIND_SSP}"\nsamples = 4\nstop = 4.0\nseed = 3\n'
                 '[random]\n"wind.seed" = { integers = [1, 1000000] }\n')
    done = run(quadfmu_bin, "sweep", c, "--out", tmp_path, "-q")
    assert done.returncode == 0, done.stderr
    t = table(tmp_path / "seeds.csv")
    assert set(t["status"]) == {"ok"}
    seeds = [int(s) for s in t["wind.seed"].astype(str)]
    assert all(1 <= s < 1000000 for s in seeds) and len(set(seeds)) == 4, seeds
    # Each run is `quadfmu run --set wind.seed=K`, and different seeds blow differently.
    assert len(set(t["rms_x"])) == 4
    md = (tmp_path / "seeds.md").read_text()
    assert "whole numbers 1 ≤ k < 1000000, uniform" in md


def test_a_campaign_whose_every_run_failed_exits_1(quadfmu_bin, tmp_path):
    c = campaign(tmp_path, "doomed", '[grid]\n"plant.m" = [-1.0, -2.0]\n')
    done = run(quadfmu_bin, "sweep", c, "--out", tmp_path, "-q")
    assert done.returncode == 1, done.stderr
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("quadfmu: error: every run of campaign doomed failed (2 of 2;"), last
    assert "run 0: " in last and "plant.m" in last, last
    assert list(table(tmp_path / "doomed.csv")["status"]) == ["failed", "failed"]


@pytest.mark.parametrize("args, words", [
    (["--runs", "0..1", "--table", "shard.txt"], "--table shard.txt: unknown kind of results file"),
    (["-j", "0"], "0 is not in 1.."),
])
def test_sweep_usage_errors_exit_2(quadfmu_bin, tmp_path, args, words):
    c = campaign(tmp_path, "u", '[grid]\n"plant.m" = [1.2]\n')
    done = run(quadfmu_bin, "sweep", c, "--out", tmp_path / "out", *args, cwd=tmp_path)
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert words in done.stderr, done.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "shard.txt").exists()


def test_ray_gives_the_local_table_on_200_runs(quadfmu_bin, tmp_path):
    body = 'samples = 100\n[grid]\n"plant.m" = [1.1, 1.3]\n[random]\n"plant.Jx" = { uniform = [0.02, 0.026] }\n"controller.kp_x" = { normal = [2.5, 0.2] }\n'
    c = campaign(tmp_path, "ray200", body)
    local = run(quadfmu_bin, "sweep", c, "--out", tmp_path / "local", "-q")
    assert local.returncode == 0, local.stderr
    # The Ray head in a network namespace of its own, with only the loopback: nothing it
    # starts can listen on another interface. Whatever happens, no Ray process stays.
    ray = pathlib.Path(sys.executable).parent / "ray"
    # A network namespace needs root (CAP_SYS_ADMIN): say so rather than let Ray listen
    # on every interface of the machine.
    probe = subprocess.run(["unshare", "--net", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"no network namespace here (unshare --net: {probe.stderr.strip()}): "
                    "Ray would listen on every interface, and tests bind to 127.0.0.1 only")
    script = [sys.executable, str(ROOT / "tests" / "ray_isolated.py"), str(c), str(quadfmu_bin), str(tmp_path / "ray")]
    isolated = ["unshare", "--net", "sh", "-c", 'ip link set lo up && exec "$@"', "sh", *script]
    try:
        done = subprocess.run(isolated, capture_output=True, text=True, start_new_session=True)
    finally:
        subprocess.run([str(ray), "stop", "--force"], capture_output=True)
    assert done.returncode == 0, done.stderr[-3000:]
    path = pathlib.Path(done.stdout.strip().splitlines()[-1])
    assert path.read_text() == (tmp_path / "local" / "ray200.csv").read_text()
    assert len(path.read_text().splitlines()) == 201


def test_a_world_campaign_tables_collisions_and_clearance_as_quadfmu_run_reports(quadfmu_bin, tmp_path):
    """A campaign over a system with a World: each row's collisions, smallest clearance and
    crashes are what `quadfmu run` with the row's values reports; the summary gives the
    collision rate per density, and its plots."""
    ssp = ROOT / "target" / "fmu" / "ForestAvoid.ssp"
    path = tmp_path / "forest.toml"
    path.write_text(f'name = "forest"\nsystem = "{ssp}"\nstop = 6.0\n'
                    '[grid]\n"world.forest_density" = [0.1, 0.3]\n"avoidance.max_correction" = [0.0, 20.0]\n')
    done = run(quadfmu_bin, "sweep", path, "--out", tmp_path / "out", "-j", "2")
    assert done.returncode == 0, done.stderr
    t = table(tmp_path / "out" / "forest.csv")
    assert list(t.columns)[-3:] == ["collisions", "min_clearance", "crashes"]
    for _, row in t.iterrows():
        direct = run(quadfmu_bin, "run", ssp, "--stop", "6", "--set", f"world.forest_density={row['world.forest_density']}",
                     "--set", f"avoidance.max_correction={row['avoidance.max_correction']}", "--out", tmp_path / "d.csv")
        assert direct.returncode == 0, direct.stderr
        counted = [line for line in direct.stdout.splitlines() if line.startswith("world: ")]
        collisions = 0 if "world: no collision" in counted else int(counted[0].split()[1].split("(")[0])
        assert row["collisions"] == collisions, (row, counted)
        clearance = [line for line in counted if "minimum clearance" in line][0]
        assert f"{row['min_clearance']:.3f} m" in clearance, (row, clearance)
        assert row["crashes"] == 0
    # Without the filter the circle meets a tree; with it, none.
    off, on = t[t["avoidance.max_correction"] == 0.0], t[t["avoidance.max_correction"] == 20.0]
    assert (off["collisions"] > 0).all() and (on["collisions"] == 0).all() and (on["min_clearance"] > 0).all()
    md = (tmp_path / "out" / "forest.md").read_text()
    assert "| world.forest_density | runs | collision rate |" in md
    assert "| avoidance.max_correction | runs | collision rate |" in md
    assert (tmp_path / "out" / "forest_safety_vs_world.forest_density.png").stat().st_size > 10_000
