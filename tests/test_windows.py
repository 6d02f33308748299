"""Every FMU's binaries/win64 DLL (cross-built with mingw-w64 from the same source) loaded by
a small C host built with mingw, run under wine: the same values as the Linux library
loaded by the same host built with gcc, and the Quadrotor's hover exact. The host is
tests/host/fmi2host.c; wine 8 (Debian 12) lacks bcryptprimitives.dll, which Windows 10
and later have, so a stand-in (tests/host/bcryptprimitives.c) sits beside the host."""

import os
import pathlib
import shutil
import subprocess
import zipfile

import pytest

from conftest import with_its_stack

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMUS = sorted((ROOT / "target" / "fmu").glob("*.fmu"))
HOST = ROOT / "tests" / "host"
HOVER = (1.2 * 9.81 / (4 * 1.5e-5)) ** 0.5
STEPS, STEP = 500, 1e-3


def wine_binary():
    for candidate in ("/usr/lib/wine/wine64", shutil.which("wine64"), shutil.which("wine")):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    return None


@pytest.fixture(scope="module")
def hosts(tmp_path_factory):
    if not FMUS or "binaries/win64/Quadrotor.dll" not in zipfile.ZipFile(FMUS[0].parent / "Quadrotor.fmu").namelist():
        pytest.skip("the FMUs have no binaries/win64 (make fmus said why)")
    for tool in ("x86_64-w64-mingw32-gcc", "gcc"):
        if not shutil.which(tool):
            pytest.skip(f"{tool} is not installed")
    wine = wine_binary()
    if not wine:
        pytest.skip("wine is not installed (tools/system-deps.sh --windows)")
    where = tmp_path_factory.mktemp("hosts")
    source = HOST / "fmi2host.c"
    subprocess.run(["gcc", "-O2", "-o", where / "fmi2host", source, "-ldl"], check=True)
    subprocess.run(["x86_64-w64-mingw32-gcc", "-O2", "-o", where / "fmi2host.exe", source], check=True)
    subprocess.run(["gcc", "-O2", "-o", where / "fmi3host", HOST / "fmi3host.c", "-ldl"], check=True)
    subprocess.run(["x86_64-w64-mingw32-gcc", "-O2", "-o", where / "fmi3host.exe", HOST / "fmi3host.c"], check=True)
    subprocess.run(["x86_64-w64-mingw32-gcc", "-O2", "-shared", "-o", where / "bcryptprimitives.dll",
                    HOST / "bcryptprimitives.c", "-ladvapi32"], check=True)
    env = {**os.environ, "WINEPREFIX": str(where / "prefix"), "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree,mshtml="}
    subprocess.run([wine, "wineboot", "--init"], env=env, capture_output=True, check=True)
    try:
        yield where, wine, env
    finally:
        # The prefix's wineserver outlives the programs it ran: stop it.
        server = shutil.which("wineserver") or "/usr/lib/wine/wineserver64"
        subprocess.run([server, "-k"], env=env, capture_output=True)


def windows_path(path):
    """A path under / as wine's drive Z: sees it."""
    return "Z:" + str(path).replace("/", "\\")


def stop_marked(mark):
    """Kills every Betaflight SITL whose environment holds QUADFMU_TEST_MARK=mark (not
    wine's own processes, which carry it too)."""
    needle = f"QUADFMU_TEST_MARK={mark}".encode()
    for d in pathlib.Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if (os.readlink(d / "exe").endswith("betaflight_SITL")
                        and needle in (d / "environ").read_bytes().split(b"\0")):
                    os.kill(int(d.name), 9)
            except OSError:
                pass


