"""Systems of several vehicles from `quadfmu-package ssp --vehicles N`: a formation of 9
on offset circles, each vehicle's trajectory, controller and plant wired within the
vehicle, runs in fmpy.ssp, libcosim and the native master, and every vehicle flies its
own circle as the single seed vehicle does."""

import pathlib
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from master_helpers import PACKAGE, read_csv, run

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from evaluation import masters  # noqa: E402

FMUS = ROOT / "target" / "fmu"
SPACING = 3.0


@pytest.fixture(scope="module")
def formation(tmp_path_factory):
    out = tmp_path_factory.mktemp("formation") / "Formation9.ssp"
    done = subprocess.run([str(PACKAGE), "ssp", str(out), "--name", "Formation9", "--vehicles", "9",
                           "--spacing", str(SPACING), f"trajectory={FMUS / 'Trajectory.fmu'}",
                           f"controller={FMUS / 'CascadedPid.fmu'}", f"plant={FMUS / 'Quadrotor.fmu'}"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "(27 components, 234 connections)" in done.stdout
    return out


def place(k):
    i, j = (k - 1) % 3, (k - 1) // 3
    return (i - 1) * SPACING, (1 - j) * SPACING


def test_each_vehicle_is_wired_within_itself_and_the_fmus_are_stored_once(formation):
    ssd = zipfile.ZipFile(formation).read("SystemStructure.ssd").decode()
    assert ssd.count('<ssd:Component name="plant_') == 9
    assert 'startElement="plant_4" startConnector="x" endElement="controller_4" endConnector="x"' in ssd
    assert 'startElement="plant_4" startConnector="x" endElement="controller_5"' not in ssd
    names = zipfile.ZipFile(formation).namelist()
    assert names.count("resources/Quadrotor.fmu") == 1
    # Each vehicle at its place: the plant's start and the circle's centre.
    x, y = place(7)
    assert f'<ssv:Parameter name="x0"><ssv:Real value="{x!r}" unit="m"/></ssv:Parameter>' in ssd
    assert f'<ssv:Parameter name="center_y"><ssv:Real value="{y!r}" unit="m"/></ssv:Parameter>' in ssd


def flights(r):
    t = r["time"]
    w = (t >= 3.0 - 1e-9) & (t <= 10.0 + 1e-9)
    out = []
    for k in range(1, 10):
        e = [r[f"plant_{k}.{a}"][w] - r[f"trajectory_{k}.{a}_ref"][w] for a in "xyz"]
        rms = [float(np.sqrt(np.mean(x**2))) for x in e]
        centre = (float(np.mean(r[f"plant_{k}.x"][w])), float(np.mean(r[f"plant_{k}.y"][w])))
        out.append((rms, centre))
    return out


@pytest.mark.parametrize("master", ["native", "fmpy_ssp", "libcosim"])
def test_nine_vehicles_fly_their_own_circles_in_three_masters(quadfmu_bin, formation, master, tmp_path):
    if master == "native":
        out = tmp_path / "f.csv"
        done = run(quadfmu_bin, "run", formation, "--strict", "--quiet", "--out", out)
        assert done.returncode == 0 and "warning" not in done.stderr, done.stderr
        r = read_csv(out)
    else:
        r = masters.RUNNERS[master](str(formation))
    for k, (rms, centre) in enumerate(flights(r), start=1):
        # The seed scenario's bounds, vehicle by vehicle, around its own centre.
        assert rms[0] < 0.04 and rms[1] < 0.04 and rms[2] < 0.03, (k, rms)
        x, y = place(k)
        assert abs(centre[0] - x) < 0.2 and abs(centre[1] - y) < 0.2, (k, centre)
