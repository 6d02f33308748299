"""The seed paper's experiment in every master, compared with its Table 3.

    python -m evaluation.seed_scenario [target/fmu/CircleTracking.ssp]

Takes off from the origin and tracks x = cos t, y = sin t, z = 1, psi = 0 for 10 s with
1 ms communication steps and the Table 2 gains, in both plant dynamics modes and three
masters; prints the comparison table and writes results/seed_scenario.{md,csv,png}.
"""

import csv
import pathlib
import sys
import time

import numpy as np

from . import masters as m
from .metrics import tracking_metrics
from .report import plot, table

MODES = {"seed": 1, "rigid_body": 2}


def run_all(ssp, modes=MODES, masters=m.MASTERS, extra=None):
    """{(mode, master): run} for every combination."""
    runs = {}
    for mode, code in modes.items():
        for master in masters:
            start = {"plant.dynamics": code, **(extra or {})}
            runs[(mode, master)] = m.RUNNERS[master](str(ssp), start)
    return runs


def main():
    ssp = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/fmu/CircleTracking.ssp")
    out = pathlib.Path("results")
    out.mkdir(exist_ok=True)
    started = time.time()
    runs = run_all(ssp)
    elapsed = time.time() - started
    results = {key: tracking_metrics(run) for key, run in runs.items()}

    text = table(results, list(MODES), list(m.MASTERS))
    print("Seed scenario: take off from the origin, track x = cos t, y = sin t, z = 1 m, psi = 0")
    print(f"for 10 s, 1 ms steps, Table 2 gains ({len(runs)} runs in {elapsed:.1f} s)\n")
    print(text)
    print("\nfmpy loop = a plain fmpy loop, feed-through resolved at each step (no delay);")
    print("fmpy.ssp and libcosim are Jacobi masters (one step of delay per connection).")
    print("Why each figure differs from the seed's: docs/seed-scenario.md")

    (out / "seed_scenario.md").write_text(text + "\n")
    with open(out / "seed_scenario.csv", "w", newline="") as f:
        w = csv.writer(f)
        keys = list(next(iter(results.values())))
        w.writerow(["dynamics", "master"] + keys)
        for (mode, master), r in results.items():
            w.writerow([mode, master] + [f"{r[k]:.6g}" for k in keys])
    for mode in MODES:
        run = runs[(mode, "feedthrough_loop")]
        names = ["time"] + sorted(k for k in run if "." in k)
        np.savetxt(out / f"seed_scenario_{mode}.csv", np.column_stack([run[k] for k in names]),
                   delimiter=",", header=",".join(names), comments="", fmt="%.9g")
    plot({mode: runs[(mode, "feedthrough_loop")] for mode in MODES}, out / "seed_scenario.png",
         "Seed scenario (fmpy loop): quadfmu vs reference")
    print(f"\nwrote {out}/seed_scenario.md, seed_scenario.csv, seed_scenario.png, "
          f"seed_scenario_<dynamics>.csv (time series)")


if __name__ == "__main__":
    main()
