"""{{NAME}} flies the seed circle (x = cos t, y = sin t, z = 1 m, 10 s) in `quadfmu
compare`: build the FMU with pythonfmu, fly it, check the RMS errors over 3-10 s."""

import csv
import os
import pathlib
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
QUADFMU = os.environ.get("QUADFMU", "{{QUADFMU_BIN}}")


def test_flies_the_seed_circle(tmp_path):
    built = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", HERE / "{{NAME}}.py", "-d", tmp_path],
                           capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
    # The FMU runs in this Python (quadfmu loads the libpython of the python3 on PATH).
    env = dict(os.environ, PATH=f"{pathlib.Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    done = subprocess.run([QUADFMU, "compare", "--controllers", "none", "--controller", tmp_path / "{{NAME}}.fmu",
                           "--trajectories", "circle", "--conditions", "nominal", "--out", tmp_path, "--quiet"],
                          capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    (row,) = csv.DictReader(open(tmp_path / "compare.csv"))
    assert row["error"] == "", row["error"]
    # The seed's Table 3 has 0.032, 0.028, 0.008 m; tighten these as your law improves.
    for axis in "xyz":
        assert float(row[f"rms_{axis}"]) < 0.05, row
