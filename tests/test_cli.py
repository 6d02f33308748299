"""`quadfmu` as a user meets it: the plan of a run, usage errors and exit codes, warnings
about silent mistakes, interruption, pipes, results options, and a binary that moves."""

import os
import re
import resource
import shutil
import signal
import time
import urllib.request
import zipfile

import numpy as np
import pytest

from master_helpers import ROOT, make_ssp, read_csv, rewrite_member, run, started


def csv_times(path):
    return read_csv(path)["time"]


# --- the plan of a run --------------------------------------------------------------------

def test_a_step_that_does_not_divide_the_run_ends_with_a_shorter_one(quadfmu_bin, tmp_path):
    out = tmp_path / "r.csv"
    done = run(quadfmu_bin, "run", "--stop", "10", "--step", "3", "--out", out)
    assert done.returncode == 0, done.stderr
    assert "3 steps of 3 s and a last one of 1 s" in done.stdout, done.stdout
    assert list(csv_times(out)) == [0.0, 3.0, 6.0, 9.0, 10.0]

    done = run(quadfmu_bin, "run", "--step", "0.0015", "--out", out)
    assert done.returncode == 0, done.stderr
    assert "6666 steps of 0.0015 s and a last one of 0.001 s" in done.stdout, done.stdout
    t = csv_times(out)
    assert len(t) == 6668 and t[-1] == 10.0 and t[-2] == pytest.approx(9.999)

    done = run(quadfmu_bin, "run", "--stop", "0.4", "--step", "1", "--out", out)
    assert done.returncode == 0, done.stderr
    assert "1 step of 0.4 s" in done.stdout, done.stdout
    assert list(csv_times(out)) == [0.0, 0.4]


def test_an_fmu_that_cannot_vary_its_step_refuses_a_shorter_last_step(quadfmu_bin, quadrotor_fmu, controller_fmu,
                                                                      trajectory_fmu, tmp_path):
    fixed = rewrite_member(quadrotor_fmu, tmp_path / "Quadrotor.fmu", "modelDescription.xml",
                           lambda xml: xml.replace('canHandleVariableCommunicationStepSize="true"',
                                                   'canHandleVariableCommunicationStepSize="false"'))
    assert 'canHandleVariableCommunicationStepSize="false"' in zipfile.ZipFile(fixed).read("modelDescription.xml").decode()
    ssp = make_ssp(tmp_path / "Fixed.ssp", trajectory=trajectory_fmu, controller=controller_fmu, plant=fixed)
    done = run(quadfmu_bin, "run", ssp, "--step", "0.0015", "--out", tmp_path / "r.csv")
    assert done.returncode == 2, done.stderr  # an option that does not fit the system
    assert "does not divide" in done.stderr and "cannot take a shorter last step" in done.stderr, done.stderr
    assert "plant" in done.stderr
    done = run(quadfmu_bin, "run", ssp, "--step", "0.002", "--stop", "1", "--out", tmp_path / "r.csv")
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("args, words", [
    (["--stop", "inf"], "inf is not a finite number"),
    (["--stop", "nan"], "nan is not a finite number"),
    (["--start", "-inf"], "-inf is not a finite number"),
    (["--step", "0"], "0 must be above 0"),
    (["--step", "-1"], "-1 must be above 0"),
    (["--output-interval", "0"], "0 must be above 0"),
    (["--realtime", "-2"], "-2 must not be negative"),
    (["--loop-iterations", "0"], "0 is not in 1.."),
    (["--set", "plant"], "expected INSTANCE.VARIABLE=VALUE"),
    (["--output-interval", "0.0015"], "must be a positive multiple of the step 0.001"),
    (["--record", "nothing.*"], "--record nothing.*: matches no output"),
    (["--wait"], "--view"),
    (["--algorithm", "magic"], "invalid value 'magic'"),
    (["--frobnicate"], "unexpected argument '--frobnicate'"),
    # These exited 1.
    (["--stop", "-1"], "the stop time must be after the start time (got start 0, stop -1)"),
    (["--start", "20"], "the stop time must be after the start time"),
    (["--step", "1e-13"], "that is too many to run"),
    # A name nothing has: the names meant, or the components there are.
    (["--set", "plant.mass=1.5"], "plant.mass: plant has no variable mass (did you mean `m` (Mass)?)"),
    (["--set", "*.mass=1.5"], "*.mass: no component has a variable mass (did you mean `m`"),
    (["--set", "plant.kbb=1"], "(did you mean `kb`"),
    (["--set", "controler.kp_x=1"],
     "there is no component named controler (did you mean `controller`?); the system's components are trajectory, controller, plant"),
    (["--set", "plant.x=1"], "plant.x: cannot be set, it is a continuous output"),
    (["--set", "plant.m=heavy"], 'plant.m: "heavy" is not a number (plant.m is a Real)'),
    (["--set", "plant.dynamics=fast"], '"fast" is not one of seed, rigid_body'),
])
def test_usage_errors_exit_2_with_a_message(quadfmu_bin, tmp_path, args, words):
    done = run(quadfmu_bin, "run", *args, "--out", tmp_path / "r.csv")
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert words in done.stderr, done.stderr
    assert "panicked" not in done.stderr
    assert not (tmp_path / "r.csv").exists()


