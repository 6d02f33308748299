"""Hover endurance against battery capacity and payload: the seed vehicle with
propellers by blade-element momentum theory, 920 kV motors and a 4S LiPo
(target/fmu/CircleTrackingPropulsion.ssp, its trajectory set to hover at 1 m), each run
flown until the ESCs cut the motors off.

    python examples/endurance_sweep.py                                # 1.1, 2.2, 3.3 Ah x 0, 0.2, 0.4 kg
    python examples/endurance_sweep.py --capacity 0.1 0.2 --payload 0 0.3 --out results/e

Each run's endurance is the time of the cut-off; beside it, the open-circuit energy the
battery gave over the mean power the ESCs drew (energy / power), which the endurance
falls short of by the battery's resistive losses. Writes OUT.csv and OUT.png.
"""

from __future__ import annotations

import argparse
import itertools
import pathlib

import numpy as np
import pandas as pd

import quadfmu

MASS, CELLS, CELL_OCV_MEAN = 1.2, 4, 3.78  # kg; 4S; Chen and Rincón-Mora's curve, mean over 1..0.03


def hover_run(capacity: float, payload: float) -> dict:
    """One hover until the cut-off: its endurance and the power drawn."""
    mass = MASS + payload
    # A generous stop: the energy over the ideal hover power at this weight, twice.
    guess = capacity * 3600 * CELLS * CELL_OCV_MEAN / (100.0 * (mass / MASS) ** 1.5)
    df = quadfmu.run(
        quadfmu.ssp("CircleTrackingPropulsion"),
        set={
            "trajectory.shape": 1,
            "trajectory.shape_override": 1,
            "trajectory.altitude": 1.0,
            "plant.battery_capacity": capacity,
            "plant.m": mass,
            # The controller knows the vehicle it flies.
            "controller.m": mass,
        },
        stop=2.0 * guess + 5.0,
        record=["plant.battery_power", "plant.battery_soc", "plant.battery_voltage", "plant.z"],
        output_interval=0.01,
    )
    t, power = df["time"].to_numpy(), df["plant.battery_power"].to_numpy()
    drawing = np.nonzero(power > 0)[0]
    cut = drawing[-1] + 1 if drawing[-1] + 1 < len(t) else None
    if cut is None:
        raise RuntimeError(f"{capacity} Ah, {payload} kg: no cut-off within {t[-1]:.0f} s")
    flown = slice(int(1.0 / 0.01), cut)  # past the climb to 1 m
    return {
        "capacity_Ah": capacity,
        "payload_kg": payload,
        "endurance_s": float(t[cut]),
        "mean_power_W": float(power[flown].mean()),
        "soc_at_cutoff": float(df["plant.battery_soc"].to_numpy()[cut]),
    }


def main(argv=None) -> pd.DataFrame:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--capacity", type=float, nargs="+", default=[1.1, 2.2, 3.3], help="Ah per cell")
    ap.add_argument("--payload", type=float, nargs="+", default=[0.0, 0.2, 0.4], help="kg")
    ap.add_argument("--out", default="results/endurance", help="OUT.csv and OUT.png")
    args = ap.parse_args(argv)
    rows = [hover_run(c, p) for c, p in itertools.product(args.capacity, args.payload)]
    table = pd.DataFrame(rows)
    # The open-circuit energy from full to the charge at the cut-off, over the power.
    ocv = lambda s: -1.031 * np.exp(-35 * s) + 3.685 + 0.2156 * s - 0.1178 * s**2 + 0.3201 * s**3
    energy = []
    for r in rows:
        s = np.linspace(r["soc_at_cutoff"], 1.0, 2001)
        energy.append(np.trapezoid(ocv(s), s) * r["capacity_Ah"] * 3600 * CELLS)
    table["energy_over_power_s"] = np.array(energy) / table["mean_power_W"]
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out.with_suffix(".csv"), index=False)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for payload, group in table.groupby("payload_kg"):
        ax.plot(group["capacity_Ah"], group["endurance_s"] / 60, "o-", label=f"payload {payload:g} kg")
    ax.set_xlabel("battery capacity [Ah], 4S")
    ax.set_ylabel("hover endurance [min]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out.with_suffix(".png"), dpi=120)
    print(f"wrote {out.with_suffix('.csv')} and {out.with_suffix('.png')}")
    return table


if __name__ == "__main__":
    main()
