"""The packaged FMUs and SSPs in the tools users run them in, with their default values:
the FMI project's reference importer fmusim (FMI 2.0 and 3.0, Co-Simulation and Model
Exchange), FMUComplianceChecker (FMI 2.0, both interfaces) and OpenModelica's OMSimulator
(every SSP), each against the same FMU or system in `quadfmu run`.

Each tool is taken from PATH (CI puts the folder of tools built from their sources there);
a test whose tool is missing skips and names it."""

import pathlib
import re
import shutil
import subprocess

import numpy as np
import pytest

from conftest import FMU_DIR, ROOT, with_its_stack
from master_helpers import read_csv, run

FMU3_DIR = ROOT / "target" / "fmu3"
QUADFMU = ROOT / "target" / "release" / "quadfmu"
NAMES = sorted(p.stem for p in FMU_DIR.glob("*.fmu"))
SSPS = sorted(FMU_DIR.glob("*.ssp")) + sorted(FMU3_DIR.glob("*.ssp"))


# Guards against a hang only (a loaded 2-core machine runs the longest, FormationWorld in
# OMSimulator, in ~1 min; ten times that still passes): subprocess.run kills the tool.
HANG = 1200


def tool(name):
    path = shutil.which(name)
    if path is None:
        pytest.skip(f"{name} is not on PATH: this test runs the FMUs in {name} where it is installed")
    return path


def packaged(directory, name):
    """The FMU to run with its defaults (FlightStack: with a Betaflight SITL to talk to)."""
    path = directory / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `make fmus` (or `make test`) first")
    return with_its_stack(path)


def close(a, b, rel=1e-9):
    """Equal to the precision a CSV of 12 significant digits keeps."""
    return np.abs(a - b) <= rel * np.maximum(1.0, np.abs(b))


# --- fmusim ---------------------------------------------------------------------------


@pytest.mark.parametrize("interface", ["cs", "me"])
@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("name", NAMES)
def test_fmusim_runs_every_fmu_with_its_defaults(name, version, interface, tmp_path):
    """fmusim with nothing but the interface type: the DefaultExperiment, every start
    value the FMU's own; no error, no warning, every output it records finite — and the
    same FMU alone in `quadfmu run` (its solver rk4, fmusim's Euler: with the defaults
    nothing moves that a solver could tell apart) gives fmusim's every column."""
    from test_reference_fmus import assert_equal_columns, read
    fmusim = tool("fmusim")
    fmu = packaged(FMU_DIR if version == "2.0" else FMU3_DIR, name)
    out = tmp_path / "fmusim.csv"
    done = subprocess.run([fmusim, "--interface-type", interface, "--output-file", out, fmu],
                          capture_output=True, text=True, timeout=HANG)
    log = done.stdout + done.stderr
    assert done.returncode == 0, log
    assert not re.search(r"\[(Error|Warning|Fatal)\]", log), log
    theirs = read(out)
    assert float(theirs["time"][-1]) == pytest.approx(10.0) and len(theirs["time"]) > 1000
    for k, v in theirs.items():
        assert np.all(np.isfinite(np.array(v, dtype=float))), k
    ours = tmp_path / "quadfmu.csv"
    done = run(QUADFMU, "run", fmu, "--interface", interface, "--quiet", "--out", ours)
    assert done.returncode == 0, done.stderr
    # The MPC's solve_time is a wall-clock reading: no two runs agree on it.
    theirs.pop("solve_time", None)
    assert_equal_columns(read(ours), theirs, 1e-12, f"{name} {version} {interface}")


