"""How fast quadfmu's vector environment steps, beside crazyflow's batched simulation, in
one run on this machine; and `quadfmu.run()` beside the `quadfmu run` command.

    python examples/bench_vector_env.py                       # N = 1000 at 1 kHz, 1 and 2 threads
    python examples/bench_vector_env.py -n 1000 10000
    python examples/bench_vector_env.py --crazyflow /path/to/venv/bin/python
    python examples/bench_vector_env.py --run                 # the seed scenario, Python vs CLI

quadfmu: N Quadrotor FMU instances, each environment step one fmi2SetReal (the rotor
speeds), one fmi2DoStep of 1 ms (the plant's RK4) and one fmi2GetReal (its state), plus
the observation and reward; the best of `--repeats` rounds of `--steps` steps.
crazyflow (JAX, CPU): `Sim(n_worlds=N)` with its analytical physics, stepped
`--steps` times at 1 kHz with each integrator, compiled first; the best of the rounds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np


def quadfmu_rate(n: int, threads: int, steps: int, repeats: int) -> float:
    import quadfmu.gym as qg

    envs = qg.make_vector(n, substeps=1, action="rotors", max_episode_steps=10**9, threads=threads, copy=False)
    envs.reset(seed=0)
    a = np.ascontiguousarray(np.tile(envs.hover_action, (n, 1)), dtype=np.float64)
    for _ in range(20):
        envs.step(a)
    best = 0.0
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(steps):
            envs.step(a)
        best = max(best, n * steps / (time.perf_counter() - t))
    return best


CRAZYFLOW = r"""
import json, sys, time
import jax
from crazyflow.sim import Sim
n, steps, repeats = (int(x) for x in sys.argv[1:4])
out = {}
for integrator in ("euler", "rk4"):
    try:
        sim = Sim(n_worlds=n, n_drones=1, device="cpu", integrator=integrator, freq=1000)
    except TypeError:
        sim = Sim(n_worlds=n, n_drones=1, device="cpu", integrator=integrator)
    sim.reset()
    sim.step(steps)
    jax.block_until_ready(sim.data)
    best = 0.0
    for _ in range(repeats):
        t = time.perf_counter()
        sim.step(steps)
        jax.block_until_ready(sim.data)
        best = max(best, n * steps / (time.perf_counter() - t))
    out[integrator] = best
print(json.dumps(out))
"""


def crazyflow_rates(python: str, n: int, steps: int, repeats: int) -> dict:
    r = subprocess.run(
        [python, "-c", CRAZYFLOW, str(n), str(steps), str(repeats)],
        capture_output=True,
        text=True,
        env={**os.environ, "JAX_PLATFORMS": "cpu"},
    )
    if r.returncode != 0:
        raise SystemExit(f"crazyflow failed:\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def run_speed(repeats: int) -> dict:
    """The seed scenario's step loop (the time both report) and the whole call, best of
    `repeats`: `quadfmu.run()` in this process, and the native `quadfmu run` (the
    checkout's target/release/quadfmu where there is one, else the package's command)."""
    import re

    import quadfmu

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = os.path.join(root, "target", "release", "quadfmu")
    if not os.path.exists(exe):
        exe = os.path.join(os.path.dirname(sys.executable), "quadfmu")
    cmd = [exe, "run", quadfmu.ssp("CircleTracking"), "--out", "/tmp/quadfmu-bench.csv"]
    py_loop, py_total, cli_loop, cli_total = [], [], [], []
    for _ in range(repeats):
        t = time.perf_counter()
        df = quadfmu.run()
        py_total.append(time.perf_counter() - t)
        py_loop.append(df.attrs["wall_s"])
        t = time.perf_counter()
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        cli_total.append(time.perf_counter() - t)
        cli_loop.append(float(re.search(r"([0-9.]+) s wall time", out).group(1)))
    return {"python_loop": min(py_loop), "python_call": min(py_total),
            "cli_loop": min(cli_loop), "cli_process": min(cli_total)}


def _timed(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-n", type=int, nargs="+", default=[1000], help="numbers of environments")
    p.add_argument("--steps", type=int, default=500)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--crazyflow", metavar="PYTHON", help="an interpreter with crazyflow installed")
    p.add_argument("--run", action="store_true", help="time quadfmu.run() against quadfmu run")
    args = p.parse_args()
    rows = []
    for n in args.n:
        for threads in (1, 2):
            rate = quadfmu_rate(n, threads, args.steps, args.repeats)
            rows.append((n, f"quadfmu vector env, RK4 through FMI, {threads} thread(s)", rate))
        if args.crazyflow:
            for integrator, rate in crazyflow_rates(args.crazyflow, n, args.steps, args.repeats).items():
                rows.append((n, f"crazyflow Sim (JAX CPU), {integrator}", rate))
    print(f"environments stepped at 1 kHz, best of {args.repeats} x {args.steps} steps:")
    print("| N | simulator | env-steps/s |\n|---|---|---|")
    for n, name, rate in rows:
        print(f"| {n} | {name} | {rate / 1e6:.2f} M |")
    if args.run:
        r = run_speed(args.repeats)
        print(f"\nthe seed scenario (10 s at 1 ms), best of {args.repeats}:")
        print(f"- step loop: quadfmu.run() {r['python_loop']:.3f} s, quadfmu run {r['cli_loop']:.3f} s "
              f"(ratio {r['python_loop'] / r['cli_loop']:.2f}; the command also writes the CSV)")
        print(f"- whole: quadfmu.run() {r['python_call']:.3f} s (in this process), quadfmu run "
              f"{r['cli_process']:.3f} s (a process, loading, CSV) (ratio {r['python_call'] / r['cli_process']:.2f})")


if __name__ == "__main__":
    main()
