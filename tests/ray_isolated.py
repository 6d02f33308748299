"""Runs a campaign on a Ray head started here, on 127.0.0.1, and stops it. The test runs
this inside a network namespace of its own (`unshare -n`) whose only interface is the
loopback: Ray's services listen on every interface they see, so there they can listen
on 127.0.0.1 only.

    python tests/ray_isolated.py CAMPAIGN QUADFMU OUT_DIR
"""

import os
import pathlib
import shutil
import socket
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from evaluation import ray_sweep  # noqa: E402


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main(campaign, quadfmu, out):
    ray = pathlib.Path(sys.executable).parent / "ray"
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    # Ray's socket paths must stay under 108 bytes: a short folder of its own.
    temp = tempfile.mkdtemp(prefix="ray", dir="/tmp")
    port = free_port()
    try:
        start = subprocess.run([str(ray), "start", "--head", "--node-ip-address=127.0.0.1", f"--port={port}",
                                "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats",
                                f"--temp-dir={temp}"], capture_output=True, text=True, env=env)
        if start.returncode != 0:
            raise RuntimeError(start.stderr + start.stdout)
        path = ray_sweep.run(campaign, address=f"127.0.0.1:{port}", shard_size=20, quadfmu=quadfmu, out=out)
        print(path)
    finally:
        subprocess.run([str(ray), "stop", "--force"], capture_output=True, env=env)
        shutil.rmtree(temp, ignore_errors=True)


if __name__ == "__main__":
    main(*sys.argv[1:4])
