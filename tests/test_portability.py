"""The FMUs' Linux libraries load on any x86_64 Linux with glibc 2.17 or later (manylinux2014:
RHEL/CentOS 7, Ubuntu 14.04 and later), as `make fmus` builds them with zig against glibc
2.17's symbol versions (tools/linux.sh): every binaries/linux64 and binaries/x86_64-linux
library asks for no newer symbol version and needs only libraries such a system has, exports
no unwinder of its own, and loads; the export layer, built the same way, still catches a panic
at the C boundary. The ELF is read with binutils' readelf."""

import ctypes
import os
import pathlib
import re
import shutil
import subprocess
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMUS = sorted((ROOT / "target" / "fmu").glob("*.fmu")) + sorted((ROOT / "target" / "fmu3").glob("*.fmu"))
BUILD_NOTE = ROOT / "target" / "dist" / "linux-build.txt"

# manylinux2014 (PEP 599): the newest symbol version of each versioned library it allows.
NEWEST = {"GLIBC": (2, 17), "GCC": (4, 8, 0), "GLIBCXX": (3, 4, 19), "CXXABI": (1, 3, 7)}
# The libraries a manylinux2014 system has that a Rust library may need (no libstdc++: the
# FMUs have no C++ in them).
ALLOWED_NEEDED = {"libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2", "librt.so.1",
                  "libgcc_s.so.1", "ld-linux-x86-64.so.2"}


def readelf(*args):
    tool = shutil.which("readelf")
    if not tool:
        pytest.skip("readelf (binutils) is not installed: cannot read the libraries' ELF")
    return subprocess.run([tool, "-W", *args], capture_output=True, text=True, check=True).stdout


def version_needs(path):
    """{library file: [symbol version names]} of the ELF's .gnu.version_r."""
    needs, current = {}, None
    for line in readelf("-V", str(path)).splitlines():
        if m := re.search(r"Version: \d+\s+File: (\S+)", line):
            current = needs.setdefault(m[1], [])
        elif (m := re.search(r"Name: (\S+)\s+Flags", line)) and current is not None:
            current.append(m[1])
    return needs


def needed(path):
    return re.findall(r"\(NEEDED\)\s+Shared library: \[([^]]+)\]", readelf("-d", str(path)))


def libraries():
    """(id, FMU, member) of every Linux x86_64 library in every packaged FMU."""
    found = []
    for fmu in FMUS:
        for member in zipfile.ZipFile(fmu).namelist():
            if re.fullmatch(r"binaries/(linux64|x86_64-linux)/[^/]+\.so", member):
                found.append(pytest.param((fmu, member), id=f"{fmu.parent.name}/{fmu.stem}:{member}"))
    return found


@pytest.fixture
def library(request, tmp_path):
    fmu, member = request.param
    return pathlib.Path(zipfile.ZipFile(fmu).extract(member, tmp_path))


def parametrize_libraries(test):
    return pytest.mark.parametrize("library", libraries(), indirect=True)(test)


def too_new(version_name):
    """The reason a symbol version is beyond manylinux2014, or None."""
    m = re.fullmatch(r"([A-Z]+)_(\d+(?:\.\d+)*)", version_name)
    if not m or m[1] not in NEWEST:
        return f"{version_name} is not a version manylinux2014 knows"
    version = tuple(int(p) for p in m[2].split("."))
    return f"{version_name} is newer than {m[1]}_{'.'.join(map(str, NEWEST[m[1]]))}" \
        if version > NEWEST[m[1]] else None


def test_the_fmus_carry_linux_libraries():
    assert FMUS, "no FMUs in target/fmu, target/fmu3: run `make fmus` first"
    assert len(libraries()) == len(FMUS), "every FMU carries one Linux x86_64 library"


def test_the_version_check_knows_old_from_new():
    assert too_new("GLIBC_2.17") is None and too_new("GLIBC_2.3.4") is None and too_new("GLIBC_2.2.5") is None
    assert too_new("GLIBC_2.18") and too_new("GLIBC_2.34") and too_new("GLIBCXX_3.4.20")
    assert too_new("GCC_4.8.0") is None and too_new("GCC_7.0.0")
    assert too_new("SOMETHING_1.0")


