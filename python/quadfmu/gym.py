"""Gymnasium environments of the Quadrotor FMU: `QuadrotorEnv` (one vehicle) and
`QuadrotorVecEnv` (N vehicles stepped in parallel in Rust), made by `make_vector`.

Every environment is the plant FMU (the packaged Quadrotor, or any plant FMU, e.g. one
from `quadfmu import`) stepped through its FMI interface at `dt` (1 ms: the plant's RK4),
with, optionally, the Wind FMU feeding it and the Sensors and Ekf FMUs estimating its
state. docs/python.md describes the observation, the actions, the tasks, the reward and
the termination; in short:

- observation (float32, 18): position and velocity error against the reference
  (inertial, m and m/s), the rotation matrix body → inertial (row-major), the body rates
  (rad/s); from the Ekf's estimate when the Ekf is in the loop.
- action (4, in [-1, 1]): ``"thrust_rates"`` (default): collective thrust m·g·(1 + a0)
  and body rates a1..3 · max_rates through a rate loop and the mixer; ``"rotors"``: the
  four rotor speeds (a + 1)/2 · omega_max.
- reward per step: alive − position·|e_p| − velocity·|e_v| − rates·|ω| −
  action_change·Σ|Δa|, − crash once when the episode ends by a limit, + waypoint per
  waypoint reached.
- terminated: farther than ``limits["distance"]`` from the reference, below
  ``limits["floor"]``, tilted beyond ``limits["tilt"]``; or every waypoint reached.
  truncated: after ``max_episode_steps``.
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import batch_space

from . import _native, fmu

OBS = _native.VecEnv.obs_dim
ACT = _native.VecEnv.action_dim
STATE = _native.VecEnv.state_dim

DEFAULT_REWARD = {
    "alive": 1.0,
    "position": 0.5,
    "velocity": 0.05,
    "rates": 0.01,
    "action_change": 0.0,
    "crash": 10.0,
    "waypoint": 10.0,
}
DEFAULT_LIMITS = {"distance": 2.0, "floor": 0.05, "tilt": 1.2}
DEFAULT_START_NOISE = {"position": 0.3, "velocity": 0.2, "attitude": 0.1, "rates": 0.1}
DEFAULT_WAYPOINTS = [[1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]]
# The packaged plant has no aerodynamics by default (the seed's model), so wind would not
# touch it: with wind in the loop or drawn, these come on (RotorPy's Hummingbird scaled to
# this vehicle, as the CircleTrackingWind system has them) unless set otherwise.
AERODYNAMICS = {
    "plant.drag_x": 0.009,
    "plant.drag_y": 0.009,
    "plant.drag_z": 0.018,
    "plant.rotor_drag": 3e-4,
    "plant.rotor_drag_axial": 5.9e-4,
}

# `randomize="default"`: the vehicle a controller does not quite know (as the sweep
# examples vary it): mass ±20 %, inertia ±20 %, a motor lag of up to 40 ms, and a steady
# wind of about 1 m/s in any horizontal direction (through the plant's wind inputs, or
# as the Wind FMU's mean when it is in the loop).
def default_randomization(wind_fmu: bool) -> dict[str, Any]:
    wind = "wind.mean" if wind_fmu else "plant.wind"
    return {
        "plant.m": ("uniform", 0.96, 1.44),
        "inertia_scale": ("uniform", 0.8, 1.2),
        "plant.motor_time_constant": ("uniform", 0.0, 0.04),
        f"{wind}_x": ("normal", 0.0, 1.0),
        f"{wind}_y": ("normal", 0.0, 1.0),
    }


def _distribution(name: str, spec) -> dict[str, list[float]]:
    if isinstance(spec, Mapping):
        return {k: [float(x) for x in v] for k, v in spec.items()}
    if isinstance(spec, (tuple, list)) and len(spec) == 3 and isinstance(spec[0], str):
        return {spec[0]: [float(spec[1]), float(spec[2])]}
    raise ValueError(
        f"randomize {name}: give (\"uniform\", a, b), (\"normal\", mean, sd), "
        f"(\"lognormal\", mu, sigma) or {{\"uniform\": [a, b]}}, not {spec!r}"
    )


def _component(value, name: str):
    """A component FMU: False/None (none), True (the packaged one) or a path."""
    if value is None or value is False:
        return None
    if value is True:
        return fmu(name)
    return os.fspath(value)


def config(
    *,
    num_envs: int = 1,
    threads: int | None = None,
    task: str = "hover",
    action: str = "thrust_rates",
    plant=None,
    wind=False,
    sensors=False,
    ekf=False,
    dt: float = 1e-3,
    substeps: int = 10,
    max_episode_steps: int = 500,
    target=(0.0, 0.0, 1.0),
    radius: float = 1.0,
    angular_rate: float = 1.0,
    altitude: float = 1.0,
    waypoints=None,
    reach: float = 0.2,
    reward: Mapping[str, float] | None = None,
    limits: Mapping[str, float] | None = None,
    start_noise: Mapping[str, float] | None = None,
    rate_gain=(20.0, 20.0, 10.0),
    max_rates=(6.0, 6.0, 3.0),
    set: Mapping[str, object] | None = None,
    randomize: Mapping[str, object] | str | None = None,
    aerodynamics: bool | None = None,
) -> dict:
    """The environment's description, as the native part takes it (every field checked
    there; an unknown key is an error)."""
    from . import _text

    if task not in ("hover", "circle", "waypoints"):
        raise ValueError(f"task {task!r}: hover, circle or waypoints")
    if action not in ("thrust_rates", "rotors"):
        raise ValueError(f"action {action!r}: thrust_rates or rotors")
    ekf_path = _component(ekf, "Ekf")
    sensors_path = _component(sensors, "Sensors") or (fmu("Sensors") if ekf_path else None)
    wind_path = _component(wind, "Wind")
    if isinstance(randomize, str) and randomize == "default":
        randomize = default_randomization(wind_path is not None)
    elif isinstance(randomize, str):
        raise ValueError(f"randomize {randomize!r}: \"default\" or a mapping")
    set = dict(set or {})
    windy = wind_path is not None or any(
        k.startswith(("wind.", "plant.wind_")) for k in [*(randomize or {}), *set]
    )
    if aerodynamics is None:
        aerodynamics = windy
    if aerodynamics:
        set = {**AERODYNAMICS, **set}

    def merged(defaults, given, what):
        given = dict(given or {})
        unknown = sorted(given.keys() - defaults.keys())
        if unknown:
            raise ValueError(f"{what}: unknown {', '.join(unknown)} (known: {', '.join(defaults)})")
        return {**defaults, **{k: float(v) for k, v in given.items()}}

    return {
        "plant": os.fspath(plant) if plant is not None else fmu("Quadrotor"),
        "wind": wind_path,
        "sensors": sensors_path,
        "ekf": ekf_path,
        "num_envs": int(num_envs),
        "threads": int(threads or os.cpu_count() or 1),
        "dt": float(dt),
        "substeps": int(substeps),
        "episode_steps": int(max_episode_steps),
        "action": action,
        "task": {
            "kind": task,
            "target": [float(x) for x in target],
            "radius": float(radius),
            "angular_rate": float(angular_rate),
            "altitude": float(altitude),
            "waypoints": [[float(x) for x in w] for w in (DEFAULT_WAYPOINTS if waypoints is None else waypoints)],
            "reach": float(reach),
        },
        "reward": merged(DEFAULT_REWARD, reward, "reward"),
        "limits": merged(DEFAULT_LIMITS, limits, "limits"),
        "start_noise": merged(DEFAULT_START_NOISE, start_noise, "start_noise"),
        "rate_gain": [float(x) for x in rate_gain],
        "max_rates": [float(x) for x in max_rates],
        "set": {k: _text(v) for k, v in set.items()},
        "randomize": {k: _distribution(k, v) for k, v in (randomize or {}).items()},
    }


class QuadrotorEnv(gymnasium.Env):
    """One vehicle: the Quadrotor FMU (and optionally Wind, Sensors, Ekf) through FMI.
    Keyword arguments: see `config` and docs/python.md."""

    metadata = {"render_modes": []}

    def __init__(self, **kwargs):
        kwargs.pop("num_envs", None)
        kwargs.setdefault("threads", 1)
        self.spec_config = config(num_envs=1, **kwargs)
        self._core = _native.VecEnv(json.dumps(self.spec_config, allow_nan=False))
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (ACT,), np.float32)
        self.hover_action = np.array(self._core.hover_action, dtype=np.float32)
        self._seeded = False
        self._obs = np.zeros((1, OBS), np.float32)
        self._reward = np.zeros(1, np.float64)
        self._terminated = np.zeros(1, np.uint8)
        self._truncated = np.zeros(1, np.uint8)
        self._action = np.zeros((1, ACT), np.float64)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            # Unseeded, the first episode's numbers come from the operating system's
            # entropy (through np_random, as Gymnasium seeds it).
            seed = int(self.np_random.integers(2**63))
        self._seeded = True
        self._core.reset(self._obs, None if seed is None else [int(seed)])
        return self._obs[0].copy(), {}

    def step(self, action):
        self._action[0] = np.asarray(action, dtype=np.float64).reshape(ACT)
        errors = self._core.step(self._action, self._obs, self._reward, self._terminated, self._truncated)
        obs = self._obs[0].copy()
        info = {"position_error": float(np.linalg.norm(obs[:3]))}
        if errors:
            info["error"] = errors[0][1]
        return obs, float(self._reward[0]), bool(self._terminated[0]), bool(self._truncated[0]), info

    def close(self):
        """Frees the FMU instances."""
        self._core = None

    def state(self) -> np.ndarray:
        """The true state: x, y, z, vx, vy, vz, q_w, q_x, q_y, q_z, p, q, r, t."""
        out = np.zeros((1, STATE), np.float64)
        self._core.states(out)
        return out[0]


class QuadrotorVecEnv(gymnasium.vector.VectorEnv):
    """N vehicles, each its own FMU instances, stepped in parallel on `threads` threads
    in Rust. Autoreset: next step (an environment that ended is reset by the following
    `step`, which returns its first observation with reward 0)."""

    metadata = {"autoreset_mode": gymnasium.vector.AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, *, copy: bool = True, **kwargs):
        self.spec_config = config(num_envs=num_envs, **kwargs)
        self._core = _native.VecEnv(json.dumps(self.spec_config, allow_nan=False))
        self._seeded = False
        self.num_envs = num_envs
        self.copy = copy
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (OBS,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (ACT,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.hover_action = np.array(self._core.hover_action)
        self._obs = np.zeros((num_envs, OBS), np.float32)
        self._rewards = np.zeros(num_envs, np.float64)
        self._terminated = np.zeros(num_envs, np.bool_)
        self._truncated = np.zeros(num_envs, np.bool_)

    def reset(self, *, seed=None, options: dict | None = None):
        if seed is None and not self._seeded:
            # Unseeded, the first episodes' numbers come from the operating system's entropy.
            seed = int(np.random.SeedSequence().generate_state(1, np.uint64)[0] >> 1)
        self._seeded = True
        if seed is None:
            seeds = None
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = [int(s) for s in seed]
        if seeds is not None:
            self._np_random, self._np_random_seed = gymnasium.utils.seeding.np_random(seeds[0])
        self._core.reset(self._obs, seeds)
        return (self._obs.copy() if self.copy else self._obs), {}

    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=np.float64)
        errors = self._core.step(
            a, self._obs, self._rewards, self._terminated.view(np.uint8), self._truncated.view(np.uint8)
        )
        info = {}
        if errors:
            # Gymnasium's vector convention: the values, and which environments have one.
            info["error"] = np.full(self.num_envs, "", dtype=object)
            info["_error"] = np.zeros(self.num_envs, dtype=bool)
            for i, message in errors:
                info["error"][i], info["_error"][i] = message, True
        if self.copy:
            return self._obs.copy(), self._rewards.copy(), self._terminated.copy(), self._truncated.copy(), info
        return self._obs, self._rewards, self._terminated, self._truncated, info

    def close(self, **kwargs):
        """Frees the FMU instances."""
        self._core = None

    def states(self) -> np.ndarray:
        """Every vehicle's true state (N × 14): x, y, z, vx, vy, vz, q_w..q_z, p, q, r, t."""
        out = np.zeros((self.num_envs, STATE), np.float64)
        self._core.states(out)
        return out


def make_vector(num_envs: int, **kwargs) -> QuadrotorVecEnv:
    """`num_envs` environments stepped in parallel in Rust (see `QuadrotorVecEnv`)."""
    return QuadrotorVecEnv(num_envs, **kwargs)


# Registered when quadfmu.gym is imported (Gymnasium loads no plugins): `import
# quadfmu.gym` before gymnasium.make, or name it "quadfmu.gym:quadfmu/Quadrotor-v0".
gymnasium.register(
    id="quadfmu/Quadrotor-v0",
    entry_point="quadfmu.gym:QuadrotorEnv",
    vector_entry_point="quadfmu.gym:QuadrotorVecEnv",
)
