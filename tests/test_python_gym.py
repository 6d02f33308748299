"""The Gymnasium environments of the Python package (quadfmu.gym): Gymnasium's own
checker, the physics through the FMU against closed forms, seeding, the vector
environment against single ones, and a short training run that must improve."""

import sys

import numpy as np
import pytest

from conftest import ROOT

pytest.importorskip("quadfmu", reason="the package is installed by `make python`")
gymnasium = pytest.importorskip("gymnasium")
import quadfmu  # noqa: E402
import quadfmu.gym as qg  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

G = 9.81
QUIET = {"position": 0.0, "velocity": 0.0, "attitude": 0.0, "rates": 0.0}


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"action": "rotors"},
        {"task": "circle"},
        {"task": "waypoints", "waypoints": [[0.5, 0, 1], [0.5, 0.5, 1]]},
        {"wind": True, "sensors": True, "ekf": True},
        {"randomize": "default", "wind": True},
    ],
    ids=["hover", "rotors", "circle", "waypoints", "wind-sensors-ekf", "randomized"],
)
def test_gymnasiums_checker_passes(kwargs):
    env = qg.QuadrotorEnv(**kwargs)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (18,) and obs.dtype == np.float32
    # The attitude is a rotation matrix: orthonormal, right-handed.
    r = obs[6:15].reshape(3, 3).astype(np.float64)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-6)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-6)


def state_after(env, action, steps):
    env.reset(seed=0)
    for _ in range(steps):
        env.step(action)
    return env.state()


def test_without_thrust_the_vehicle_falls_as_a_body_in_vacuum():
    env = qg.QuadrotorEnv(action="rotors", substeps=1, target=(0, 0, 5), start_noise=QUIET)
    s = state_after(env, np.full(4, -1.0), 300)
    t = s[13]
    assert t == pytest.approx(0.3, abs=1e-12)
    # RK4 is exact for a constant acceleration.
    assert s[2] == pytest.approx(5 - 0.5 * G * t * t, abs=1e-9)
    assert s[5] == pytest.approx(-G * t, abs=1e-9)
    np.testing.assert_allclose(s[[0, 1, 3, 4]], 0, atol=1e-12)


def test_the_hover_action_holds_the_nominal_vehicle_and_a_heavier_one_sinks():
    kw = dict(action="rotors", substeps=10, start_noise=QUIET)
    env = qg.QuadrotorEnv(**kw)
    # The exact hover action (env.hover_action is it in the action space's float32).
    held = state_after(env, np.array(env._core.hover_action), 200)
    np.testing.assert_allclose(held[:6], [0, 0, 1, 0, 0, 0], atol=1e-9)
    # The draw reaches the plant: 1.5 kg on 1.2 kg's hover thrust accelerates down at g/5.
    heavy = qg.QuadrotorEnv(randomize={"plant.m": ("uniform", 1.5, 1.5 + 1e-12)}, **kw)
    s = state_after(heavy, np.array(heavy._core.hover_action), 50)
    t = s[13]
    assert s[2] == pytest.approx(1 - 0.5 * (G * 0.3 / 1.5) * t * t, abs=1e-6)


def test_the_rate_loop_is_the_first_order_response_it_is_documented_as():
    h, k, max_rate = 1e-3, 20.0, 6.0
    env = qg.QuadrotorEnv(substeps=1, start_noise=QUIET, rate_gain=(k, k, 10), max_rates=(max_rate, 6, 3))
    s = state_after(env, np.array([0.0, 0.5, 0.0, 0.0]), 100)
    wanted = 0.5 * max_rate
    # τ = J k (ω* − ω) held over each 1 ms step: ω_n = ω* (1 − (1 − k h)^n).
    assert s[10] == pytest.approx(wanted * (1 - (1 - k * h) ** 100), rel=1e-9)
    np.testing.assert_allclose(s[11:13], 0, atol=1e-9)


def test_seeds_reproduce_episodes_and_different_seeds_differ():
    def episode(seed):
        env = qg.QuadrotorEnv(randomize="default", wind=True, sensors=True, ekf=True)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        seen = [obs]
        for _ in range(30):
            obs, *_ = env.step(rng.uniform(-0.2, 0.2, 4))
            seen.append(obs)
        return np.array(seen)

    np.testing.assert_array_equal(episode(7), episode(7))
    assert not np.array_equal(episode(7), episode(8))