def run_both(hosts, fmu, tmp_path, sets):
    """The values of every Real output after STEPS steps: Linux host, wine host."""
    from fmpy import read_model_description

    where, wine, env = hosts
    md = read_model_description(str(fmu))
    zipfile.ZipFile(fmu).extractall(tmp_path)
    ident = md.coSimulation.modelIdentifier
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    args = [str(STEPS), str(STEP)]
    for name, value in sets.items():
        args += ["set", f"{vr[name]}={value!r}"]
    for o in outputs:
        args += ["get", str(o)]
    linux = subprocess.run([where / "fmi2host", tmp_path / "binaries" / "linux64" / f"{ident}.so", md.guid,
                            (tmp_path / "resources").as_uri(), *args], capture_output=True, text=True)
    assert linux.returncode == 0, linux.stderr
    resources = "file:///" + windows_path(tmp_path / "resources").replace("\\", "/")
    # Output to files, not pipes: a process the FMU starts (FlightStack's SITL, a Linux
    # program wine runs for the DLL) inherits them, and wine cannot stop it when the DLL
    # asks; it is found by a mark in its environment and stopped here.
    mark = f"quadfmu-windows-test-{os.getpid()}-{ident}"
    out, err = tmp_path / "wine.out", tmp_path / "wine.err"
    try:
        with out.open("w") as o, err.open("w") as e:
            win = subprocess.run([wine, where / "fmi2host.exe", windows_path(tmp_path / "binaries" / "win64" / f"{ident}.dll"),
                                  md.guid, resources, *args], stdout=o, stderr=e, text=True,
                                 env={**env, "QUADFMU_TEST_MARK": mark})
    finally:
        stop_marked(mark)
    win.stdout = out.read_text()
    assert win.returncode == 0, err.read_text()
    parse = lambda out: {int(k): float(v) for k, v in (line.split("=") for line in out.split())}
    names = {v.valueReference: v.name for v in md.modelVariables}
    return ({names[k]: v for k, v in parse(linux.stdout).items()},
            {names[k]: v for k, v in parse(win.stdout).items()})


def test_every_fmu_carries_a_windows_dll():
    assert FMUS
    for fmu in FMUS:
        names = zipfile.ZipFile(fmu).namelist()
        if "binaries/win64/Quadrotor.dll" not in zipfile.ZipFile(fmu.parent / "Quadrotor.fmu").namelist():
            pytest.skip("the FMUs have no binaries/win64 (make fmus said why)")
        stem = fmu.stem
        assert f"binaries/win64/{stem}.dll" in names and f"binaries/linux64/{stem}.so" in names, fmu


def test_the_quadrotor_hovers_exactly_on_windows(hosts, tmp_path):
    speeds = {f"omega_cmd[{i}]": HOVER for i in range(1, 5)}
    linux, win = run_both(hosts, FMUS[0].parent / "Quadrotor.fmu", tmp_path, {"z0": 1.0, **speeds})
    assert (win["x"], win["y"], win["z"]) == (0.0, 0.0, 1.0)
    assert win == linux


@pytest.mark.parametrize("fmu", FMUS, ids=[f.stem for f in FMUS])
def test_the_windows_dll_gives_the_linux_values(hosts, fmu, tmp_path):
    linux, win = run_both(hosts, with_its_stack(fmu), tmp_path, {})
    assert linux.keys() == win.keys() and linux
    # The same source: the same numbers, to the last bits the two C libraries' sin, cos,
    # exp may differ in.
    # (The Mpc's solve_time is the wall time its QP took: not compared.)
    off = {k: (linux[k], win[k]) for k in linux
           if k != "solve_time" and abs(linux[k] - win[k]) > 1e-12 * max(1.0, abs(linux[k]))}
    assert not off, off


FMU3 = ROOT / "target" / "fmu3" / "Quadrotor.fmu"


def test_the_fmi3_quadrotor_hovers_exactly_on_windows(hosts, tmp_path):
    """The FMI 3.0 archive's binaries/x86_64-windows DLL through the FMI 3.0 functions
    (tests/host/fmi3host.c under wine): the hover exact, every output the Linux one's."""
    from fmpy import read_model_description

    where, wine, env = hosts
    md = read_model_description(str(FMU3))
    zipfile.ZipFile(FMU3).extractall(tmp_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Float64"]
    args = [str(STEPS), str(STEP), "set", f"{vr['z0']}=1.0"]
    for i in range(1, 5):
        args += ["set", f"{vr[f'omega_cmd[{i}]']}={HOVER!r}"]
    for o in outputs:
        args += ["get", str(o)]
    linux = subprocess.run([where / "fmi3host", tmp_path / "binaries" / "x86_64-linux" / "Quadrotor.so", md.guid,
                            str(tmp_path / "resources") + "/", *args], capture_output=True, text=True)
    assert linux.returncode == 0, linux.stderr
    win = subprocess.run([wine, where / "fmi3host.exe",
                          windows_path(tmp_path / "binaries" / "x86_64-windows" / "Quadrotor.dll"), md.guid,
                          windows_path(tmp_path / "resources") + "\\", *args], capture_output=True, text=True, env=env)
    assert win.returncode == 0, win.stderr
    parse = lambda out: {int(k): float(v) for k, v in (line.split("=") for line in out.split())}
    a, b = parse(linux.stdout), parse(win.stdout)
    assert a == b and len(a) == len(outputs)
    assert (b[vr["x"]], b[vr["y"]], b[vr["z"]]) == (0.0, 0.0, 1.0)
