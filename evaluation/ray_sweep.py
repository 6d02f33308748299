"""A `quadfmu sweep` campaign on a Ray cluster: the runs sharded into Ray tasks, each
calling the native runner (`quadfmu sweep CAMPAIGN --runs A..B --table …`) on whatever
node Ray gives it, and the shards' rows gathered into one table — the same table, row
for row and bit for bit, as `quadfmu sweep CAMPAIGN` on one machine.

    python -m evaluation.ray_sweep CAMPAIGN.toml [--address HOST:PORT] [--shard-size N]
                                                 [--quadfmu PATH] [--out results]

`--address`: a running cluster (`ray start --head` printed it; or `auto` for the one
this machine belongs to); without it Ray starts a local one for the call. Every node
must see the `quadfmu` binary and the campaign's system at the same paths (a shared
file system, or a Ray `runtime_env` that ships them): the tasks run the native runner
there, with one worker each (`-j 1`; Ray spreads the tasks over the cores).
Writes `<out>/<name>.ray.csv`.
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile


def count(quadfmu, campaign):
    done = subprocess.run([quadfmu, "sweep", str(campaign), "--count"], capture_output=True, text=True, check=True)
    return int(done.stdout.strip())


def shard(quadfmu, campaign, start, stop):
    """Runs start..stop of the campaign with the native runner; returns its table's lines."""
    with tempfile.TemporaryDirectory() as tmp:
        table = pathlib.Path(tmp) / "shard.csv"
        out = pathlib.Path(tmp) / "out"
        done = subprocess.run(
            [quadfmu, "sweep", str(campaign), "--runs", f"{start}..{stop}", "--table", str(table),
             "--out", str(out), "-j", "1", "--quiet"],
            capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"runs {start}..{stop}: quadfmu exited {done.returncode}: {done.stderr.strip()}")
        return table.read_text().splitlines()


def run(campaign, address=None, shard_size=10, quadfmu="target/release/quadfmu", out="results"):
    """Runs the campaign on Ray; returns the path of the gathered table."""
    import ray

    campaign = pathlib.Path(campaign).resolve()
    quadfmu = str(pathlib.Path(quadfmu).resolve())
    n = count(quadfmu, campaign)
    ray.init(address=address, log_to_driver=False, include_dashboard=False, configure_logging=False)
    try:
        task = ray.remote(num_cpus=1)(shard)
        pending = [task.remote(quadfmu, str(campaign), a, min(a + shard_size, n)) for a in range(0, n, shard_size)]
        tables = ray.get(pending)
    finally:
        ray.shutdown()
    header = tables[0][0]
    rows = [line for t in tables for line in t[1:] if line.strip()]
    rows.sort(key=lambda line: int(line.split(",", 1)[0]))
    if len(rows) != n:
        raise RuntimeError(f"{len(rows)} rows gathered for {n} runs")
    name = _name(campaign)
    path = pathlib.Path(out) / f"{name}.ray.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join([header] + rows) + "\n")
    return path


def _name(campaign):
    import tomllib

    with open(campaign, "rb") as f:
        return tomllib.load(f).get("name") or pathlib.Path(campaign).stem


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("campaign")
    p.add_argument("--address", default=os.environ.get("RAY_ADDRESS"))
    p.add_argument("--shard-size", type=int, default=10)
    p.add_argument("--quadfmu", default="target/release/quadfmu")
    p.add_argument("--out", default="results")
    a = p.parse_args()
    path = run(a.campaign, a.address, a.shard_size, a.quadfmu, a.out)
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