def test_the_ekf_observes_an_estimate_close_to_the_truth():
    env = qg.QuadrotorEnv(sensors=True, ekf=True, substeps=10, start_noise=QUIET)
    env.reset(seed=1)
    for _ in range(100):
        obs, *_ = env.step(env.hover_action)
    s = env.state()
    # The observation's position error is the estimate's: near the true one, not equal.
    true_error = s[:3] - np.array([0, 0, 1])
    assert np.linalg.norm(obs[:3] - true_error) < 0.3
    assert not np.allclose(obs[:3], true_error, atol=1e-6)


def test_the_vector_env_steps_as_the_single_envs_do_on_any_number_of_threads():
    n, kw = 5, dict(randomize="default", task="circle")
    rng = np.random.default_rng(1)
    actions = rng.uniform(-0.3, 0.3, (40, n, 4))
    singles = [qg.QuadrotorEnv(**kw) for _ in range(n)]
    first = np.array([e.reset(seed=10 + i)[0] for i, e in enumerate(singles)])
    single_obs = [np.array([e.step(a[i])[0] for i, e in enumerate(singles)]) for a in actions]
    for threads in (1, 2):
        v = qg.make_vector(n, threads=threads, **kw)
        obs, _ = v.reset(seed=10)
        np.testing.assert_array_equal(obs, first)
        for a, expected in zip(actions, single_obs):
            obs, *_ = v.step(a)
            np.testing.assert_array_equal(obs, expected)


def test_an_ended_environment_is_reset_by_the_next_step():
    v = qg.make_vector(2, action="rotors", substeps=10, start_noise=QUIET)
    v.reset(seed=0)
    fall = np.tile([-1.0, -1.0, -1.0, -1.0], (2, 1))
    for k in range(100):
        obs, reward, terminated, truncated, _ = v.step(fall)
        if terminated.any():
            break
    assert terminated.all() and not truncated.any()
    assert reward[0] < 0  # the crash penalty
    obs, reward, terminated, truncated, _ = v.step(fall)
    np.testing.assert_array_equal(reward, 0)
    assert not terminated.any() and not truncated.any()
    # Back at the start: at the target, still.
    np.testing.assert_allclose(obs[:, :6], 0, atol=1e-6)


def test_registered_with_gymnasium():
    env = gymnasium.make("quadfmu/Quadrotor-v0", task="circle")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (18,)
    envs = gymnasium.make_vec("quadfmu/Quadrotor-v0", num_envs=3, vectorization_mode="vector_entry_point")
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (3, 18)


def test_what_cannot_be_built_is_refused_with_a_reason():
    with pytest.raises(ValueError, match="reward: unknown speed"):
        qg.QuadrotorEnv(reward={"speed": 1})
    with pytest.raises(ValueError, match="no component wind"):
        qg.QuadrotorEnv(randomize={"wind.w20": ("uniform", 0, 5)})
    with pytest.raises(ValueError, match="uniform needs finite a < b"):
        qg.QuadrotorEnv(randomize={"plant.m": ("uniform", 2, 1)})
    with pytest.raises(quadfmu.UsageError, match="plant has no variable nope"):
        qg.QuadrotorEnv(set={"plant.nope": 1})
    with pytest.raises(quadfmu.UsageError, match="fed by another component"):
        qg.QuadrotorEnv(wind=True, set={"plant.wind_x": 3})
    with pytest.raises(ValueError, match="start_noise position must be a number"):
        qg.QuadrotorEnv(start_noise={"position": 1e308})
    with pytest.raises(ValueError, match="start_noise velocity must be a number"):
        qg.QuadrotorEnv(start_noise={"velocity": -1})
    with pytest.raises(ValueError, match="Out of range float"):
        qg.QuadrotorEnv(limits={"distance": float("nan")})
    v = qg.make_vector(2)
    v.reset()
    with pytest.raises(ValueError, match="actions"):
        v.step(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="non-finite"):
        v.step(np.full((2, 4), np.nan))