G = 9.81


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_fmusim_model_exchange_flies_the_quadrotor_as_physics_and_quadfmu_run_say(version, tmp_path):
    """Beyond the defaults (at rest on the ground), the Quadrotor in fmusim's Model
    Exchange with CVODE: dropped from 1 m with the rotors off it falls as z = 1 - g t²/2,
    rests on the ground from t = sqrt(2/g) on; with every command 10 % above hover it
    climbs at the constant acceleration 4 kb ω² / m - g (ideal motors, the defaults in
    Model Exchange: the rotors are at their command). `quadfmu run --interface me`
    (rk4) flies both the same."""
    from fmpy import read_model_description
    fmusim = tool("fmusim")
    fmu = packaged(FMU_DIR if version == "2.0" else FMU3_DIR, "Quadrotor")
    start = {v.name: float(v.start) for v in read_model_description(str(fmu)).modelVariables
             if v.name in ("m", "kb")}
    hover = (start["m"] * G / (4 * start["kb"])) ** 0.5
    command = 1.1 * hover
    climb = 4 * start["kb"] * command**2 / start["m"] - G
    cases = {"drop": ["z0=1"], "climb": [f"omega_cmd[{i}]={command!r}" for i in (1, 2, 3, 4)]}
    for case, sets in cases.items():
        out = tmp_path / f"{case}.csv"
        args = [fmusim, "--interface-type", "me", "--solver", "cvode", "--tolerance", "1e-10",
                "--stop-time", "1", "--output-interval", "0.01", "--output-file", out]
        for s in sets:
            args += ["--start-value", *s.split("=")]
        done = subprocess.run([*args, fmu], capture_output=True, text=True, timeout=HANG)
        assert done.returncode == 0, done.stdout + done.stderr
        theirs = read_csv(out)
        t, z = theirs["time"], theirs["z"]
        if case == "drop":
            falling, landed = t < (2 / G) ** 0.5 - 0.01, t > (2 / G) ** 0.5 + 0.01
            assert np.allclose(z[falling], 1 - G * t[falling] ** 2 / 2, atol=1e-8, rtol=0)
            assert landed.sum() > 40 and np.all(z[landed] == 0.0)
        else:
            assert np.allclose(z, climb * t**2 / 2, atol=1e-8, rtol=0)
            assert np.allclose(theirs["omega[1]"], command, rtol=1e-12, atol=0)
        ours = tmp_path / f"{case}_quadfmu.csv"
        sets = [a for s in sets for a in ("--set", s)]
        done = run(QUADFMU, "run", fmu, "--interface", "me", *sets, "--stop", "1",
                   "--output-interval", "0.01", "--quiet", "--out", ours)
        assert done.returncode == 0, done.stderr
        ours = read_csv(ours)
        # fmusim adds a row at each event (the touchdown): compare at the grid's times.
        grid = np.isin(np.round(t, 9), np.round(ours["time"], 9))
        assert grid.sum() == len(ours["time"])
        assert np.allclose(z[grid], ours["z"], atol=1e-8, rtol=0), case


# --- FMUComplianceChecker -------------------------------------------------------------


def summary(log):
    """The counts of FMUComplianceChecker's closing summary."""
    m = re.search(r"FMU reported:\s+(\d+) warning\(s\) and error\(s\)\s+Checker reported:\s+"
                  r"(\d+) Warning\(s\)\s+(\d+) Error\(s\)", log)
    assert m, log
    return tuple(int(g) for g in m.groups())


@pytest.mark.parametrize("interface", ["cs", "me"])
@pytest.mark.parametrize("name", NAMES)
def test_the_compliance_checker_finds_nothing(name, interface, tmp_path):
    check = tool("fmuCheck.linux64")
    fmu = packaged(FMU_DIR, name)
    done = subprocess.run([check, "-k", interface, "-o", tmp_path / "out.csv", fmu],
                          capture_output=True, text=True, cwd=tmp_path,
                          timeout=HANG)
    log = done.stdout + done.stderr
    assert summary(log) == (0, 0, 0), log
    assert "[FATAL]" not in log and "Simulation finished successfully" in log, log


# --- OMSimulator ----------------------------------------------------------------------


def omsimulator(*args, cwd):
    """OMSimulator with `args` in `cwd`, its results in cwd/oms.csv, its temporary folders
    in cwd/temp; its log, after asserting it ended well."""
    oms = tool("OMSimulator")
    done = subprocess.run([oms, *args[:-1], "--resultFile=oms.csv", f"--tempDir={cwd / 'temp'}", args[-1]],
                          capture_output=True, text=True, cwd=cwd, timeout=HANG)
    log = done.stdout + done.stderr
    assert done.returncode == 0, log
    return log


def oms_run(ssp, where, stop):
    """OMSimulator on `ssp` in a folder of its own (its temporary folders are named by a
    seed it repeats), one row per time (`--emitEvents=false`), its CSV as columns named
    `component.variable` as quadfmu run names them."""
    where.mkdir()
    log = omsimulator(f"--stopTime={stop}", "--emitEvents=false", ssp, cwd=where)
    assert not re.search(r"^error:|info:\s+[1-9]\d* errors", log, re.M), log
    # Clean: the only warnings are the ones the FMUs raise about the flight (a World's
    # collisions), which quadfmu run reports too.
    warnings = [line for line in log.splitlines() if line.startswith("warning:")]
    assert all("collides with obstacle" in w for w in warnings), log
    r = read_csv(where / "oms.csv")
    # It writes the stop time twice (the last step, then termination): one row per time.
    _, first = np.unique(r["time"], return_index=True)
    system = next(iter(k for k in r if k != "time")).split(".")[0]
    prefix = f"{system}.{system}."
    return {k.removeprefix(prefix): v[first] for k, v in r.items()}, log


def without_feed_through(ssp, tmp_path):
    """`component.output` of every output that depends on no input of its FMU (fmpy reads
    each component's ModelStructure): what OMSimulator records is then the value after the
    step, as quadfmu run's; an output fed through from inputs is recorded by OMSimulator
    before that instant's inputs are set, by quadfmu run after."""
    import zipfile

    from fmpy import read_model_description

    ssd = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    unpacked = tmp_path / "components"
    zipfile.ZipFile(ssp).extractall(unpacked)
    names = []
    for component, source in re.findall(r'<ssd:Component name="([^"]+)"[^>]*source="([^"]+)"', ssd):
        md = read_model_description(str(unpacked / source))
        names += [f"{component}.{u.variable.name}" for u in md.outputs
                  if not any(d.causality == "input" for d in u.dependencies)]
    return names


