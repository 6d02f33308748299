"""Helpers for the tests that drive the `quadfmu` binary: run it, read its CSV, make SSPs."""

import contextlib
import io
import pathlib
import signal
import subprocess
import sys
import zipfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "target" / "release" / "quadfmu-package"


def run(binary, *args, cwd=None, env=None):
    return subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True, cwd=cwd, env=env)


@contextlib.contextmanager
def started(binary, *args, cwd=None, env=None):
    """`binary args` running in the background, killed on the way out whatever happened."""
    process = subprocess.Popen([str(binary), *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, cwd=cwd, env=env)
    try:
        yield process
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGKILL)
        process.communicate()


def read_csv(path):
    """Each column of a results CSV as a float array, by its header name as
    `np.genfromtxt(names=True, deletechars="")` gives it. The numbers are parsed by
    `np.loadtxt` (C, correctly rounded like genfromtxt's `float()`; about five times
    quicker on the World systems' CSVs of hundreds of columns); a file it cannot read
    (an empty field, a word) is read by genfromtxt whole, as before."""
    with open(path) as f:
        header, first = f.readline(), f.readline()
    data = None
    if header and first.strip() and not header.startswith("#"):
        names = np.genfromtxt(io.StringIO(header + first), delimiter=",", names=True, deletechars="",
                              dtype=float).dtype.names
        try:
            data = np.loadtxt(path, delimiter=",", skiprows=1, dtype=float, ndmin=2)
        except ValueError:
            pass
    if data is None or data.shape[1] != len(names):
        data = np.genfromtxt(path, delimiter=",", names=True, deletechars="", dtype=float)
        return {name: np.atleast_1d(data[name]) for name in data.dtype.names}
    return {name: data[:, i] for i, name in enumerate(names)}


def make_ssp(out, **components):
    args = [PACKAGE, "ssp", out] + [f"{name}={path}" for name, path in components.items()]
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return out


def rewrite_member(archive, out, member, edit):
    """A copy of the zip `archive` at `out` with `member`'s text replaced by `edit(text)`."""
    with zipfile.ZipFile(archive) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == member:
                data = edit(data.decode()).encode()
            dst.writestr(item, data)
    return out


def build_pythonfmu(script, where):
    """The FMU pythonfmu builds from `tests/third_party/<script>` in the folder `where`."""
    source = where / script
    source.write_text((ROOT / "tests" / "third_party" / script).read_text())
    done = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(source), "-d", str(where)],
                          capture_output=True, text=True, cwd=where)
    assert done.returncode == 0, done.stderr
    return where / (source.stem + ".fmu")