def test_an_fmu_run_alone_takes_its_variables_by_bare_name(quadfmu_bin, quadrotor_fmu, tmp_path):
    """Alone, an FMU's variables have no instance prefix: `--set z0=1` sets its start
    value (the check once looked for a component named "" and refused every name); a
    prefixed, unknown or malformed one is a usage error that lists what there is."""
    out = tmp_path / "alone.csv"
    done = run(quadfmu_bin, "run", quadrotor_fmu, "--set", "z0=1", "--stop", "0.01", "--out", out)
    assert done.returncode == 0, done.stderr
    first = read_csv(out)
    assert first["z"][0] == 1.0
    for bad, words in [
        ("plant.z0=1", "Quadrotor has no variable plant.z0; the parameters and inputs: omega_cmd[1]"),
        ("zz0=1", "(did you mean `vz0` (Initial velocity z (inertial)) or `z0` (Initial altitude z)?)"),
        ("z0=abc", '"abc" is not a number (Quadrotor.z0 is a Real)'),
        ("x=1", "cannot be set, it is a continuous output"),
    ]:
        done = run(quadfmu_bin, "run", quadrotor_fmu, "--set", bad, "--out", tmp_path / "bad.csv")
        assert done.returncode == 2 and words in done.stderr, (bad, done.stderr)
        assert not (tmp_path / "bad.csv").exists()


@pytest.mark.parametrize("name", ["broken.fmu", "broken.ssp", "broken"])
def test_a_file_that_is_no_archive_is_named_neither_fmu_nor_ssp(quadfmu_bin, tmp_path, name):
    """`run` takes an FMU or an SSP: a file that is neither said "not an SSP archive",
    whatever its name."""
    (tmp_path / name).write_text("not a zip")
    done = run(quadfmu_bin, "run", tmp_path / name, "--out", tmp_path / "r.csv")
    assert done.returncode == 1, done.stderr
    assert f"{name}: neither an FMU nor an SSP" in done.stderr, done.stderr
    assert "panicked" not in done.stderr


@pytest.mark.parametrize("name", ["r.txt", "r", "r.CSV.gz"])
def test_a_results_file_of_unknown_kind_is_refused(quadfmu_bin, tmp_path, name):
    """It used to be written as CSV whatever its name."""
    done = run(quadfmu_bin, "run", "--out", tmp_path / name)
    assert done.returncode == 2, done.stderr
    assert "unknown kind of results file; give .csv, or .parquet (.pq) for Parquet" in done.stderr, done.stderr
    assert not (tmp_path / name).exists()


def test_a_result_beyond_10_gb_is_refused_unless_forced(quadfmu_bin, tmp_path):
    """`--step 1e-9` only warned (about 10070 GB then) and started writing, 7 GB in 20 s."""
    out = tmp_path / "huge.csv"
    done = run(quadfmu_bin, "run", "--step", "1e-9", "--out", out)
    assert done.returncode == 2, done.stderr
    assert ("this run's results (10000000001 rows of 61 columns in" in done.stderr
            and "would be about 11590.0 GB, more than the 10 GB quadfmu writes without --force" in done.stderr), done.stderr
    assert not out.exists()
    # Parquet is estimated at half: 100,000 s of every output is about 50 GB.
    done = run(quadfmu_bin, "run", "--stop", "100000", "--out", tmp_path / "huge.parquet")
    assert done.returncode == 2 and "about 58.0 GB" in done.stderr, done.stderr
    # Written less often it fits: at a 2 ms step 20,000 s of every output would be 11.6 GB,
    # one column once a second is 20,001 rows (10 million steps, half those of a 1 ms step).
    done = run(quadfmu_bin, "run", "--stop", "20000", "--step", "0.002", "--out", out)
    assert done.returncode == 2 and "about 11.6 GB" in done.stderr, done.stderr
    done = run(quadfmu_bin, "run", "--stop", "20000", "--step", "0.002", "--output-interval", "1",
               "--record", "plant.z", "--out", out, "--quiet")
    assert done.returncode == 0, done.stderr