def test_the_training_example_improves_the_return():
    sys.path.insert(0, str(ROOT / "examples"))
    import train_hover

    history = train_hover.train(iterations=12, log=lambda *_: None)
    # The mean policy, judged on the same 16 held-out starts before and after.
    assert history[-1] > history[0] + 20, history


def test_the_tour_runs_as_a_script(tmp_path):
    import subprocess

    r = subprocess.run([sys.executable, ROOT / "examples/python_tour.py"], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]
    returns = dict(line.split(": mean return ") for line in r.stdout.splitlines() if "mean return" in line)
    # The hand-written PD policy flies the randomized vehicles far better than holding thrust.
    assert float(returns["PD"].split()[0]) > 2 * float(returns["nothing (hover thrust)"].split()[0])


def test_any_plant_fmu_flies_such_as_an_imported_vehicle(quadfmu_bin, tmp_path):
    import subprocess

    vehicle = tmp_path / "Imported.fmu"
    subprocess.run([quadfmu_bin, "import", ROOT / "tests/cad/quad.urdf", "-o", vehicle], check=True, capture_output=True)
    env = qg.QuadrotorEnv(plant=vehicle, action="rotors", substeps=10, start_noise=QUIET)
    check_env(env, skip_render_check=True)
    # The hover action is the imported vehicle's (its mass and kb from the FMU), and holds it.
    m, kb, omega_max = env._core.nominal[0], env._core.nominal[4], env._core.nominal[8]
    hover = np.array(env._core.hover_action)
    assert hover[0] == pytest.approx(2 * np.sqrt(m * G / (4 * kb)) / omega_max - 1)
    s = state_after(env, hover, 100)
    np.testing.assert_allclose(s[:3], [0, 0, 1], atol=1e-6)


def test_unseeded_environments_differ():
    a = qg.QuadrotorEnv(randomize="default").reset()[0]
    b = qg.QuadrotorEnv(randomize="default").reset()[0]
    assert not np.array_equal(a, b)
    v = qg.make_vector(3).reset()[0]
    assert not np.array_equal(v[0], v[1])


def test_wind_moves_the_vehicle_through_its_aerodynamics():
    # The packaged plant is the seed's (no drag): with wind in the loop the environment
    # turns on the aerodynamics of the CircleTrackingWind system, so the wind pushes it.
    def drift(**kw):
        env = qg.QuadrotorEnv(action="rotors", start_noise=QUIET, **kw)
        return state_after(env, np.array(env._core.hover_action), 50)[3]

    assert drift() == 0.0
    assert drift(randomize={"plant.wind_x": ("uniform", 5.0, 5.0 + 1e-9)}) > 0.1
    assert drift(wind=True, set={"wind.mean_x": 5.0, "wind.w20": 0.0}) > 0.1
    assert drift(wind=True, set={"wind.mean_x": 5.0, "wind.w20": 0.0}, aerodynamics=False) == 0.0


def test_the_ekf_starts_from_the_true_attitude():
    env = qg.QuadrotorEnv(sensors=True, ekf=True, start_noise={"attitude": 0.2})
    obs, _ = env.reset(seed=4)
    q = env.state()[6:10]
    w, x, y, z = q
    r33 = 1 - 2 * (x * x + y * y)
    assert obs[14] == pytest.approx(r33, abs=1e-6) and r33 < 0.999


def test_waypoints_far_apart_are_flown_leg_by_leg():
    # From the start (0, 0, 1) to a waypoint 3 m away: farther than the distance limit from
    # the waypoint, but on the leg, so not lost; reaching it ends the episode (success).
    env = qg.QuadrotorEnv(task="waypoints", waypoints=[[3.0, 0.0, 1.0]], start_noise=QUIET, substeps=10,
                          max_episode_steps=2000)
    obs, _ = env.reset(seed=0)
    assert obs[0] == pytest.approx(-3.0)

    def toward(obs):
        # Pitch toward +x gently, hold altitude: a crude hand policy along the leg.
        return np.clip([-2 * obs[2] - obs[5], 0.0, 0.3 * np.clip(-obs[0], -1, 1) - 0.5 * obs[3] - 0.3 * obs[8], 0.0], -1, 1)

    total, steps = 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated):
        obs, r, terminated, truncated, info = env.step(toward(obs))
        total, steps = total + r, steps + 1
    assert terminated and total > 10, (total, steps, env.state()[:3])
