"""The Quadrotor's aerodynamics against RotorPy's multirotor model, its formulas written
out here in numpy after RotorPy (S. Folk et al. 2023, rotorpy/vehicles/multirotor.py,
`compute_body_wrench`: parasitic drag D = -|v_a| diag(c_D) v_a, rotor drag
H_i = -omega_i diag(k_d, k_d, k_z) v_i, flapping M_i = -k_flap omega_i (v_i x e3),
translational lift T_i += k_h (v_i,x^2 + v_i,y^2) at the hub airspeeds
v_i = v_a + Omega x r_i), plus the Cheeseman-Bennett ground effect, on random states: the
FMU's acceleration outputs, and its angular acceleration over a short step. The
transcription itself is checked against RotorPy's own code (the `rotorpy` package) on the
same states. Everything is off by default: the seed figures do not move."""

import numpy as np
import pytest

from fmi_helpers import Fmu, initialized

M, JX, JY, JZ, KB, KD, L, G = 1.2, 0.023, 0.023, 0.046, 1.5e-5, 2.5e-7, 0.25, 9.81
HUBS = np.array([[-L, -L, 0.0], [L, L, 0.0], [-L, L, 0.0], [L, -L, 0.0]])
SPIN = np.array([1.0, 1.0, -1.0, -1.0])


def rotation(phi, theta, psi):
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.array([[ct * cp, st * cp * sf - sp * cf, st * cp * cf + sp * sf],
                     [ct * sp, st * sp * sf + cp * cf, st * sp * cf - cp * sf],
                     [-st, ct * sf, ct * cf]])


def rotorpy_wrench(R, v, wind, w, z, omega, c):
    """RotorPy's body wrench (thrust, rotor drag, parasitic drag, flapping, rotor torques)
    and the ground-effect factor on each rotor's thrust."""
    v_a = R.T @ (v - wind)
    local = v_a[None, :] + np.cross(w[None, :], HUBS)
    thrust = np.zeros((4, 3))
    thrust[:, 2] = KB * omega**2
    if c["rotor_radius"] > 0:
        height = z + (HUBS @ R.T)[:, 2]
        k = c["rotor_radius"] / (4 * np.maximum(height, c["rotor_radius"] / 2))
        thrust[:, 2] /= 1 - k**2
    thrust[:, 2] += c["translational_lift"] * (local[:, 0] ** 2 + local[:, 1] ** 2)
    drag = np.diag([c["rotor_drag"], c["rotor_drag"], c["rotor_drag_axial"]])
    H = -omega[:, None] * (local @ drag.T)
    D = -np.linalg.norm(v_a) * np.array([c["drag_x"], c["drag_y"], c["drag_z"]]) * v_a
    flap = -c["flapping"] * omega[:, None] * np.cross(local, [0.0, 0.0, 1.0])
    force = (thrust + H).sum(axis=0) + D
    moment = np.cross(HUBS, thrust + H).sum(axis=0) + flap.sum(axis=0)
    # Rotor drag torques (the seed's u4 sign: rotors 3, 4 clockwise give +z).
    moment[2] += -(SPIN * KD * omega**2).sum()
    return force, moment


@pytest.fixture(scope="module")
def plant(quadrotor_fmu):
    f = Fmu(quadrotor_fmu)
    yield f
    f.close()


@pytest.mark.parametrize("seed", range(6))
def test_acceleration_and_angular_acceleration_match_rotorpy(plant, seed):
    rng = np.random.default_rng(seed)
    phi, theta, psi = rng.uniform(-0.4, 0.4, 3)
    # Through the wind inputs: every term acts on the airspeed v - wind.
    v, wind, w = rng.uniform(-5, 5, 3), rng.uniform(-6, 6, 3), rng.uniform(-1, 1, 3)
    z = rng.uniform(0.05, 0.6) if seed % 2 else 20.0
    omega = rng.uniform(350, 520, 4)
    c = {"drag_x": rng.uniform(0, 0.2), "drag_y": rng.uniform(0, 0.2), "drag_z": rng.uniform(0, 0.3),
         "rotor_drag": rng.uniform(0, 2e-3), "rotor_drag_axial": rng.uniform(0, 1e-3),
         "flapping": rng.uniform(0, 3e-4), "rotor_radius": 0.12 if seed % 2 else 0.0,
         "translational_lift": rng.uniform(0, 1e-2)}
    start = {"dynamics": 2, "ground_contact": False, "x0": 0.0, "y0": 0.0, "z0": z,
             "phi0": phi, "theta0": theta, "psi0": psi, "vx0": v[0], "vy0": v[1], "vz0": v[2],
             "p0": w[0], "q0": w[1], "r0": w[2],
             **{f"omega_cmd[{i + 1}]": omega[i] for i in range(4)}, **c,
             "wind_x": wind[0], "wind_y": wind[1], "wind_z": wind[2]}
    s, _ = initialized(plant, start)
    vr = lambda names: [plant.vr[n] for n in names]
    a = np.array(s.getReal(vr(["ax", "ay", "az"])))
    R = rotation(phi, theta, psi)
    force, moment = rotorpy_wrench(R, v, wind, w, z, omega, c)
    expected = R @ force / M - np.array([0, 0, G])
    assert np.allclose(a, expected, rtol=1e-10, atol=1e-10), (a, expected)
    specific = np.array(s.getReal(vr(["specific_force_x", "specific_force_y", "specific_force_z"])))
    assert np.allclose(specific, force / M, rtol=1e-10, atol=1e-10)
    # Angular acceleration: J·Ω̇ = M − Ω × JΩ, over one short step.
    h = 1e-6
    s.doStep(0.0, h)
    w1 = np.array(s.getReal(vr(["p", "q", "r"])))
    J = np.diag([JX, JY, JZ])
    w_dot = np.linalg.solve(J, moment - np.cross(w, J @ w))
    assert np.allclose((w1 - w) / h, w_dot, rtol=1e-4, atol=1e-3), ((w1 - w) / h, w_dot)
    s.terminate()
    s.freeInstance()


