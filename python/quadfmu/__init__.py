"""quadfmu from Python: the FMUs and SSP systems, the native master, a Gymnasium environment.

>>> import quadfmu
>>> df = quadfmu.run()                       # the seed's scenario: 10 s of the circle
>>> df.attrs["metrics"]["rms_x"]             # its tracking metrics
>>> quadfmu.fmu("Quadrotor")                 # the packaged FMU (FMI 2.0; fmi=3 for 3.0)

`run`, `sweep` and `compare` are `quadfmu run`, `quadfmu sweep` and `quadfmu compare` in
the process: the same library calls, the same numbers, the GIL released while they run,
Ctrl-C stops them (KeyboardInterrupt). Errors are `QuadfmuError` (a failed run) and
`UsageError` (what was asked cannot be run), with the master's message. docs/python.md.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from . import _native
from ._native import QuadfmuError, UsageError

__all__ = [
    "QuadfmuError",
    "UsageError",
    "fmu",
    "ssp",
    "models",
    "systems",
    "run",
    "sweep",
    "compare",
]
__version__ = _native.__version__

_HERE = Path(__file__).resolve().parent
_DIRS = {2: _HERE / "fmi2", 3: _HERE / "fmi3"}


def _dir(fmi: int) -> Path:
    if fmi not in _DIRS:
        raise UsageError(f"fmi={fmi!r}: the FMUs are FMI 2 or FMI 3")
    d = _DIRS[fmi]
    if not d.is_dir():
        raise QuadfmuError(
            f"{d}: this installation has no FMUs (the package was built before `make fmus`)"
        )
    return d


def models(fmi: int = 2) -> list[str]:
    """The packaged FMUs' model names (Quadrotor, CascadedPid, …)."""
    return sorted(p.stem for p in _dir(fmi).glob("*.fmu"))


def systems(fmi: int = 2) -> list[str]:
    """The packaged SSP systems (CircleTracking, FormationWorldAvoid, …)."""
    return sorted(p.stem for p in _dir(fmi).glob("*.ssp"))


def fmu(name: str, fmi: int = 2) -> str:
    """The path of the packaged FMU `name` (FMI 2.0, or 3.0 with fmi=3)."""
    path = _dir(fmi) / f"{name}.fmu"
    if not path.is_file():
        raise UsageError(f"no FMU {name!r}; the package has {', '.join(models(fmi))}")
    return str(path)


def ssp(name: str = "CircleTracking", fmi: int = 2) -> str:
    """The path of the packaged SSP system `name` (FMI 2.0 FMUs, or 3.0 with fmi=3)."""
    path = _dir(fmi) / f"{name}.ssp"
    if not path.is_file():
        raise UsageError(f"no system {name!r}; the package has {', '.join(systems(fmi))}")
    return str(path)


