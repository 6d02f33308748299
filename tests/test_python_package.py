"""The Python package (python/, installed into the venv by `make python`): its FMUs and
systems, and run / sweep / compare against the command line, number for number."""

import json
import signal
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT

quadfmu = pytest.importorskip("quadfmu", reason="the package is installed by `make python`")

SSP = ROOT / "target" / "fmu" / "CircleTracking.ssp"


def cli_table(path):
    """A table the command wrote, read as a user reads it: numbers as numbers, the text
    columns with "" where empty."""
    df = pd.read_csv(path)
    for c in df.columns:
        if not pd.api.types.is_numeric_dtype(df[c]):
            df[c] = df[c].fillna("")
    return df


def test_the_package_holds_the_fmus_and_systems_of_both_versions():
    import zipfile

    for fmi in (2, 3):
        assert {"Quadrotor", "CascadedPid", "Trajectory", "Wind", "Ekf", "World"} <= set(quadfmu.models(fmi))
        assert "CircleTracking" in quadfmu.systems(fmi)
        with zipfile.ZipFile(quadfmu.fmu("Quadrotor", fmi=fmi)) as z:
            md = z.read("modelDescription.xml").decode()
        assert f'fmiVersion="{fmi}.0"' in md
    # The packaged FMU is the one `make fmus` built, byte for byte.
    assert open(quadfmu.fmu("Quadrotor"), "rb").read() == (ROOT / "target/fmu/Quadrotor.fmu").read_bytes()
    with pytest.raises(quadfmu.UsageError, match="no FMU 'Nope'.*Quadrotor"):
        quadfmu.fmu("Nope")


def test_run_gives_the_command_lines_numbers_bit_for_bit(quadfmu_bin, tmp_path):
    out = tmp_path / "seed.csv"
    subprocess.run([quadfmu_bin, "run", SSP, "--out", out, "--quiet"], check=True, capture_output=True)
    cli = cli_table(out)
    df = quadfmu.run(SSP)
    assert list(df.columns) == list(cli.columns)
    assert len(df) == len(cli) == 10001
    for c in cli.columns:
        np.testing.assert_array_equal(df[c].to_numpy(), cli[c].to_numpy(), err_msg=c)
    # The metrics are the command's too (its metrics.json), and the seed's table is beside them.
    written = json.loads(out.with_suffix(".metrics.json").read_text())
    m = df.attrs["metrics"]
    cli_m = written["vehicles"][0] if "vehicles" in written else written
    flat = json.dumps(cli_m)
    for value in (m["rms_x"], m["rms_y"], m["rms_z"]):
        assert repr(value) in flat or f"{value}" in flat
    assert "seed Table 3" in df.attrs["report"]
    assert 0.02 < m["rms_x"] < 0.032 and 0.02 < m["rms_y"] < 0.032


def test_run_takes_the_command_lines_options(tmp_path):
    out = tmp_path / "short.csv"
    df = quadfmu.run(
        "CircleTracking",
        stop=2.0,
        output_interval=0.01,
        record=["plant.*"],
        set={"plant.m": 1.3, "controller.m": 1.3},
        out=out,
    )
    assert len(df) == 201 and df["time"].iloc[-1] == pytest.approx(2.0)
    assert all(c == "time" or c.startswith("plant.") for c in df.columns)
    # The file written is the same table.
    written = cli_table(out)
    np.testing.assert_array_equal(written["plant.z"].to_numpy(), df["plant.z"].to_numpy())
    # A single FMU runs alone, its variables named without an instance (as the command
    # line names them).
    alone = quadfmu.run(quadfmu.fmu("Quadrotor"), stop=0.5, set={"z0": 1.0})
    assert alone["z"].iloc[-1] < 1.0  # no thrust: it falls


def test_a_world_run_reports_the_collisions_the_command_line_reports(quadfmu_bin, tmp_path):
    system = ROOT / "target/fmu/FormationWorld.ssp"
    out = tmp_path / "f.csv"
    opts = ["--stop", "4", "--step", "0.01", "--record", "world.*"]
    subprocess.run([quadfmu_bin, "run", system, *opts, "--out", out, "--quiet"], check=True, capture_output=True)
    cli = json.loads(out.with_suffix(".world.json").read_text())
    df = quadfmu.run(system, stop=4.0, step=0.01, record=["world.*"])
    [world] = df.attrs["worlds"]
    assert world["instance"] == "world"
    assert world["collisions"] == cli["collisions"] and len(cli["collisions"]) >= 1
    assert world["closest"] == cli["closest"]
    assert len(df.attrs["vehicles"]) == 9


def test_errors_are_exceptions_with_the_masters_message():
    with pytest.raises(quadfmu.UsageError, match="--record nope"):
        quadfmu.run(record=["nope"], stop=0.1)
    with pytest.raises(quadfmu.UsageError, match="INSTANCE.VARIABLE=VALUE"):
        quadfmu.run(set={"m": 1}, stop=0.1)
    with pytest.raises(quadfmu.QuadfmuError, match="no variable|has no"):
        quadfmu.run(set={"plant.nope": 1}, stop=0.1)
    with pytest.raises(quadfmu.UsageError, match="output-interval"):
        quadfmu.run(output_interval=0.0015, stop=0.1)
    # Results that would not fit in memory are refused before the run (not an abort).
    with pytest.raises(quadfmu.UsageError, match="GB in memory.*force=True"):
        quadfmu.run(stop=1e6)
    # A value may begin with "-".
    assert quadfmu.run(start=-1.0, stop=-0.5, record=["plant.z"])["time"].iloc[0] == -1.0
    assert issubclass(quadfmu.UsageError, quadfmu.QuadfmuError)