@parametrize_libraries
def test_no_symbol_version_is_newer_than_glibc_2_17(library):
    note = BUILD_NOTE.read_text().strip() if BUILD_NOTE.exists() else ""
    if note.startswith("native"):
        pytest.skip(f"make fmus built the libraries natively ({note})")
    needs = version_needs(library)
    assert "libc.so.6" in needs, needs  # the section was read
    problems = [f"{lib}: {reason}" for lib, names in needs.items() for name in names if (reason := too_new(name))]
    assert not problems, problems


@parametrize_libraries
def test_only_libraries_a_manylinux2014_system_has_are_needed(library):
    names = needed(library)
    assert "libc.so.6" in names, names
    assert set(names) <= ALLOWED_NEEDED, sorted(set(names) - ALLOWED_NEEDED)


@parametrize_libraries
def test_no_unwinder_or_cxx_runtime_is_exported(library):
    """zig links LLVM's libunwind into each library in place of libgcc_s: it must stay
    private, or it would stand in for the host's own unwinder."""
    defined = [line.split()[-1] for line in readelf("--dyn-syms", str(library)).splitlines()
               if re.match(r"\s*\d+:", line) and " UND " not in line and len(line.split()) >= 8]
    assert any(name.startswith("fmi2Instantiate") or name.startswith("fmi3Instantiate") for name in defined), defined
    leaked = [n for n in defined if n.startswith(("_Unwind_", "__gcc_personality", "__cxa_", "_ZSt", "__gxx"))]
    assert not leaked, leaked


@parametrize_libraries
def test_the_library_loads_with_every_symbol_bound(library):
    lib = ctypes.CDLL(str(library), mode=os.RTLD_NOW | os.RTLD_LOCAL)
    lib.fmi2GetVersion.restype = ctypes.c_char_p
    lib.fmi3GetVersion.restype = ctypes.c_char_p
    assert lib.fmi2GetVersion() == b"2.0"
    assert lib.fmi3GetVersion() == b"3.0"


def test_a_panic_is_caught_at_the_c_boundary_when_built_like_the_fmus():
    """The export layer's own tests (tests/state_machine.rs: a panic in the model becomes
    fmi2Error, Reset recovers; nothing reaches stderr), built by tools/linux.sh exactly as the
    FMU libraries are: the dist profile, zig's linker and libunwind, glibc 2.17."""
    # With the FMU crates selected too, features unify as in `make fmus`, whose compiled
    # dependencies are then reused: only the test itself is built.
    crates = [arg for d in sorted((ROOT / "exports").glob("*-fmu")) for arg in ("-p", d.name)]
    done = subprocess.run([ROOT / "tools" / "linux.sh", "test", "-p", "fmu", *crates, "--test", "state_machine"],
                          cwd=ROOT, capture_output=True, text=True, timeout=3600)
    if done.returncode == 77:
        pytest.skip(done.stderr.strip().splitlines()[-1])
    assert done.returncode == 0, done.stdout + done.stderr
    for test in ("a_panic_in_the_model_becomes_fmi2error_and_reset_recovers",
                 "a_panic_prints_nothing_on_stderr_in_an_fmu_library",
                 "the_description_functions_never_unwind"):
        assert f"test {test} ... ok" in done.stdout, done.stdout
    assert re.search(r"test result: ok\. \d+ passed; 0 failed", done.stdout), done.stdout
    binary = re.search(r"Running tests/state_machine\.rs \(([^)]+)\)", done.stderr)
    assert binary, done.stderr
    needs = version_needs(ROOT / binary[1])
    assert not [n for names in needs.values() for n in names if too_new(n)], needs
    assert "libgcc_s.so.1" not in needed(ROOT / binary[1])


def test_without_zig_the_script_says_why_in_one_line():
    done = subprocess.run([ROOT / "tools" / "linux.sh", "test", "-p", "fmu"], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, env={**os.environ, "QUADFMU_OLD_GLIBC": "0"})
    assert done.returncode == 77, done.stderr
    assert done.stderr.strip() == ("quadfmu: the Linux FMU libraries are not built against glibc 2.17: "
                                   f"QUADFMU_OLD_GLIBC=0; they need this machine's {os.confstr('CS_GNU_LIBC_VERSION')}")


@pytest.mark.parametrize("args", [[], ["quadrotor-fmu"], ["-p"], ["--release", "-p", "fmu"]])
def test_the_script_refuses_what_it_does_not_know(args):
    done = subprocess.run([ROOT / "tools" / "linux.sh", *args], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.startswith("usage: tools/linux.sh"), done.stderr