def _text(value) -> str:
    """A start value as the command line takes it."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (list, tuple, np.ndarray)):
        return " ".join(_text(v) for v in value)
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def _sets(values: Mapping[str, object] | None) -> list[str]:
    # `--flag=value`: a value may begin with `-`.
    return [f"--set={name}={_text(value)}" for name, value in (values or {}).items()]


def _table(path: str) -> pd.DataFrame:
    """A result table as the command wrote it: numbers as numbers (a failed run's empty
    cells as NaN), the text columns with "" where empty."""
    df = pd.read_csv(path)
    for c in df.columns:
        if not pd.api.types.is_numeric_dtype(df[c]):
            df[c] = df[c].fillna("")
    return df


def _system(system) -> str:
    """A path, or the name of a packaged system."""
    if system is None:
        return ssp("CircleTracking")
    text = os.fspath(system)
    if not text.endswith((".ssp", ".fmu")) and not os.path.exists(text):
        return ssp(text)
    return text


_KINDS = {
    "real": None,
    "integer": "int64",
    "boolean": "bool",
}


def _frame(names, kinds, data: bytes, texts, extras: str) -> pd.DataFrame:
    width = len(names) + 1
    table = np.frombuffer(data, dtype=np.float64).reshape(-1, width)
    columns: dict[str, object] = {"time": table[:, 0].copy()}
    strings = dict(texts)
    for j, (name, kind) in enumerate(zip(names, kinds)):
        col = table[:, j + 1]
        if kind in ("string", "binary"):
            columns[name] = np.array(strings[j], dtype=object)
        elif kind == "int64":
            columns[name] = col.view(np.int64).copy()
        elif kind == "uint64":
            columns[name] = col.view(np.uint64).copy()
        elif _KINDS.get(kind):
            columns[name] = col.astype(_KINDS[kind])
        else:
            columns[name] = col.copy()
    df = pd.DataFrame(columns)
    df.attrs.update(json.loads(extras))
    return df


def run(
    system=None,
    *,
    set: Mapping[str, object] | None = None,
    start: float | None = None,
    stop: float | None = None,
    step: float | None = None,
    record: Sequence[str] | str | None = None,
    output_interval: float | None = None,
    algorithm: str | None = None,
    plant=None,
    controller=None,
    interface: str | None = None,
    solver: str | None = None,
    tolerance: float | None = None,
    loop_tolerance: float | None = None,
    loop_iterations: int | None = None,
    all_variables: bool = False,
    stop_on_crash: bool = False,
    strict: bool = False,
    force: bool = False,
    out=None,
) -> pd.DataFrame:
    """Runs a system (an SSP, one FMU, or a packaged system's name; by default the seed's
    scenario) as `quadfmu run` does: a DataFrame of `time` and every recorded output
    (`instance.variable`). `df.attrs` holds the rest: `metrics` (the seed's Table 3
    metrics of the vehicle), `vehicles` (each vehicle's), `report` (the table the command
    prints), `worlds` (collisions, clearances), `swarms`, `warnings`, `notes`, `wall_s`.
    `out` also writes the results file the command would (.csv or .parquet). Results
    beyond 4 GB in memory are refused unless `force=True`."""
    if algorithm is not None:
        algorithm = algorithm.replace("_", "-")
    args: list[str] = []
    for flag, value in [
        ("--start", start),
        ("--stop", stop),
        ("--step", step),
        ("--output-interval", output_interval),
        ("--algorithm", algorithm),
        ("--plant", plant),
        ("--controller", controller),
        ("--interface", interface),
        ("--solver", solver),
        ("--tolerance", tolerance),
        ("--loop-tolerance", loop_tolerance),
        ("--loop-iterations", loop_iterations),
        ("--out", out),
    ]:
        if value is not None:
            args.append(f"{flag}={_text(os.fspath(value) if isinstance(value, os.PathLike) else value)}")
    if isinstance(record, str):
        record = [record]
    args += [f"--record={pattern}" for pattern in record or []]
    args += _sets(set)
    for flag, on in [
        ("--all-variables", all_variables),
        ("--stop-on-crash", stop_on_crash),
        ("--strict", strict),
        ("--force", force),
    ]:
        if on:
            args.append(flag)
    # The system last, after `--`: a path may begin with `-`.
    return _frame(*_native.run([*args, "--", _system(system)]))


def sweep(campaign, *, out="results", workers: int | None = None, force: bool = False) -> pd.DataFrame:
    """Runs a campaign (a TOML file, docs/sweep.md) as `quadfmu sweep` does, writing the
    same table, summary and plots into `out`: the result table, one row per run.
    `df.attrs` holds the files written and the counts. An interrupted campaign resumes
    where it stopped when called again."""
    report = json.loads(
        _native.sweep(os.fspath(campaign), os.fspath(out), ssp("CircleTracking"), workers, force)
    )
    table = next(f for f in report["files"] if f.endswith(".csv"))
    df = _table(table)
    df.attrs.update(report)
    return df


def compare(
    *,
    controllers: str | Iterable[str] = "all",
    trajectories: str | Iterable[str] = "circle,figure_eight,waypoints,step",
    conditions: str | Iterable[str] = "nominal,mass+30%,motor-lag-40ms",
    controller: Sequence | None = None,
    set: Mapping[str, object] | None = None,
    world=None,
    avoid: bool = False,
    stop: float = 10.0,
    step: float = 1e-3,
    fmus=None,
    out="results",
) -> pd.DataFrame:
    """Flies every controller on every trajectory under every plant condition as `quadfmu
    compare` does, writing compare.md, compare.csv and the plots into `out`: the table,
    one row per run. `df.attrs["tables"]` is the text the command prints."""

    def joined(x) -> str:
        return x if isinstance(x, str) else ",".join(x)

    args = [
        f"--controllers={joined(controllers)}",
        f"--trajectories={joined(trajectories)}",
        f"--conditions={joined(conditions)}",
        f"--stop={_text(stop)}",
        f"--step={_text(step)}",
        f"--fmus={os.fspath(fmus) if fmus is not None else _dir(2)}",
        f"--out={os.fspath(out)}",
        "--quiet",
    ]
    if isinstance(controller, (str, os.PathLike)):
        controller = [controller]
    args += [f"--controller={os.fspath(c)}" for c in controller or []]
    if world is not None:
        args.append(f"--world={os.fspath(world)}")
    if avoid:
        args.append("--avoid")
    args += _sets(set)
    report = json.loads(_native.compare(args))
    table = next(f for f in report["files"] if f.endswith("compare.csv"))
    df = _table(table)
    df.attrs.update(report)
    return df