def test_help_version_completions_and_a_bare_command(quadfmu_bin):
    done = run(quadfmu_bin, "--help")
    assert "with FMI 2.0 and FMI 3.0 FMUs (Co-Simulation and Model Exchange)" in " ".join(done.stdout.split()), done.stdout
    for command in ("run", "bench", "view", "import", "completions"):
        done = run(quadfmu_bin, command, "--help")
        assert done.returncode == 0, (command, done.stderr)
        assert f"Usage: quadfmu {command}" in done.stdout, done.stdout
    done = run(quadfmu_bin, "--version")
    assert done.returncode == 0 and re.fullmatch(r"quadfmu \d+\.\d+\.\d+\n", done.stdout), done.stdout
    done = run(quadfmu_bin)
    assert done.returncode == 0 and "Commands:" in done.stdout and "run" in done.stdout, done.stdout
    done = run(quadfmu_bin, "completions", "bash")
    assert done.returncode == 0 and "_quadfmu()" in done.stdout
    done = run(quadfmu_bin, "bench", "--repeat", "0")
    assert done.returncode == 2 and "--repeat" in done.stderr, done.stderr


def test_realtime_paces_a_run_without_the_viewer(quadfmu_bin, tmp_path):
    """0.5 s simulated at 5x real time cannot take less than 0.1 s (a lower bound only:
    a loaded machine may take longer)."""
    began = time.monotonic()
    done = run(quadfmu_bin, "run", "--stop", "0.5", "--realtime", "5", "--out", tmp_path / "r.csv", "--quiet")
    took = time.monotonic() - began
    assert done.returncode == 0, done.stderr
    assert took >= 0.1, took
    assert re.search(r"\(\d+(\.\d+)?x real time\)", done.stdout), done.stdout


# --- silent mistakes are no longer silent ----------------------------------------------------

def without_connection(ssp, out, connector):
    def edit(ssd):
        cut = re.sub(rf'<ssd:Connection startElement="trajectory" startConnector="{connector}"[^>]*/>', "", ssd)
        assert cut != ssd
        return cut
    return rewrite_member(ssp, out, "SystemStructure.ssd", edit)


def test_an_unconnected_input_is_reported_and_strict_refuses_it(quadfmu_bin, circle_tracking_ssp, tmp_path):
    ssp = without_connection(circle_tracking_ssp, tmp_path / "NoZ.ssp", "z_ref")
    done = run(quadfmu_bin, "run", ssp, "--out", tmp_path / "r.csv")
    assert done.returncode == 0, done.stderr
    assert "warning: controller.z_ref is not connected: it keeps its start value 0.0" in done.stderr, done.stderr
    assert abs(read_csv(tmp_path / "r.csv")["plant.z"][-1]) < 0.05  # it flies at z_ref = 0
    done = run(quadfmu_bin, "run", ssp, "--strict", "--out", tmp_path / "r.csv")
    assert done.returncode == 1
    assert "--strict makes them errors" in done.stderr.strip().splitlines()[-1], done.stderr
    done = run(quadfmu_bin, "run", circle_tracking_ssp, "--strict", "--out", tmp_path / "r.csv")
    assert done.returncode == 0 and "warning" not in done.stderr, done.stderr


def test_a_parameter_set_on_one_fmu_that_another_has_is_reported(quadfmu_bin, tmp_path):
    out = tmp_path / "r.csv"
    done = run(quadfmu_bin, "run", "--set", "plant.m=1.5", "--out", out)
    assert done.returncode == 0
    assert "controller.m = 1.2, plant.m = 1.5: the components disagree on m" in done.stderr, done.stderr
    assert "--set '*.m=VALUE'" in done.stderr
    done = run(quadfmu_bin, "run", "--set", "*.m=1.5", "--out", out)
    assert done.returncode == 0 and "disagree" not in done.stderr, done.stderr
    # The controller now knows the mass: its hover thrust is 1.5 g.
    assert read_csv(out)["controller.u1"][-1] == pytest.approx(1.5 * 9.81, rel=0.02)
    done = run(quadfmu_bin, "run", "--set", "plant.m=1.5", "--strict", "--out", out)
    assert done.returncode == 1


