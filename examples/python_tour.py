# %% [markdown]
# # A tour of quadfmu from Python
#
# Notebook cells (`# %%`: VS Code, Jupyter's jupytext, Spyder run them one by one; `python
# examples/python_tour.py` runs them all). With the package installed (`make python`).
# Plots go to results/.

# %%
from pathlib import Path

import numpy as np

import quadfmu

out = Path("results")
out.mkdir(exist_ok=True)
print("FMUs:", ", ".join(quadfmu.models()))
print("systems:", ", ".join(quadfmu.systems()))

# %% [markdown]
# ## The seed's scenario
# 10 s of the seed's circle at 1 ms, the seed's PID; the table beside the seed's Table 3.

# %%
df = quadfmu.run()
print(df.attrs["report"])
df[["time", "plant.x", "plant.y", "plant.z"]].iloc[::2000]

# %% [markdown]
# ## A heavier vehicle the controller does not know about

# %%
heavy = quadfmu.run(set={"plant.m": 1.5}, record=["plant.z", "trajectory.z_ref"], output_interval=0.01)
print("altitude at 10 s: nominal %.3f m, 1.5 kg %.3f m" % (df["plant.z"].iloc[-1], heavy["plant.z"].iloc[-1]))

# %% [markdown]
# ## A small campaign: RMS error against mass and inertia

# %%
campaign = out / "tour_campaign.toml"
campaign.write_text(
    'name = "tour"\nstop = 5.0\nsamples = 3\nseed = 1\n'
    '[grid]\n"plant.m" = [1.0, 1.2, 1.4]\n'
    '[random]\n"plant.Jx" = { uniform = [0.02, 0.026] }\n'
)
table = quadfmu.sweep(campaign, out=out)
print(table.groupby("plant.m")[["rms_x", "rms_z"]].median())

# %% [markdown]
# ## A Gymnasium environment
# The Quadrotor FMU through FMI, collective thrust and body rates as actions, a randomized
# vehicle; a hand-written PD policy on the observation (position and velocity error,
# attitude, rates) against doing nothing.

# %%
import quadfmu.gym as qg


def pd_policy(obs):
    e_p, e_v, r = obs[..., 0:3], obs[..., 3:6], obs[..., 6:15]
    # Desired acceleration → tilt: thrust along the body z axis (R's third column).
    acc = -2.0 * e_p - 2.5 * e_v
    z_b = r[..., [2, 5, 8]]
    thrust = (1 + acc[..., 2] / 9.81) / np.maximum(z_b[..., 2], 0.5) - 1
    roll_rate = 4.0 * (-acc[..., 1] / 9.81 - (-z_b[..., 1]))
    pitch_rate = 4.0 * (acc[..., 0] / 9.81 - z_b[..., 0])
    return np.stack([thrust, roll_rate / 6, pitch_rate / 6, np.zeros_like(thrust)], axis=-1)


envs = qg.make_vector(64, task="hover", randomize="default")
for name, policy in [("nothing (hover thrust)", lambda o: np.zeros((len(o), 4))), ("PD", pd_policy)]:
    obs, _ = envs.reset(seed=0)
    total, alive = np.zeros(64), np.ones(64, bool)
    while alive.any():
        obs, reward, terminated, truncated, _ = envs.step(np.clip(policy(obs), -1, 1))
        total += np.where(alive, reward, 0)
        alive &= ~(terminated | truncated)
    print(f"{name}: mean return {total.mean():.1f} over 64 randomized vehicles")
