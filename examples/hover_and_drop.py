"""The `make demo` job for the Quadrotor plant: a hover and a drop, simulated in fmpy.

Usage: python examples/hover_and_drop.py [target/fmu/Quadrotor.fmu]

Prints the final state of each run and writes the time series to results/*.csv.
"""

import math
import pathlib
import sys

import numpy as np
from fmpy import simulate_fmu
from fmpy.util import write_csv

OUTPUTS = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
           "omega[1]", "omega[2]", "omega[3]", "omega[4]"]
M, G, KB = 1.2, 9.81, 1.5e-5


def main():
    fmu = sys.argv[1] if len(sys.argv) > 1 else "target/fmu/Quadrotor.fmu"
    results = pathlib.Path("results")
    results.mkdir(exist_ok=True)
    hover_speed = math.sqrt(M * G / (4 * KB))
    runs = {
        "hover": ("10 s at omega = sqrt(m g / (4 kb)) = %.3f rad/s from z0 = 1 m" % hover_speed,
                  {"z0": 1.0, **{f"omega_cmd[{i}]": hover_speed for i in range(1, 5)}}, 10.0),
        "drop": ("motors off from z0 = 10 m, ground contact off, 1.4 s",
                 {"z0": 10.0, "ground_contact": False}, 1.4),
        "landing": ("motors off from z0 = 1 m onto the ground, 2 s", {"z0": 1.0}, 2.0),
    }
    for mode, code in (("rigid_body", 2), ("seed", 1)):
        for name, (what, start, stop) in runs.items():
            r = simulate_fmu(fmu, start_values={**start, "dynamics": code}, stop_time=stop,
                             step_size=1e-3, output_interval=1e-3, output=OUTPUTS)
            path = results / f"quadrotor_{name}_{mode}.csv"
            write_csv(str(path), r)
            last = r[-1]
            print(f"{name} [{mode}] — {what}")
            print(f"  t = {last['time']:.3f} s  x = {last['x']:+.12f}  y = {last['y']:+.12f}  z = {last['z']:+.12f} m")
            print(f"  vz = {last['vz']:+.9f} m/s  phi = {last['phi']:+.2e}  theta = {last['theta']:+.2e}  psi = {last['psi']:+.2e} rad")
            if name == "drop":
                exact = 10.0 - G * stop**2 / 2
                print(f"  free fall check: z(t) - (z0 - g t^2/2) = {last['z'] - exact:+.3e} m")
            if name == "hover":
                drift = np.max(np.abs(r["z"] - 1.0))
                print(f"  hover check: max |z - 1| = {drift:.3e} m")
            print(f"  -> {path}")


if __name__ == "__main__":
    main()
