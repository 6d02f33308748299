"""Bring your own law: `quadfmu new controller` scaffolds (a Rust crate built offline
against this checkout, a pythonfmu class built by pythonfmu's builder), each flying the
seed circle in `quadfmu compare` beside the built-in laws and an FMU written without
either template (tests/fixtures/external-law); `compare --controller` and
`run --controller` take any FMU with the drop-in ports and name every port that does not
match before any run; a campaign flies such an FMU through its SSP."""

import csv
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from conftest import DROP_IN as BUILT_IN
from master_helpers import ROOT, make_ssp, read_csv, rewrite_member, run
# The embedded interpreter of a pythonfmu FMU is the python3 on PATH: this one, which has
# pythonfmu.
PY_ENV = dict(os.environ, PATH=f"{pathlib.Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")


def cargo():
    found = os.environ.get("CARGO") or shutil.which("cargo") or str(pathlib.Path.home() / ".cargo/bin/cargo")
    if not pathlib.Path(found).exists() and not shutil.which(found):
        pytest.fail("cargo is needed to build the Rust scaffold")
    return found


@pytest.fixture(scope="module")
def rust_law(quadfmu_bin, tmp_path_factory):
    """`quadfmu new controller MyLaw`, built offline against this checkout: its own test
    (`cargo test --release`: the seed circle in-process), then its packager, the program
    `cargo run --release` runs. The workspace's target folder is shared, so the crates.io
    dependencies and quadfmu's crates the workspace's tests built are reused (one build:
    `cargo test` builds the program too, and `cargo run` would build it again with the
    features of the normal dependencies only)."""
    crate = tmp_path_factory.mktemp("rust") / "MyLaw"
    done = run(quadfmu_bin, "new", "controller", "MyLaw", "--out", crate)
    assert done.returncode == 0, done.stderr
    assert "cargo run --release" in done.stdout
    for f in ("Cargo.toml", "Cargo.lock", "README.md", "src/lib.rs", "src/main.rs", "tests/seed_circle.rs"):
        assert (crate / f).is_file(), f
    assert f'path = "{ROOT}/fmu"' in (crate / "Cargo.toml").read_text()
    target = ROOT / "target"
    env = dict(os.environ, CARGO_TARGET_DIR=str(target))
    tested = subprocess.run([cargo(), "test", "--release", "--offline", "--quiet", "--test", "seed_circle"], cwd=crate, env=env,
                            capture_output=True, text=True)
    assert tested.returncode == 0, tested.stdout + tested.stderr
    assert "test flies_the_seed_circle ... ok" in tested.stdout or "1 passed" in tested.stdout, tested.stdout
    packaged = run(target / "release" / "my_law-fmu", cwd=crate)
    assert packaged.returncode == 0, packaged.stderr
    fmu = crate / "MyLaw.fmu"
    assert pathlib.Path(packaged.stdout.strip()).resolve() == fmu.resolve(), packaged.stdout
    return crate, fmu


@pytest.fixture(scope="module")
def python_law(quadfmu_bin, tmp_path_factory):
    """`quadfmu new controller PyLaw --python`, built by `python -m pythonfmu build`."""
    where = tmp_path_factory.mktemp("python") / "PyLaw"
    done = run(quadfmu_bin, "new", "controller", "PyLaw", "--python", "--out", where)
    assert done.returncode == 0, done.stderr
    for f in ("PyLaw.py", "README.md", "test_PyLaw.py"):
        assert (where / f).is_file(), f
    built = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "PyLaw.py"], cwd=where,
                           capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
    return where, where / "PyLaw.fmu"


@pytest.fixture(scope="module")
def external_law(tmp_path_factory):
    """An FMU from anywhere: a pythonfmu class written without quadfmu's template
    (tests/fixtures/external-law: no units, no diagnostics, a subset of the inputs)."""
    where = tmp_path_factory.mktemp("external")
    shutil.copy(ROOT / "tests" / "fixtures" / "external-law" / "ExternalLaw.py", where)
    built = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "ExternalLaw.py"], cwd=where,
                           capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
    return where / "ExternalLaw.fmu"