# The systems with a World (its ~430 outputs recorded at every 1 ms step) over their first
# seconds only, to keep CI short: the formation past vehicle 9's first crash into the crate
# (2.46 s), the avoidance over its first half second, the swap past the vehicles' leaving
# (2 s).
SHORTER = {"FormationWorld": 3.0, "FormationWorldAvoid": 0.5, "SwarmSwap": 2.5, "ForestAvoid": 3.0}


@pytest.mark.parametrize("ssp", SSPS, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_omsimulator_flies_every_system_as_quadfmu_run_does(ssp, tmp_path):
    """Every system in OMSimulator (its FixedStepMaster, as the SSD's annotation asks) over
    the SSD's whole experiment (the guidance systems' first seconds): every output not fed through equal, row for row, to the
    same system in `quadfmu run` (jacobi-feedthrough, which OMSimulator's master is)."""
    stop = float(re.search(r'stopTime="([^"]+)"',
                           __import__("zipfile").ZipFile(ssp).read("SystemStructure.ssd").decode()).group(1))
    stop = min(stop, SHORTER.get(ssp.stem, stop))
    oms, log = oms_run(ssp, tmp_path / "oms", stop)
    done = run(QUADFMU, "run", ssp, "--quiet", "--stop", stop, "--out", tmp_path / "quadfmu.csv")
    assert done.returncode == 0, done.stderr
    ours = read_csv(tmp_path / "quadfmu.csv")
    assert len(oms["time"]) == len(ours["time"]) and np.all(close(oms["time"], ours["time"]))
    compared = [k for k in without_feed_through(ssp, tmp_path) if k in ours]
    assert len(compared) >= 20, compared
    assert all(k in oms for k in compared), [k for k in compared if k not in oms]
    # OMSimulator counts time as t += h, quadfmu run as t0 + k·h: the two differ in the
    # last bit now and then, which a smooth system does not feel (the Trajectory's cos t
    # moves by ~1e-16). The Sensors FMU stamps its samples with that time, and the EKF's
    # delayed-horizon fusion can then take a measurement one step apart: from the first
    # stamp that differs, the two agree to 1e-5 instead.
    rows = len(ours["time"])
    if ssp.stem == "CircleTrackingPropulsion":
        # Its start saturates the rotor commands while the battery limits the power the
        # ESCs get: the controller's anti-windup switches a step apart when its inputs
        # differ in the last bit (the time above), and its commands and the bus voltage
        # differ for the first tenth of a second. The flight is the same: the positions
        # agree to 1e-5 m (measured: 1.6e-6).
        for k in ("plant.x", "plant.y", "plant.z"):
            assert np.max(np.abs(oms[k] - ours[k])) < 1e-5, k
        return
    stamps = [k for k in compared if k.startswith("sensors") and k.endswith("_time")]
    apart = [np.argmax(oms[k] != ours[k]) for k in stamps if np.any(oms[k] != ours[k])]
    split = min(apart, default=rows)
    for k in compared:
        bad = ~np.concatenate([close(oms[k][:split], ours[k][:split]),
                               close(oms[k][split:], ours[k][split:], rel=1e-5)])
        assert not bad.any(), (k, ours["time"][bad][:3], oms[k][bad][:3], ours[k][bad][:3])
    if "Sensors" in ssp.stem:
        assert abs(max(abs(oms[k][split] - ours[k][split]) for k in stamps)) < 1e-15
    # The World's course reached OMSimulator: it flags the crash quadfmu run reports.
    if ssp.stem == "FormationWorld":
        assert 'vehicle 9 collides with obstacle "crate"' in log, log


# OMSimulator 3.0 imports no FMI 3.0 Model Exchange.
@pytest.mark.parametrize("version, mode", [("2.0", "me"), ("2.0", "cs"), ("3.0", "cs")])
@pytest.mark.parametrize("name", NAMES)
def test_omsimulator_runs_every_fmu_alone(name, version, mode, tmp_path):
    """An FMU given to OMSimulator alone, with its defaults: Model Exchange (its default,
    with CVODE) or Co-Simulation."""
    fmu = packaged(FMU_DIR if version == "2.0" else FMU3_DIR, name)
    log = omsimulator(f"--mode={mode}", "--stopTime=1", fmu, cwd=tmp_path)
    assert not re.search(r"^(error|warning):", log, re.M), log
    r = read_csv(tmp_path / "oms.csv")
    assert r["time"][-1] == pytest.approx(1.0)
    assert all(np.all(np.isfinite(v)) for v in r.values())
