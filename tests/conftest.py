"""Shared fixtures: the packaged FMUs (built by `make fmus` before pytest runs)."""

import pathlib
import sys
import tomllib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "target" / "fmu"
# The models quadfmu ships, from the registry every list is derived from.
MODELS = tomllib.loads((ROOT / "models.toml").read_text())["model"]
# The drop-in controllers, in the registry's (and every table's) order.
DROP_IN = [m["name"] for m in MODELS if "drop-in-controller" in m.get("implements", [])]
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT))


def packaged(name, suffix=".fmu"):
    path = FMU_DIR / f"{name}{suffix}"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `make fmus` (or `make test`) first")
    return path


@pytest.fixture(scope="session")
def quadrotor_fmu():
    return packaged("Quadrotor")


@pytest.fixture(scope="session")
def controller_fmu():
    return packaged("CascadedPid")


@pytest.fixture(scope="session")
def trajectory_fmu():
    return packaged("Trajectory")


@pytest.fixture(scope="session")
def circle_tracking_ssp():
    return packaged("CircleTracking", ".ssp")


@pytest.fixture(scope="session")
def quadfmu_bin():
    path = ROOT / "target" / "release" / "quadfmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `make master` (or `make test`) first")
    return path


@pytest.fixture(autouse=True)
def working_directory_stays():
    """No test may leave the process in another working directory: libraries that change
    it while loading an FMU (fmpy does, and back) race on threads, and a directory deleted
    later breaks every test after."""
    import os

    before = os.getcwd()
    yield
    try:
        now = os.getcwd()
    except FileNotFoundError:
        os.chdir(before)
        pytest.fail("the working directory was changed to one that has since been deleted")
    if now != before:
        os.chdir(before)
        pytest.fail(f"the working directory was changed to {now}")


_WITH_STACK = {}


def with_its_stack(fmu):
    """`fmu`, or for FlightStack — a bridge that needs a flight stack to talk to — the copy
    of it inside the sibling BetaflightCircle.ssp, whose start values start the Betaflight
    SITL `make betaflight` built (absolute paths, a free port base): what "run it with
    its default values" means for a bridge. Extracted once per process, as FlightStack.fmu."""
    import tempfile
    import zipfile

    fmu = pathlib.Path(fmu)
    if fmu.stem != "FlightStack":
        return fmu
    if fmu not in _WITH_STACK:
        ssp = fmu.parent / "BetaflightCircle.ssp"
        if not ssp.exists():
            pytest.fail(f"{ssp} is missing: run `make fmus` (or `make test`) first")
        where = pathlib.Path(tempfile.mkdtemp(prefix="quadfmu-flightstack-")) / fmu.parent.name
        where.mkdir()
        out = where / "FlightStack.fmu"
        out.write_bytes(zipfile.ZipFile(ssp).read("resources/FlightStack_flightstack.fmu"))
        _WITH_STACK[fmu] = out
    return _WITH_STACK[fmu]


def sitl_port_offset():
    """A port offset whose Betaflight SITL ports are all free now: tools/betaflight/
    configure.py's own choice, which the tests share."""
    import importlib.util

    path = ROOT / "tools" / "betaflight" / "configure.py"
    spec = importlib.util.spec_from_file_location("betaflight_configure", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.free_offset()