def test_fly_the_seed_scenario_around_an_imported_plant(quadfmu_bin, tmp_path):
    drone = tmp_path / "MyDrone.fmu"
    done = run(quadfmu_bin, "import", ROOT / "tests" / "cad" / "quad.urdf", "--out", drone)
    assert done.returncode == 0, done.stderr
    out = tmp_path / "r.csv"
    done = run(quadfmu_bin, "run", "--plant", drone, "--out", out)
    assert done.returncode == 0, done.stderr
    note = next(line for line in done.stderr.splitlines() if "controller takes the plant's" in line)
    m = float(re.search(r"m = ([0-9.e-]+)", note).group(1))
    assert m != pytest.approx(1.2) and note.endswith("MyDrone.fmu"), note
    assert "disagree" not in done.stderr
    csv = read_csv(out)
    assert csv["controller.u1"][-1] == pytest.approx(m * 9.81, rel=0.02)
    # A plant swapped in: no seed column (the seed's Table 3 is for the seed's vehicle).
    assert "0.0320" not in done.stdout, done.stdout
    rms_x = float(re.search(r"RMS x error, 3-10 s \[m\]\s*\|\s*([0-9.]+)\s*\|", done.stdout).group(1))
    assert rms_x < 0.05


# --- interruption, pipes, large output ----------------------------------------------------------

def test_a_huge_run_warns_and_ctrl_c_ends_it_cleanly(quadfmu_bin, tmp_path):
    out = tmp_path / "big.csv"
    with started(quadfmu_bin, "run", "--stop", "100000", "--force", "--out", out) as process:
        warning = process.stderr.readline()
        # 60 outputs of the three FMUs and the time.
        assert "warning: this run writes 100000001 rows of 61 columns" in warning, warning
        assert "GB as CSV" in warning and "--output-interval or --record" in warning
        # Let it write rows past the metric window's start (t = 3 s: about 1 kB a row),
        # then press Ctrl-C.
        while process.poll() is None and (not out.exists() or out.stat().st_size < 5_000_000):
            time.sleep(0.05)
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate()
    assert process.returncode == 130, stderr
    stopped = float(re.search(r"interrupted at t = ([0-9.]+) s after (\d+) of 100000000 steps", stdout).group(1))
    assert "| metric" in stdout and "so far" in stdout, stdout
    lines = out.read_text().splitlines()
    assert all(line.count(",") == 60 for line in lines), "a row was cut"
    assert float(lines[-1].split(",")[0]) == pytest.approx(stopped, abs=1e-9)


def test_strict_refuses_a_large_result_before_writing_it(quadfmu_bin, tmp_path):
    """`--stop 100000 --strict` only warned about the size and wrote 39.8 GB: the size
    warning is a warning like the others, and --strict makes it an error before the run."""
    out = tmp_path / "big.csv"
    done = run(quadfmu_bin, "run", "--stop", "1000", "--strict", "--out", out)
    assert done.returncode == 1, done.stderr
    warning, error = done.stderr.strip().splitlines()[-2:]
    assert "warning: this run writes 1000001 rows of 61 columns" in warning, done.stderr
    assert "--strict makes them errors (nothing was run or written)" in error, done.stderr
    assert not out.exists() and "steps of" not in done.stdout, done.stdout


def test_a_closed_pipe_ends_the_run_quietly(quadfmu_bin, tmp_path):
    """`quadfmu run | head -1`."""
    with started(quadfmu_bin, "run", "--out", tmp_path / "r.csv") as process:
        first = process.stdout.readline()
        process.stdout.close()
        process.wait()
        stderr = process.stderr.read()
    assert "steps of 0.001 s" in first
    assert process.returncode == 0, stderr
    assert "panicked" not in stderr and "Broken pipe" not in stderr, stderr


# --- results ---------------------------------------------------------------------------------------

def test_output_interval_and_record_choose_rows_and_columns(quadfmu_bin, tmp_path):
    out = tmp_path / "r.csv"
    done = run(quadfmu_bin, "run", "--output-interval", "0.01", "--record", "plant.*", "--record", "*.u1", "--out", out)
    assert done.returncode == 0, done.stderr
    csv = read_csv(out)
    assert len(csv["time"]) == 1001 and csv["time"][1] == pytest.approx(0.01)
    assert set(csv) == {"time", "controller.u1"} | {f"plant.{v}" for v in
                                                    ("x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
                                                     "omega[1]", "omega[2]", "omega[3]", "omega[4]", "ax", "ay", "az",
                                                     "specific_force_x", "specific_force_y", "specific_force_z",
                                                     "q_w", "q_x", "q_y", "q_z", "thrust[1]", "thrust[2]", "thrust[3]",
                                                     "thrust[4]", "battery_voltage", "battery_current", "battery_soc",
                                                     "battery_power")}
    full = tmp_path / "full.csv"
    assert run(quadfmu_bin, "run", "--out", full).returncode == 0
    every = read_csv(full)
    assert np.array_equal(csv["plant.z"], every["plant.z"][::10])


