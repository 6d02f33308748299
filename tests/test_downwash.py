"""The Downwash FMU through fmpy against an independent numpy re-implementation of
gym-pybullet-drones' `BaseAviary._downwash` (gym_pybullet_drones/envs/BaseAviary.py, the
coefficients of gym_pybullet_drones/assets/cf2x.urdf): the force on every vehicle of
random stacks, and the wind that carries it, which the Quadrotor's hover law
(4 ω_h k_z w + c_Dz w|w|, docs/downwash.md) turns back into that force; and two vehicles
held one above the other by CascadedPid in a system `quadfmu-package ssp --shared downwash`
wires, where the lower one's rotors carry the downwash."""

import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from conftest import FMU_DIR, packaged
from fmi_helpers import Fmu, expect_error, in_initialization, initialized
from master_helpers import PACKAGE, run

from evaluation import masters

# cf2x.urdf's <properties> and _downwash's cutoff.
PROP_RADIUS, DW_COEFF_1, DW_COEFF_2, DW_COEFF_3 = 2.31348e-2, 2267.18, 0.16, -0.11
# The Downwash's conversion defaults: Table 1 and the Makefile's AERO.
M, KB, G, K_Z, C_DZ = 1.2, 1.5e-5, 9.81, 5.9e-4, 0.018


def source_downwash(pos):
    """The z force on each drone of `pos` (n x 3), as `_downwash` applies them."""
    force = np.zeros(len(pos))
    for nth in range(len(pos)):
        for i in range(len(pos)):
            delta_z = pos[i, 2] - pos[nth, 2]
            delta_xy = np.linalg.norm(np.array(pos[i, 0:2]) - np.array(pos[nth, 0:2]))
            if delta_z > 0 and delta_xy < 10:
                alpha = DW_COEFF_1 * (PROP_RADIUS / (4 * delta_z)) ** 2
                beta = DW_COEFF_2 * delta_z + DW_COEFF_3
                force[nth] += -alpha * np.exp(-0.5 * (delta_xy / beta) ** 2)
    return force


def hover_force(w):
    """The Quadrotor's vertical aerodynamic force hovering level in a vertical wind w."""
    omega = math.sqrt(M * G / (4 * KB))
    return 4 * omega * K_Z * w + C_DZ * w * abs(w)


@pytest.fixture(scope="module")
def fmu():
    f = Fmu(packaged("Downwash"))
    yield f
    f.close()


def outputs(fmu, s, names):
    return np.array(s.getReal([fmu.vr[n] for n in names]))


def test_downwash_validates_in_fmpy():
    assert validate_fmu(str(packaged("Downwash"))) == []


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_force_is_gym_pybullet_drones_and_the_wind_carries_it(fmu, seed):
    rng = np.random.default_rng(seed)
    n = 8
    # A loose column: most vehicles within a few wake widths of some above them.
    pos = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n), rng.uniform(0.5, 4.0, n)])
    start = {"vehicles": n}
    start.update({f"{a}_{k + 1}": pos[k, i] for k in range(n) for i, a in enumerate("xyz")})
    s, _ = initialized(fmu, start)
    slots = sum(1 for name in fmu.vr if name.startswith("downwash_force_"))
    assert slots == 16
    force = outputs(fmu, s, [f"downwash_force_{k}" for k in range(1, slots + 1)])
    wind = outputs(fmu, s, [f"wind_{a}_{k}" for k in range(1, slots + 1) for a in "xyz"]).reshape(slots, 3)
    expected = source_downwash(pos)
    assert np.any(expected < -1e-3), "the draw has some downwash to compare"
    np.testing.assert_allclose(force[:n], expected, rtol=1e-12, atol=1e-15)
    assert np.all(force[n:] == 0) and np.all(wind[n:] == 0)
    assert np.all(wind[:, :2] == 0)
    back = np.array([hover_force(w) for w in wind[:n, 2]])
    np.testing.assert_allclose(back, expected, rtol=1e-12, atol=1e-15)

    # Direct feed-through: moving the top vehicle directly above the lowest moves its
    # force at once, without a step.
    s.doStep(0.0, 1e-3)
    top, low = int(np.argmax(pos[:, 2])), int(np.argmin(pos[:, 2]))
    pos[top, :2] = pos[low, :2]
    s.setReal([fmu.vr[f"x_{top + 1}"], fmu.vr[f"y_{top + 1}"]], list(pos[top, :2]))
    force = outputs(fmu, s, [f"downwash_force_{k}" for k in range(1, n + 1)])
    np.testing.assert_allclose(force, source_downwash(pos), rtol=1e-12, atol=1e-15)
    s.terminate()
    s.freeInstance()


