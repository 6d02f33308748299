"""The comparison table against the seed's Table 3, and the tracking plot."""

import math

from .metrics import LABELS, SEED_TABLE3

MASTER_LABELS = {"feedthrough_loop": "fmpy loop", "fmpy_ssp": "fmpy.ssp", "libcosim": "libcosim"}
MODE_LABELS = {"seed": "seed dyn.", "rigid_body": "rigid_body"}


def _fmt(value):
    if value is None:
        return "-"
    if math.isinf(value):
        return "never"
    if abs(value) >= 1.0 or value == 0.0:
        return f"{value:.2f}"
    return f"{value:.4f}"


def table(results, modes, masters):
    """Markdown table: one row per metric; seed Table 3, then each (mode, master).

    `results[(mode, master)]` is a metrics dict."""
    header = ["metric", "seed Table 3"] + [
        f"{MODE_LABELS[mode]} · {MASTER_LABELS[master]}" for mode in modes for master in masters
    ]
    rows = [header, ["---"] * len(header)]
    for key, label in LABELS.items():
        row = [label, _fmt(SEED_TABLE3[key])]
        row += [_fmt(results[(mode, master)][key]) for mode in modes for master in masters]
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = []
    for r in rows:
        if r[0] == "---":
            lines.append("|" + "|".join("-" * (w + 2) for w in widths) + "|")
        else:
            lines.append("| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |")
    return "\n".join(lines)


def plot(runs, path, title):
    """x, y, z, psi against their references for each run in `runs` ({label: run})."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    first = next(iter(runs.values()))
    for ax, (var, unit) in zip(axes, [("x", "m"), ("y", "m"), ("z", "m"), ("psi", "rad")]):
        ax.plot(first["time"], first[f"{var}_ref"], "k--", linewidth=1.2, label=f"{var}_ref")
        for label, run in runs.items():
            ax.plot(run["time"], run[var], linewidth=1.0, label=f"{var} ({label})")
        ax.axvspan(3.0, 10.0, color="0.93", zorder=0)
        ax.set_ylabel(f"{var} [{unit}]")
        ax.grid(True, linewidth=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]  (shaded: the 3-10 s metrics window)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
