"""Learn to hover: the cross-entropy method over a linear policy, on quadfmu's vector
environment (the Quadrotor FMU through FMI, 1 ms RK4 steps, a 100 Hz policy), with the
vehicle randomized (mass, inertia, motor lag, a steady wind) at every episode.

    python examples/train_hover.py                 # 20 iterations, a table and results/train_hover.png
    python examples/train_hover.py --iterations 5

The policy is a = tanh(W·obs + b) on the 18 observations (position and velocity error,
attitude, body rates), acting on collective thrust and body rates (the environment's rate
loop): 76 numbers. Each iteration draws a population of them around the current mean,
flies every one on the same starts (common random numbers: one vector environment holds
the whole population's episodes), and moves the mean to the best few. No GPU, no
learning library: numpy and the environment.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import quadfmu.gym as qg

OBS, ACT = qg.OBS, qg.ACT
PARAMS = ACT * (OBS + 1)


def act(thetas: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """Actions of policies `thetas` (P × PARAMS) for `obs` (P × E × OBS): P × E × ACT."""
    w = thetas[:, : ACT * OBS].reshape(-1, ACT, OBS)
    b = thetas[:, ACT * OBS :].reshape(-1, 1, ACT)
    return np.tanh(np.einsum("pao,peo->pea", w, obs) + b)


def evaluate(env, thetas: np.ndarray, episodes: int, seed: int) -> np.ndarray:
    """The mean return of each policy over the same `episodes` starts (seeded `seed`…)."""
    population = len(thetas)
    assert env.num_envs == population * episodes
    seeds = [seed + k % episodes for k in range(env.num_envs)]
    obs, _ = env.reset(seed=seeds)
    total = np.zeros(env.num_envs)
    alive = np.ones(env.num_envs, dtype=bool)
    while alive.any():
        a = act(thetas, obs.reshape(population, episodes, OBS)).reshape(env.num_envs, ACT)
        obs, reward, terminated, truncated, _ = env.step(a)
        total += np.where(alive, reward, 0.0)
        alive &= ~(terminated | truncated)
    return total.reshape(population, episodes).mean(axis=1)


def train(
    iterations: int = 20,
    population: int = 48,
    elite: int = 8,
    episodes: int = 4,
    steps: int = 200,
    seed: int = 0,
    sigma: float = 0.1,
    eval_episodes: int = 16,
    log=print,
) -> list[float]:
    """The mean policy's return on `eval_episodes` fixed starts, before training and after
    each iteration."""
    rng = np.random.default_rng(seed)
    kwargs = dict(task="hover", max_episode_steps=steps, randomize="default")
    env = qg.make_vector(population * episodes, **kwargs)
    judge = qg.make_vector(eval_episodes, **kwargs)
    mean = np.zeros(PARAMS)
    std = np.full(PARAMS, sigma)
    # The evaluation starts differ from every training start (seeds from 10**6 on).
    history = [float(evaluate(judge, mean[None], eval_episodes, 10**6)[0])]
    log(f"iteration  0: return of the mean policy {history[0]:8.2f}")
    for k in range(1, iterations + 1):
        thetas = mean + std * rng.standard_normal((population, PARAMS))
        returns = evaluate(env, thetas, episodes, seed=1000 * k)
        best = thetas[np.argsort(returns)[-elite:]]
        mean = best.mean(axis=0)
        # A floor on the spread keeps the search from collapsing early.
        std = np.maximum(best.std(axis=0), 0.02)
        history.append(float(evaluate(judge, mean[None], eval_episodes, 10**6)[0]))
        log(
            f"iteration {k:2d}: return of the mean policy {history[-1]:8.2f} "
            f"(population best {returns.max():.2f})"
        )
    return history


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--iterations", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="results/train_hover.png")
    args = p.parse_args()
    started = time.perf_counter()
    history = train(iterations=args.iterations, seed=args.seed)
    print(f"{len(history) - 1} iterations in {time.perf_counter() - started:.1f} s: "
          f"return {history[0]:.1f} -> {history[-1]:.1f} (at most {2 * 100:.0f}: 2 s alive at 100 Hz)")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(range(len(history)), history, marker="o")
    ax.set_xlabel("iteration")
    ax.set_ylabel("return of the mean policy")
    ax.set_title("Cross-entropy policy search: hover, randomized vehicle")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"plot: {args.out}")


if __name__ == "__main__":
    main()