@pytest.mark.parametrize("seed", range(4))
def test_the_transcription_is_rotorpys_own_body_wrench(seed):
    """RotorPy's Multirotor.compute_body_wrench with this vehicle's geometry and random
    coefficients, airspeeds, rates and rotor speeds gives the force and moment written out
    above (RotorPy has no ground effect: compared out of it)."""
    from rotorpy.vehicles.hummingbird_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    rng = np.random.default_rng(100 + seed)
    c = {"drag_x": rng.uniform(0, 0.2), "drag_y": rng.uniform(0, 0.2), "drag_z": rng.uniform(0, 0.3),
         "rotor_drag": rng.uniform(0, 2e-3), "rotor_drag_axial": rng.uniform(0, 1e-3),
         "flapping": rng.uniform(0, 3e-4), "rotor_radius": 0.0, "translational_lift": rng.uniform(0, 1e-2)}
    params = {**quad_params, "mass": M, "Ixx": JX, "Iyy": JY, "Izz": JZ, "k_eta": KB, "k_m": KD,
              "rotor_pos": {f"r{i + 1}": HUBS[i] for i in range(4)},
              # RotorPy's moment about z is k_m·Σ dir_i·ω_i²; the seed's u4 has rotors 3, 4 +.
              "rotor_directions": -SPIN,
              "c_Dx": c["drag_x"], "c_Dy": c["drag_y"], "c_Dz": c["drag_z"],
              "k_d": c["rotor_drag"], "k_z": c["rotor_drag_axial"], "k_h": c["translational_lift"],
              "k_flap": c["flapping"]}
    vehicle = Multirotor(params, aero=True)
    R = rotation(*rng.uniform(-0.4, 0.4, 3))
    v, wind, w = rng.uniform(-5, 5, 3), rng.uniform(-6, 6, 3), rng.uniform(-1, 1, 3)
    omega = rng.uniform(350, 520, 4)
    force, moment = vehicle.compute_body_wrench(w, omega, R.T @ (v - wind))
    ours = rotorpy_wrench(R, v, wind, w, 20.0, omega, c)
    assert np.allclose(force, ours[0], rtol=1e-12, atol=1e-12), (force, ours[0])
    assert np.allclose(moment, ours[1], rtol=1e-12, atol=1e-12), (moment, ours[1])


def test_the_wind_input_acts_at_once_and_a_vehicle_moving_with_it_feels_none(plant):
    """Body drag only, hovering still: a 5 m/s wind along x pushes with c|v_a|v_a at once
    (a feed-through: set between steps, read back without a step); flying at the wind's
    velocity there is no drag."""
    hover = (M * G / (4 * KB)) ** 0.5
    start = {"z0": 1.0, "drag_x": 0.1, "drag_y": 0.1, "drag_z": 0.1,
             **{f"omega_cmd[{i}]": hover for i in range(1, 5)}}
    s, _ = initialized(plant, start)
    vr = lambda names: [plant.vr[n] for n in names]
    assert s.getReal(vr(["ax"])) == [0.0]
    s.setReal(vr(["wind_x"]), [5.0])
    assert s.getReal(vr(["ax"]))[0] == pytest.approx(0.1 * 5.0 * 5.0 / M, rel=1e-12)
    s.doStep(0.0, 1e-3)
    vx = s.getReal(vr(["vx"]))[0]
    assert vx == pytest.approx(0.1 * 25.0 / M * 1e-3, rel=1e-3)
    s.terminate()
    s.freeInstance()
    s, _ = initialized(plant, {**start, "vx0": 5.0, "wind_x": 5.0})
    for k in range(50):
        s.doStep(k * 1e-3, 1e-3)
    assert s.getReal(vr(["vx", "ax"])) == [5.0, 0.0]
    s.terminate()
    s.freeInstance()


def test_off_by_default_a_moving_vehicle_feels_no_air(plant):
    """Coasting level at 3 m/s with hover thrust: without coefficients nothing slows it."""
    hover = (M * G / (4 * KB)) ** 0.5
    start = {"z0": 1.0, "vx0": 3.0, **{f"omega_cmd[{i}]": hover for i in range(1, 5)}}
    s, _ = initialized(plant, start)
    for k in range(100):
        s.doStep(k * 1e-3, 1e-3)
    vx, vz, az = s.getReal([plant.vr[n] for n in ("vx", "vz", "az")])
    assert (vx, vz, az) == (3.0, 0.0, 0.0)
    s.terminate()
    s.freeInstance()