def rows_of(out):
    with open(out / "compare.csv") as f:
        return {r["controller"]: r for r in csv.DictReader(f)}


@pytest.fixture(scope="module")
def study(quadfmu_bin, rust_law, python_law, external_law, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    done = run(quadfmu_bin, "compare", "--controller", rust_law[1], "--controller", python_law[1],
               "--controller", external_law, "--trajectories", "circle", "--conditions", "nominal", "--out", out, "--quiet", env=PY_ENV)
    assert done.returncode == 0, done.stderr
    return out, done


def test_both_scaffolds_fly_the_seed_circle_beside_the_built_in_laws(study):
    out, done = study
    rows = rows_of(out)
    assert list(rows) == BUILT_IN + ["MyLaw", "PyLaw", "ExternalLaw"]
    assert all(r["error"] == "" for r in rows.values()), rows
    for name in ("MyLaw", "PyLaw"):
        r = rows[name]
        for axis in "xyz":
            assert float(r[f"rms_{axis}"]) < 0.05, r
        assert float(r["max_tilt_deg"]) < 45, r
        assert f"| {name} | nominal |" in done.stdout
    # The same law, in Rust fed through and in Python computed in the step (1 ms later):
    # close, not equal.
    for axis in "xyz":
        a, b = float(rows["MyLaw"][f"rms_{axis}"]), float(rows["PyLaw"][f"rms_{axis}"])
        assert abs(a - b) < 0.01, (axis, a, b)
    assert f"{len(BUILT_IN) + 3} runs in" in done.stderr


def test_an_fmu_from_anywhere_flies_beside_them(study):
    """Only `omega_cmd[1..4]` out and the inputs it reads in, no units: it flies the seed
    circle in the same study (a PD without feed-forward: centimetres behind)."""
    out, done = study
    r = rows_of(out)["ExternalLaw"]
    assert r["error"] == "", r
    for axis in "xyz":
        assert float(r[f"rms_{axis}"]) < 0.1, r
    assert "| ExternalLaw | nominal |" in done.stdout

def test_the_built_in_rows_do_not_change_beside_them(quadfmu_bin, study, tmp_path):
    out, _ = study
    done = run(quadfmu_bin, "compare", "--trajectories", "circle", "--conditions", "nominal", "--out", tmp_path,
               "--quiet")
    assert done.returncode == 0, done.stderr
    alone, beside = rows_of(tmp_path), rows_of(out)
    assert list(alone) == BUILT_IN
    for name in BUILT_IN:
        assert alone[name] == beside[name], name


def test_the_python_scaffold_test_passes(python_law):
    """(The Rust scaffold's own test runs in the fixture that builds it.)"""
    where, _ = python_law
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_PyLaw.py"],
                          cwd=where, env=PY_ENV, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "1 passed" in done.stdout, done.stdout


def test_run_flies_a_system_with_the_controller_swapped(quadfmu_bin, rust_law, circle_tracking_ssp, tmp_path):
    out = tmp_path / "mine.csv"
    done = run(quadfmu_bin, "run", circle_tracking_ssp, "--controller", rust_law[1], "--out", out)
    assert done.returncode == 0, done.stderr
    data = read_csv(out)
    # On the circle at 10 s: (cos 10, sin 10, 1).
    assert abs(data["plant.x"][-1] - (-0.839)) < 0.05 and abs(data["plant.z"][-1] - 1.0) < 0.05
    assert "| RMS x error" in done.stdout and "seed Table 3" not in done.stdout
    # MyLaw is the one flying: without its position gain the circle is lost (CascadedPid
    # has no kp_xy to set).
    done = run(quadfmu_bin, "run", circle_tracking_ssp, "--controller", rust_law[1], "--out", out, "--quiet",
               "--set", "controller.kp_xy=0")
    assert done.returncode == 0, done.stderr
    assert abs(read_csv(out)["plant.x"][-1] - (-0.839)) > 0.05


def test_ports_that_do_not_match_are_named_in_one_message_before_any_run(quadfmu_bin, rust_law,
                                                                         circle_tracking_ssp, tmp_path):
    def wrong(text):
        return text.replace('name="x"', 'name="x_pos"').replace('name="omega_cmd[4]"', 'name="omega_cmd_4"')

    bad = rewrite_member(rust_law[1], tmp_path / "Bad.fmu", "modelDescription.xml", wrong)
    done = run(quadfmu_bin, "compare", "--controller", bad, "--out", tmp_path / "out")
    assert done.returncode == 2, done.stderr
    message = done.stderr.strip().splitlines()[-1]
    assert f"{bad} is not a drop-in controller: no output omega_cmd[4]; input x_pos: no output of that name " \
           "in Trajectory or Quadrotor" in message, message
    assert not (tmp_path / "out").exists() and "runs" not in done.stderr
    done = run(quadfmu_bin, "run", circle_tracking_ssp, "--controller", bad, "--out", tmp_path / "r.csv")
    assert done.returncode == 2, done.stderr
    message = done.stderr.strip().splitlines()[-1]
    assert "no output omega_cmd[4]" in message and "input x_pos: no output of that name in trajectory or plant" \
        in message, message
    assert not (tmp_path / "r.csv").exists()
    # Two controllers of one name, and a path that is not there.
    done = run(quadfmu_bin, "compare", "--controller", rust_law[1], "--controller", rust_law[1])
    assert done.returncode == 2 and "already has a controller named MyLaw" in done.stderr, done.stderr
    done = run(quadfmu_bin, "compare", "--controller", tmp_path / "Nothing.fmu")
    assert done.returncode == 2 and "Nothing.fmu: no such file" in done.stderr, done.stderr


def test_a_campaign_flies_the_controller_through_its_system(quadfmu_bin, rust_law, quadrotor_fmu, trajectory_fmu,
                                                            tmp_path):
    ssp = make_ssp(tmp_path / "Mine.ssp", trajectory=trajectory_fmu, controller=rust_law[1], plant=quadrotor_fmu)
    campaign = tmp_path / "gains.toml"
    campaign.write_text(f'system = "{ssp}"\n[grid]\n"controller.kp_xy" = [4.0, 9.0]\n')
    done = run(quadfmu_bin, "sweep", campaign, "--out", tmp_path, "--quiet")
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "gains.csv") as f:
        rows = list(csv.DictReader(f))
    assert [float(r["controller.kp_xy"]) for r in rows] == [4.0, 9.0]
    assert all(float(r["rms_x"]) < 0.05 for r in rows), rows
    assert float(rows[0]["rms_x"]) != float(rows[1]["rms_x"])


@pytest.mark.parametrize("args, message", [
    (["Cascaded-Pid"], "must be a letter followed by letters, digits or _"),
    (["Lqr"], "is the name of one of quadfmu's own models"),
    (["X", "--python", "--quadfmu", "/tmp"], "cannot be used with"),
])
def test_new_refuses_what_it_cannot_make(quadfmu_bin, tmp_path, args, message):
    done = run(quadfmu_bin, "new", "controller", *args, "--out", tmp_path / "p")
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert not (tmp_path / "p").exists()


def test_new_never_overwrites(quadfmu_bin, tmp_path):
    (tmp_path / "p").mkdir()
    (tmp_path / "p" / "keep.txt").write_text("mine")
    done = run(quadfmu_bin, "new", "controller", "Mine", "--python", "--out", tmp_path / "p")
    assert done.returncode == 2 and "is not an empty folder" in done.stderr, done.stderr
    assert os.listdir(tmp_path / "p") == ["keep.txt"]