def test_off_there_is_no_wind(fmu):
    start = {"vehicles": 2, "enabled": False, "z_1": 1.0, "z_2": 2.0}
    s, _ = initialized(fmu, start)
    names = [f"{v}_{k}" for k in (1, 2) for v in ("downwash_force", "wind_z")]
    assert np.all(outputs(fmu, s, names) == 0)
    s.terminate()
    s.freeInstance()


def test_bad_parameters_are_refused_with_a_message(fmu):
    # A refusal leaves the instance in the Error state: one instance per case.
    for values, words in [({"vehicles": 17}, "1 to 16"),
                          ({"rotor_drag_axial": 0.0, "drag_z": 0.0}, "feels no vertical wind")]:
        s, log = in_initialization(fmu)
        expect_error(lambda: fmu.set(s, values), log, words)
        s.freeInstance()


def test_a_stack_of_two_held_by_their_controllers_carries_the_downwash(tmp_path):
    """Vehicle 2 hovers 1 m above vehicle 1, 2 cm aside: the packager wires each plant's
    position into the Downwash and the Downwash's wind_*_k into plant k's wind. Holding
    station against the model's force F, the lower vehicle's rotors turn faster than the
    upper one's by F / (8 kb ω_h) (thrust kb ω², four rotors); without the downwash, not."""
    for name in ("Trajectory", "CascadedPid", "Quadrotor", "Downwash"):
        packaged(name)
    ssp = tmp_path / "Stack2.ssp"
    aero = {"rotor_drag": 3e-4, "rotor_drag_axial": 5.9e-4, "drag_x": 0.009, "drag_y": 0.009, "drag_z": 0.018}
    sets = [f"plant.{k}={v}" for k, v in aero.items()]
    sets += ["trajectory.shape=hover", "trajectory.altitude=1", "plant.z0=1"]
    done = run(PACKAGE, "ssp", ssp, "--name", "Stack2", "--vehicles", 2, "--spacing", 0.02, "--stop", 4,
               f"trajectory={FMU_DIR / 'Trajectory.fmu'}", f"controller={FMU_DIR / 'CascadedPid.fmu'}",
               f"plant={FMU_DIR / 'Quadrotor.fmu'}", f"downwash={FMU_DIR / 'Downwash.fmu'}",
               "--shared", "downwash", *[a for s in sets for a in ("--set", s)])
    assert done.returncode == 0, done.stderr
    # The formation sets every vehicle alike; vehicle 2 is put 1 m higher here.
    above = {"trajectory_2.altitude": 2.0, "plant_2.z0": 2.0}
    hover = math.sqrt(M * G / (4 * KB))
    for enabled in (True, False):
        r = masters.fmpy_ssp(str(ssp), {**above, "downwash.enabled": enabled}, stop=4.0)
        late = r["time"] > 2.5
        speed = {k: np.mean([r[f"plant_{k}.omega[{i}]"][late] for i in range(1, 5)]) for k in (1, 2)}
        force = r["downwash.downwash_force_1"][late].mean()
        if enabled:
            dxy = np.hypot(r["plant_1.x"] - r["plant_2.x"], r["plant_1.y"] - r["plant_2.y"])[late].mean()
            assert force == pytest.approx(source_downwash(np.array([[0, 0, 1.0], [dxy, 0, 2.0]]))[0], rel=0.01)
            assert force < -0.06
            assert speed[1] - speed[2] == pytest.approx(-force / (8 * KB * hover), rel=0.02)
        else:
            assert force == 0 and abs(speed[1] - speed[2]) < 1e-3
        assert np.all(r["downwash.downwash_force_2"] == 0)
