"""The seed scenario in a realistic world, next to the ideal one, in three masters.

    python -m evaluation.world [target/fmu]

- `CircleTracking.ssp`: the ideal world (no air, the true state fed back);
- `CircleTrackingWind.ssp`: the plant's aerodynamics on (RotorPy's Hummingbird rotor and
  body drag scaled to this vehicle) in moderate Dryden turbulence (W20 = 15.4 m/s);
- `CircleTrackingSensors.ssp`: CascadedPid flies on the Ekf's estimate, the Ekf fed by
  the Sensors (ADIS16448 IMU, RTK GPS with 110 ms latency, barometer, magnetometer), in
  light turbulence (W20 = 1 m/s).

Each runs in fmpy.ssp, libcosim and `quadfmu run`; prints one table and writes
results/world.md and results/world.csv.
"""

import csv
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

from . import masters as m
from .metrics import tracking_metrics

SYSTEMS = {
    "CircleTracking": "ideal",
    "CircleTrackingWind": "wind (moderate Dryden)",
    "CircleTrackingSensors": "sensors + EKF (light wind)",
}
MASTERS = {"fmpy_ssp": "fmpy.ssp", "libcosim": "libcosim", "native": "quadfmu run"}


def native(ssp, binary="target/release/quadfmu"):
    """`quadfmu run` on the SSP, its CSV read back with the short names."""
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "r.csv"
        subprocess.run([binary, "run", str(ssp), "--quiet", "--out", str(out)], check=True,
                       capture_output=True, text=True)
        data = np.genfromtxt(out, delimiter=",", names=True, deletechars="", dtype=float)
    return m.with_roles({name: np.atleast_1d(data[name]) for name in data.dtype.names})


def figures(run):
    """Tracking metrics, plus the estimate's error and the wind where the system has them."""
    r = tracking_metrics(run)
    t = np.asarray(run["time"])
    inside = (t >= 3.0 - 1e-9) & (t <= 10.0 + 1e-9)
    if "ekf.x" in run:
        e = sum((run[f"ekf.{a}"][inside] - run[f"plant.{a}"][inside]) ** 2 for a in "xyz")
        r["estimate_rms"] = float(np.sqrt(np.mean(e)))
    else:
        r["estimate_rms"] = None
    if "wind.wind_x" in run:
        w = np.sqrt(sum(run[f"wind.wind_{a}"] ** 2 for a in "xyz"))
        r["max_wind"] = float(w.max())
    else:
        r["max_wind"] = 0.0
    return r


COLUMNS = [("rms_x", "RMS x [m]"), ("rms_y", "RMS y [m]"), ("rms_z", "RMS z [m]"),
           ("max_yaw", "max yaw err [rad]"), ("estimate_rms", "estimate RMS 3-D [m]"),
           ("max_wind", "max wind [m/s]")]


def table(results):
    header = ["system", "master"] + [label for _, label in COLUMNS]
    rows = [header]
    for (system, master), r in results.items():
        cells = []
        for key, _ in COLUMNS:
            v = r[key]
            cells.append("-" if v is None else f"{v:.4f}" if abs(v) < 1 else f"{v:.2f}")
        rows.append([SYSTEMS[system], MASTERS[master]] + cells)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["| " + " | ".join(c.ljust(w) for c, w in zip(rows[0], widths)) + " |",
             "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    lines += ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |" for r in rows[1:]]
    return "\n".join(lines)


def main():
    where = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/fmu")
    out = pathlib.Path("results")
    out.mkdir(exist_ok=True)
    started = time.time()
    results = {}
    for system in SYSTEMS:
        ssp = where / f"{system}.ssp"
        for master in MASTERS:
            run = native(ssp) if master == "native" else m.RUNNERS[master](str(ssp))
            results[(system, master)] = figures(run)
    text = table(results)
    print("The seed scenario in a realistic world (rigid_body plant, CascadedPid, Table 2 gains),")
    print(f"RMS over 3-10 s of the true position against the reference ({time.time() - started:.1f} s)\n")
    print(text)
    print("\nfmpy.ssp and libcosim are Jacobi masters (a step of delay per connection: the")
    print("sensor chain has three). The systems and every default's source: docs/sensors.md")
    (out / "world.md").write_text(text + "\n")
    with open(out / "world.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["system", "master"] + [k for k, _ in COLUMNS])
        for (system, master), r in results.items():
            w.writerow([system, master] + ["" if r[k] is None else f"{r[k]:.6g}" for k, _ in COLUMNS])
    print(f"\nwrote {out}/world.md, world.csv")


if __name__ == "__main__":
    main()