def test_the_gil_is_released_while_it_runs():
    done = threading.Event()
    result = {}

    def fly():
        result["df"] = quadfmu.run(stop=60.0, record=["plant.z"])
        done.set()

    t = threading.Thread(target=fly)
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        done.wait(0.001)
    t.join()
    # With the GIL held through the run, this thread would not have run at all meanwhile.
    assert ticks > 10
    assert len(result["df"]) == 60001


def test_ctrl_c_stops_a_run_with_keyboard_interrupt(tmp_path):
    script = tmp_path / "long.py"
    script.write_text(
        textwrap.dedent(
            """
            import sys, quadfmu
            print("started", flush=True)
            try:
                quadfmu.run(stop=1e5, record=["plant.z"], output_interval=1.0)
            except KeyboardInterrupt:
                print("interrupted", flush=True)
                sys.exit(3)
            print("finished", flush=True)
            """
        )
    )
    p = subprocess.Popen([sys.executable, script], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "started"
        # Inside the run (1e5 s of flight takes minutes), then Ctrl-C.
        threading.Event().wait(1.0)
        p.send_signal(signal.SIGINT)
        rest = p.communicate(timeout=120)[0]
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert "interrupted" in rest and p.returncode == 3


CAMPAIGN = """
name = "{name}"
system = "{system}"
stop = 2.0
samples = 2
seed = 3
[grid]
"plant.m" = [1.1, 1.3]
[random]
"plant.Jx" = {{ uniform = [0.02, 0.026] }}
"""


def test_sweep_gives_the_command_lines_table(quadfmu_bin, tmp_path):
    for who in ("cli", "py"):
        (tmp_path / who).mkdir()
        (tmp_path / who / "c.toml").write_text(CAMPAIGN.format(name="masses", system=SSP))
    subprocess.run(
        [quadfmu_bin, "sweep", tmp_path / "cli/c.toml", "--out", tmp_path / "cli", "--quiet"],
        check=True,
        capture_output=True,
    )
    cli = cli_table(tmp_path / "cli/masses.csv")
    df = quadfmu.sweep(tmp_path / "py/c.toml", out=tmp_path / "py")
    assert len(df) == 4 and df.attrs["runs"] == 4 and df.attrs["failed"] == 0
    pd.testing.assert_frame_equal(df.reset_index(drop=True), cli)
    assert pd.api.types.is_float_dtype(df["rms_x"])
    with pytest.raises(quadfmu.UsageError):
        bad = tmp_path / "bad.toml"
        bad.write_text('name = "bad"\n[grid]\n"plant.nope" = [1, 2]\n')
        quadfmu.sweep(bad, out=tmp_path / "bad")


def test_compare_gives_the_command_lines_table(quadfmu_bin, tmp_path):
    args = dict(controllers="CascadedPid,Lqr", trajectories="circle", conditions="nominal,mass+30%", stop=3.0)
    subprocess.run(
        [quadfmu_bin, "compare", "--controllers", args["controllers"], "--trajectories", "circle",
         "--conditions", args["conditions"], "--stop", "3", "--out", tmp_path / "cli", "--quiet"],
        check=True,
        capture_output=True,
    )
    cli = cli_table(tmp_path / "cli/compare.csv")
    df = quadfmu.compare(out=tmp_path / "py", **args)
    assert len(df) == 4 and df.attrs["failed"] == 0
    pd.testing.assert_frame_equal(df, cli)
    assert "CascadedPid" in df.attrs["tables"]
    with pytest.raises(quadfmu.UsageError, match="nope"):
        quadfmu.compare(controllers="nope", trajectories="circle", stop=1.0, out=tmp_path / "x")


def test_the_command_line_comes_with_the_package(tmp_path):
    exe = ROOT / ".venv" / "bin" / "quadfmu"
    if not exe.exists():
        pytest.skip("the package's console script is in the venv that `make python` installed it into")
    out = tmp_path / "r.csv"
    r = subprocess.run([exe, "run", "--stop", "1", "--out", out], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "CircleTracking" in r.stdout and out.exists()
    assert subprocess.run([exe, "run", "--record", "nope"], capture_output=True, cwd=tmp_path).returncode == 2


def test_a_sweep_with_failed_runs_keeps_its_numbers_numeric(tmp_path):
    c = tmp_path / "c.toml"
    c.write_text(f'name = "partly"\nsystem = "{SSP}"\nstop = 1.0\n[grid]\n"plant.m" = [1.2, -1.0]\n')
    df = quadfmu.sweep(c, out=tmp_path)
    assert df.attrs["failed"] == 1
    assert pd.api.types.is_float_dtype(df["rms_x"])
    assert df["error"].iloc[0] == "" and df["error"].iloc[1] != ""
    c.write_text(f'name = "none"\nsystem = "{SSP}"\nstop = 1.0\n[grid]\n"plant.m" = [-1.0, -2.0]\n')
    with pytest.raises(quadfmu.QuadfmuError, match="every run of campaign none failed"):
        quadfmu.sweep(c, out=tmp_path)
