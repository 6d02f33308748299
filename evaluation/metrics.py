"""Tracking metrics (docs/conventions.md), computed from a result time series.

A run is a mapping of equal-length numpy arrays: `time`, the references `x_ref, y_ref,
z_ref, psi_ref` and the plant outputs `x, y, z, psi`.
"""

import numpy as np

# The seed paper's Table 3, and the claims of its text (overshoot, settling).
SEED_TABLE3 = {
    "rms_x": 0.032,
    "rms_y": 0.028,
    "rms_z": 0.008,
    "max_yaw": 0.046,
    "overshoot_pct": 15.0,
    "settling_s": 3.0,
}

LABELS = {
    "rms_x": "RMS x error, 3-10 s [m]",
    "rms_y": "RMS y error, 3-10 s [m]",
    "rms_z": "RMS z error, 3-10 s [m]",
    "max_yaw": "max abs yaw error, 3-10 s [rad]",
    "overshoot_pct": "altitude overshoot [%]",
    "settling_s": "z settling time, 2 % band [s]",
}

WINDOW = (3.0, 10.0)


def tracking_metrics(run, window=WINDOW):
    """The tracking metrics of one run, as a dict keyed like SEED_TABLE3."""
    t = np.asarray(run["time"])
    inside = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    if not inside.any():
        raise ValueError(f"no samples between {window[0]} s and {window[1]} s")

    def rms(axis):
        e = np.asarray(run[f"{axis}_ref"])[inside] - np.asarray(run[axis])[inside]
        return float(np.sqrt(np.mean(e**2)))

    yaw = np.asarray(run["psi_ref"])[inside] - np.asarray(run["psi"])[inside]
    overshoot, settling = climb_response(t, np.asarray(run["z"]), float(np.asarray(run["z_ref"])[-1]))
    return {
        "rms_x": rms("x"),
        "rms_y": rms("y"),
        "rms_z": rms("z"),
        "max_yaw": float(np.max(np.abs(yaw))),
        "overshoot_pct": overshoot,
        "settling_s": settling,
    }


def climb_response(t, z, target, band=0.02):
    """Overshoot (% of the climb) and 2 %-band settling time of z climbing to `target`.

    The climb is from z at the first sample to `target`; settling is the first time after
    which z stays within `band` × climb of the target until the end of the run."""
    z0 = z[0]
    climb = target - z0
    if abs(climb) < 1e-12:
        return 0.0, 0.0
    beyond = (z - target) * np.sign(climb)
    overshoot = max(0.0, float(np.max(beyond)) / abs(climb) * 100.0)
    outside = np.nonzero(np.abs(z - target) > band * abs(climb))[0]
    if len(outside) == 0:
        settling = float(t[0])
    elif outside[-1] + 1 < len(t):
        settling = float(t[outside[-1] + 1])
    else:
        settling = float("inf")
    return overshoot, settling