def test_parquet_results_read_in_pandas_pyarrow_and_polars(quadfmu_bin, tmp_path):
    import pandas
    import polars
    import pyarrow.parquet

    csv, parquet = tmp_path / "r.csv", tmp_path / "r.parquet"
    assert run(quadfmu_bin, "run", "--out", csv, "--quiet").returncode == 0
    done = run(quadfmu_bin, "run", "--out", parquet, "--quiet")
    assert done.returncode == 0, done.stderr
    expected = read_csv(csv)
    table = pyarrow.parquet.read_table(parquet)
    assert table.num_rows == 10001 and table.schema.field("plant.z").type == "double"
    frames = {"pandas": pandas.read_parquet(parquet), "polars": polars.read_parquet(parquet).to_pandas()}
    for name, frame in frames.items():
        assert list(frame.columns) == list(expected), name
        for column, values in expected.items():
            assert np.array_equal(frame[column].to_numpy(), values), (name, column)
    assert parquet.stat().st_size < csv.stat().st_size


def test_metrics_do_not_hold_the_run_in_memory(quadfmu_bin, tmp_path):
    """A 1000 s run (a million steps) with its metrics: the peak memory stays that of a
    short run; holding every sample would add 72 MB."""
    def peak(stop):
        before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        done = run(quadfmu_bin, "run", "--stop", stop, "--record", "plant.z", "--output-interval", "1",
                   "--out", tmp_path / "r.csv")
        assert done.returncode == 0, done.stderr
        assert "| metric" in done.stdout
        return max(before, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
    short = peak("10")
    long = peak("1000")
    assert long - short < 20_000, (short, long)  # kB


# --- a binary that moves ------------------------------------------------------------------------------

def test_a_copied_binary_runs_imports_and_views(quadfmu_bin, tmp_path):
    """Copied to a directory with nothing else, quadfmu carries the seed scenario, the
    Quadrotor FMU and the viewer page."""
    home = tmp_path / "elsewhere"
    home.mkdir()
    binary = home / "quadfmu"
    shutil.copy(quadfmu_bin, binary)
    env = {k: v for k, v in os.environ.items() if not k.startswith("QUADFMU_")}
    done = run(binary, "run", "--stop", "1", "--out", home / "r.csv", cwd=home, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("CircleTracking.ssp (the seed scenario built into quadfmu)"), done.stdout
    assert "quadfmu-" not in done.stdout + done.stderr, done.stdout  # no unpacked copy named
    done = run(binary, "import", ROOT / "tests" / "cad" / "quad.urdf", "--out", home / "Drone.fmu", cwd=home, env=env)
    assert done.returncode == 0, done.stderr
    assert zipfile.ZipFile(home / "Drone.fmu").read("modelDescription.xml")
    with started(binary, "view", home / "r.csv", "--port", "0", cwd=home, env=env) as viewer:
        line = viewer.stdout.readline()
        url = re.search(r"http://127\.0\.0\.1:\d+/?\S*", line).group(0)
        page = urllib.request.urlopen(url, timeout=30).read().decode()
        assert "<html" in page.lower() and "<script" in page.lower()


def test_quadfmu_package_parses_its_arguments_as_quadfmu_does(quadfmu_bin, quadrotor_fmu, tmp_path):
    """quadfmu-package's options are clap's too (they were parsed by hand): --help for each
    command, usage errors exit 2 with the form expected, a negative start time is a value,
    and --exchange stays an alias of --model-exchange."""
    from master_helpers import PACKAGE
    for command in ("fmu", "docs", "ssp"):
        done = run(PACKAGE, command, "--help")
        assert done.returncode == 0 and "Usage: quadfmu-package " + command in done.stdout, done.stderr
    done = run(PACKAGE, "ssp", tmp_path / "x.ssp", "plant")
    assert done.returncode == 2 and "components are given as NAME=path/to.fmu" in done.stderr, done.stderr
    done = run(PACKAGE, "ssp", tmp_path / "x.ssp", f"plant={quadrotor_fmu}", "--set", "m=2")
    assert done.returncode == 2 and "give it as INSTANCE.NAME=VALUE" in done.stderr, done.stderr
    done = run(PACKAGE, "ssp", tmp_path / "x.ssp", f"plant={quadrotor_fmu}", "--start", "-1", "--stop", "1",
               "--exchange", "plant")
    assert done.returncode == 0, done.stderr
    ssd = zipfile.ZipFile(tmp_path / "x.ssp").read("SystemStructure.ssd").decode()
    assert 'startTime="-1.0"' in ssd and 'implementation="ModelExchange"' in ssd, ssd
