"""The Wind FMU in fmpy: the Welch spectrum of a long run of each turbulence component
matches the Dryden PSD (MIL-F-8785C / MIL-HDBK-1797) within ±20 % over three bands; the
same seed gives the same wind."""

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import packaged

FT = 0.3048
W20, ALTITUDE, AIRSPEED = 15.4, 30.0, 10.0  # moderate turbulence at 30 m, V = 10 m/s
STEP, LENGTH, SEGMENT = 0.2, 40000.0, 2000


def dryden():
    h = min(max(ALTITUDE / FT, 10.0), 1000.0)
    k = 0.177 + 0.000823 * h
    sigma_w = 0.1 * W20
    sigma = [sigma_w / k**0.4, sigma_w / k**0.4, sigma_w]
    length = [h / k**1.2 * FT, h / k**1.2 * FT, h * FT]
    return sigma, length


def psd(i, omega, sigma, length):
    """One-sided Dryden PSD per rad/s (integrates to sigma^2 over 0..inf)."""
    x = length * omega / AIRSPEED
    if i == 0:
        return sigma**2 * 2 * length / (np.pi * AIRSPEED) / (1 + x**2)
    return sigma**2 * length / (np.pi * AIRSPEED) * (1 + 3 * x**2) / (1 + x**2) ** 2


def welch(x, dt, n):
    """One-sided PSD per rad/s: Hann-windowed segments of n samples, half overlapping."""
    window = np.hanning(n)
    scale = dt / (window**2).sum()
    starts = range(0, len(x) - n + 1, n // 2)
    spectra = [np.abs(np.fft.rfft((x[s:s + n] - x[s:s + n].mean()) * window)) ** 2 * scale for s in starts]
    per_hz = 2 * np.mean(spectra, axis=0)
    omega = 2 * np.pi * np.fft.rfftfreq(n, dt)
    return omega[1:], per_hz[1:] / (2 * np.pi)


@pytest.fixture(scope="module")
def run():
    wind = packaged("Wind")
    start = {"w20": W20, "turbulence_airspeed": AIRSPEED, "z": ALTITUDE, "seed": 7}
    return simulate_fmu(str(wind), stop_time=LENGTH, step_size=STEP, output_interval=STEP, start_values=start)


def test_wind_validates_in_fmpy():
    assert validate_fmu(str(packaged("Wind"))) == []


@pytest.mark.parametrize("i, name", [(0, "wind_x"), (1, "wind_y"), (2, "wind_z")])
def test_welch_spectrum_matches_the_dryden_psd(run, i, name):
    """Band-averaged ratio of the measured to the Dryden PSD within ±20 % from 0.02 rad/s
    to 1.5 rad/s (below: too few segments; above: the sampling at 5 Hz folds power back)."""
    sigma, length = dryden()
    omega, measured = welch(np.asarray(run[name]), STEP, SEGMENT)
    theory = psd(i, omega, sigma[i], length[i])
    for low, high in [(0.02, 0.1), (0.1, 0.5), (0.5, 1.5)]:
        band = (omega >= low) & (omega < high)
        ratio = measured[band].mean() / theory[band].mean()
        assert 0.8 < ratio < 1.2, (name, low, high, ratio)


def test_same_seed_same_wind():
    wind = packaged("Wind")
    start = {"w20": W20, "z": 5.0, "seed": 3}
    a = simulate_fmu(str(wind), stop_time=5.0, step_size=0.01, start_values=start)
    b = simulate_fmu(str(wind), stop_time=5.0, step_size=0.01, start_values=start)
    c = simulate_fmu(str(wind), stop_time=5.0, step_size=0.01, start_values={**start, "seed": 4})
    assert np.array_equal(a["wind_x"], b["wind_x"]) and not np.array_equal(a["wind_x"], c["wind_x"])


STILL = "plant is fed a wind but its aerodynamic coefficients (drag_x, drag_y, drag_z, rotor_drag, " \
        "rotor_drag_axial, flapping, translational_lift) are all 0, so the wind does nothing"


def test_a_wind_on_a_plant_without_aerodynamics_is_a_warning(quadfmu_bin, tmp_path):
    """The Wind wired to a plant whose coefficients are all 0 (their defaults) does
    nothing, as docs/wind.md says and users miss: the packager and the master say so."""
    from master_helpers import PACKAGE, run as run_binary

    parts = [f"{n}={packaged(f)}" for n, f in
             [("trajectory", "Trajectory"), ("controller", "CascadedPid"), ("plant", "Quadrotor"), ("wind", "Wind")]]
    ssp = tmp_path / "Still.ssp"
    done = run_binary(PACKAGE, "ssp", ssp, *parts)
    assert done.returncode == 0, done.stderr
    assert f"quadfmu-package: warning: {STILL}; set them, e.g. --set plant.drag_x=0.009" in done.stderr, done.stderr
    done = run_binary(PACKAGE, "ssp", tmp_path / "Air.ssp", *parts, "--set", "plant.rotor_drag=3e-4")
    assert done.returncode == 0 and "warning" not in done.stderr, done.stderr

    out = tmp_path / "r.csv"
    done = run_binary(quadfmu_bin, "run", ssp, "--stop", "0.1", "--out", out)
    assert done.returncode == 0, done.stderr
    assert f"quadfmu: warning: {STILL}" in done.stderr, done.stderr
    assert len([line for line in done.stderr.splitlines() if "fed a wind" in line]) == 1
    done = run_binary(quadfmu_bin, "run", ssp, "--stop", "0.1", "--out", out, "--set", "plant.drag_x=0.009")
    assert done.returncode == 0 and "fed a wind" not in done.stderr, done.stderr
    done = run_binary(quadfmu_bin, "run", ssp, "--stop", "0.1", "--out", out, "--strict")
    assert done.returncode == 1, done.stderr
    # The systems quadfmu ships with a wind have their aerodynamics on.
    done = run_binary(quadfmu_bin, "run", packaged("CircleTrackingWind", ".ssp"), "--stop", "0.1", "--out", out)
    assert done.returncode == 0 and "fed a wind" not in done.stderr, done.stderr
