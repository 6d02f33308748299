"""Shared fixtures: the packaged FMUs (built by `make fmus` before pytest runs)."""

import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "target" / "fmu"
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))


def packaged(name):
    path = FMU_DIR / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `make fmus` (or `make test`) first")
    return path


@pytest.fixture(scope="session")
def quadrotor_fmu():
    return packaged("Quadrotor")
