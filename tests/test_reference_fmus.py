"""The FMI project's Reference FMUs (v0.0.39, tests/fixtures/reference-fmus) in `quadfmu
run`, against fmusim, the FMI project's own importer, and against analytic solutions.

- Co-Simulation: every FMI 2.0 and 3.0 FMU alone with its default experiment, column by
  column equal to fmusim's run (1e-12); through an SSP written by quadfmu-package too.
- Model Exchange, with rk4 and dopri5: the FMUs without states (Feedthrough, Resource,
  Stair: time events) equal to fmusim's, whatever its solver (1e-12); the others against
  the analytic solution (Dahlquist e^-t, StateSpace e^t·u, BouncingBall's bounce times) to
  each solver's accuracy, and against fmusim's CVode to its tolerance.
- Every FMI 3.0 type moved between two Feedthrough instances; arrays set whole and by
  element, connected whole; structural parameters, Clocks and FMI 1.0 refused with their
  reasons.

fmusim is taken from PATH (where CI puts it); the comparisons with it skip, saying so,
where it is not there.
"""

import csv
import math
import pathlib
import re
import shutil
import zipfile

import numpy as np
import pytest

from master_helpers import ROOT, make_ssp, rewrite_member, run

FMUS = ROOT / "tests" / "fixtures" / "reference-fmus"
MODELS = {
    "2.0": ["BouncingBall", "Dahlquist", "Feedthrough", "Resource", "Stair", "VanDerPol"],
    "3.0": ["BouncingBall", "Dahlquist", "Feedthrough", "Resource", "Stair", "StateSpace", "VanDerPol"],
}
CASES = [(v, m) for v, models in MODELS.items() for m in models]
STATELESS = ["Feedthrough", "Resource", "Stair"]


def fmu(version, model):
    return FMUS / version / f"{model}.fmu"


@pytest.fixture(scope="module")
def fmusim():
    found = shutil.which("fmusim")
    if found:
        return pathlib.Path(found)
    pytest.skip("fmusim is not on PATH: the comparisons with the FMI project's importer need it")


def read(path):
    """A CSV as {column: [cell text]}; fmusim's arrays ("1 2 3" in one column `y`) as
    one column per element, `y[1]`, `y[2]`, … (how quadfmu names them); with several
    rows at one time (fmusim records before and after an event), the last."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    last = {}
    for r in body:
        last[float(r[0])] = r
    body = [last[t] for t in sorted(last)]
    columns = {}
    for j, name in enumerate(header):
        cells = [r[j] for r in body]
        if floats(cells) is not None:  # the common case, at numpy's speed
            columns[name] = cells
            continue
        split = [c.split(" ") for c in cells]
        numbers = all(number(part) is not None for s in split for part in s)
        if split and numbers and all(len(s) > 1 for s in split):
            for k in range(len(split[0])):
                columns[f"{name}[{k + 1}]"] = [s[k] for s in split]
        else:
            columns[name] = cells
    return columns


def number(text):
    try:
        return float(text)
    except ValueError:
        return None


def floats(cells):
    """The cells as an array of floats, or None if one is not a number."""
    try:
        return np.array(cells, dtype=float)
    except ValueError:
        return None


def assert_equal_columns(ours, theirs, tolerance, what):
    """Every column of `theirs` in `ours`, row for row: numbers to `tolerance` (relative to
    1 + |value|), Float32 ones as the same float (fmusim prints a float's shortest text,
    quadfmu the double it is), strings and bytes exactly."""
    assert len(ours["time"]) == len(theirs["time"]), f"{what}: rows"
    worst = 0.0
    for name, cells in theirs.items():
        assert name in ours, f"{what}: no column {name} (have {sorted(ours)})"
        x, y = floats(ours[name]), floats(cells)
        if x is not None and y is not None and not name.startswith("Float32"):
            # Numbers only: the same measure as below, at numpy's speed.
            if len(y):
                worst = max(worst, float(np.max(np.abs(x - y) / (1 + np.abs(y)))))
            continue
        for k, (a, b) in enumerate(zip(ours[name], cells)):
            x, y = number(a), number(b)
            if x is None or y is None:
                assert a == b, f"{what}: {name} row {k}: {a!r} vs fmusim's {b!r}"
            elif name.startswith("Float32"):
                assert np.float32(x) == np.float32(y), f"{what}: {name} row {k}: {a} vs {b}"
            else:
                worst = max(worst, abs(x - y) / (1 + abs(y)))
    assert worst <= tolerance, f"{what}: differs from fmusim by {worst:.2e}"
    return worst


def quadfmu(quadfmu_bin, *args):
    done = run(quadfmu_bin, "run", "--quiet", *args)
    assert done.returncode == 0, done.stderr
    return done


def simulate(fmusim, path, out, *args):
    done = run(fmusim, *args, "--output-file", out, path)
    assert done.returncode == 0, done.stdout + done.stderr
    return read(out)


@pytest.mark.parametrize("version,model", CASES)
def test_co_simulation_equals_fmusim(quadfmu_bin, fmusim, tmp_path, version, model):
    """Alone, with the FMU's own default experiment (start, stop, step; Stair ends the run
    at 9 s itself), every output of every FMI 2.0 and 3.0 Reference FMU equals fmusim's."""
    path = fmu(version, model)
    quadfmu(quadfmu_bin, path, "--interface", "cs", "--out", tmp_path / "q.csv")
    theirs = simulate(fmusim, path, tmp_path / "f.csv", "--interface-type", "cs")
    assert_equal_columns(read(tmp_path / "q.csv"), theirs, 1e-12, f"{version} {model} CS")


@pytest.mark.parametrize("version,model", CASES)
def test_a_system_of_one_reference_fmu_runs_as_the_fmu_alone(quadfmu_bin, tmp_path, version, model):
    """quadfmu-package ssp writes what quadfmu run reads, for every type (StateSpace's
    array inputs stated element by element, Feedthrough's binary and enumeration inputs):
    the SSP's run equals the FMU's alone, value for value."""
    path = fmu(version, model)
    ssp = tmp_path / "S.ssp"
    done = run(ROOT / "target" / "release" / "quadfmu-package", "ssp", ssp, "--stop", "2", "--step", "0.01", f"m={path}")
    assert done.returncode == 0, done.stderr
    quadfmu(quadfmu_bin, ssp, "--out", tmp_path / "s.csv")
    quadfmu(quadfmu_bin, path, "--stop", "2", "--step", "0.01", "--out", tmp_path / "q.csv")
    system, alone = read(tmp_path / "s.csv"), read(tmp_path / "q.csv")
    assert {f"m.{n}" for n in alone if n != "time"} == {n for n in system if n != "time"}
    for name, cells in alone.items():
        assert system["time" if name == "time" else f"m.{name}"] == cells, name


@pytest.mark.parametrize("solver", ["rk4", "dopri5"])
@pytest.mark.parametrize("version,model", [c for c in CASES if c[1] in STATELESS])
def test_model_exchange_without_states_equals_fmusim(quadfmu_bin, fmusim, tmp_path, version, model, solver):
    """No states to integrate: the time events (Stair's every second and its end at 9 s),
    feed-through and resources as fmusim has them in Model Exchange, with either solver."""
    path = fmu(version, model)
    quadfmu(quadfmu_bin, path, "--interface", "me", "--solver", solver, "--out", tmp_path / "q.csv")
    theirs = simulate(fmusim, path, tmp_path / "f.csv", "--interface-type", "me", "--solver", "euler")
    assert_equal_columns(read(tmp_path / "q.csv"), theirs, 1e-12, f"{version} {model} ME {solver}")


def me_run(quadfmu_bin, tmp_path, path, solver, *extra):
    out = tmp_path / f"{solver}.csv"
    args = ["--interface", "me", "--solver", solver, "--out", out, *extra]
    if solver == "dopri5":
        args += ["--tolerance", "1e-10"]
    quadfmu(quadfmu_bin, path, *args)
    return {name: [float(c) for c in cells] for name, cells in read(out).items()}


def cvode(fmusim, tmp_path, path):
    theirs = simulate(fmusim, path, tmp_path / "cvode.csv", "--interface-type", "me", "--solver", "cvode",
                      "--tolerance", "1e-8")
    return {name: [float(c) for c in cells] for name, cells in theirs.items()}


def worst(a, b):
    return max(abs(x - y) / (1 + abs(y)) for x, y in zip(a, b))


# Each solver's accuracy here: rk4 in 1 ms sub-steps, dopri5 at relative tolerance 1e-10.
ANALYTIC = {"rk4": 1e-12, "dopri5": 1e-10}


@pytest.mark.parametrize("solver", ["rk4", "dopri5"])
@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_dahlquist_follows_its_exponential(quadfmu_bin, tmp_path, version, solver):
    """x' = -x, x(0) = 1: x = e^-t at every output point (0.1 s apart to 10 s)."""
    ours = me_run(quadfmu_bin, tmp_path, fmu(version, "Dahlquist"), solver)
    exact = [math.exp(-t) for t in ours["time"]]
    assert len(exact) == 101
    assert max(abs(x - e) for x, e in zip(ours["x"], exact)) < ANALYTIC[solver]


@pytest.mark.parametrize("solver", ["rk4", "dopri5"])
def test_state_space_arrays_follow_their_exponential(quadfmu_bin, tmp_path, solver):
    """StateSpace (A = B = C = D = I, x0 = 0, u = (1, 2, 3); every one an array sized by a
    structural parameter): x' = x + u, so y = e^t·u, one column per element."""
    ours = me_run(quadfmu_bin, tmp_path, fmu("3.0", "StateSpace"), solver)
    for i in range(3):
        exact = [(i + 1) * math.exp(t) for t in ours["time"]]
        relative = max(abs(y - e) / e for y, e in zip(ours[f"y[{i + 1}]"], exact))
        assert relative < 10 * ANALYTIC[solver], (i, relative)


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_van_der_pol_agrees_across_solvers(quadfmu_bin, tmp_path, version):
    """No closed form: rk4 and dopri5 agree to 1e-8 over 20 s of the limit cycle."""
    path = fmu(version, "VanDerPol")
    rk4, dopri = me_run(quadfmu_bin, tmp_path, path, "rk4"), me_run(quadfmu_bin, tmp_path, path, "dopri5")
    for name in ("x0", "x1"):
        assert worst(rk4[name], dopri[name]) < 1e-8


G, E, V_MIN = 9.81, 0.7, 0.1


def impact_times():
    """Dropped from 1 m at rest; each bounce keeps 0.7 of the speed, until it would leave
    at less than 0.1 m/s: the times it hits the ground."""
    t = math.sqrt(2 / G)
    v, times = G * t, [t]
    while E * v >= V_MIN:
        v *= E
        t += 2 * v / G
        times.append(t)
    return times


def launches(result):
    """At each point in flight, when the ball last left the ground: from its height h and
    velocity v, the launch speed u = √(v² + 2gh) and the launch u - g·(t - tb) = v."""
    out = []
    for t, h, v in zip(result["time"], result["h"], result["v"]):
        # At rest at last, h may be a denormal above 0 (the FMU's arithmetic).
        if h > 1e-12 or v != 0:
            u = math.sqrt(v * v + 2 * G * h)
            launched = t - (u - v) / G
            # Before the first bounce the drop's own virtual launch is at -√(2/g).
            if launched > 0:
                out.append((t, launched))
    return out


def bounce_errors(result):
    """For each bounce k, the largest difference between its launch time as the points
    after it tell it and the analytic impact time k."""
    impacts = impact_times()
    seen = {}
    for _, tb in launches(result):
        k = min(range(len(impacts)), key=lambda i: abs(impacts[i] - tb))
        seen.setdefault(k, []).append(tb - impacts[k])
    return {k: max(v, key=abs) for k, v in seen.items()}


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_bouncing_ball_bounces_when_it_should(quadfmu_bin, tmp_path, version):
    """The ground is a state event (the event indicator h). dopri5 locates each of the 10
    bounces (the ball rests after the 11th impact) to within 1e-8 s of the analytic time
    (bisection to 1e-10 s); rk4 handles it at the end of the 1 ms sub-step it happens in —
    the first bounce up to 1 ms late, each later one launched a little faster and so later
    still (under 2^k ms for bounce k ≤ 4)."""
    path = fmu(version, "BouncingBall")
    assert len(impact_times()) == 11
    dopri = bounce_errors(me_run(quadfmu_bin, tmp_path, path, "dopri5"))
    # Launched at each of the first 10 impacts; after the 11th it is too slow and rests.
    assert sorted(dopri) == list(range(10)), sorted(dopri)
    assert max(abs(e) for e in dopri.values()) < 1e-8, dopri
    rk4 = bounce_errors(me_run(quadfmu_bin, tmp_path, path, "rk4"))
    assert 0 <= rk4[0] < 1e-3, rk4[0]
    for k in range(1, 5):
        assert 0 < rk4[k] < 1e-3 * 2**k, (k, rk4[k])


@pytest.mark.parametrize("version,model", [c for c in CASES if c[1] not in STATELESS])
def test_model_exchange_agrees_with_cvode(quadfmu_bin, fmusim, tmp_path, version, model):
    """dopri5 (1e-10) against fmusim's CVode at tolerance 1e-8, which is good to about
    1e-7 here: within 1e-5 (relative to 1 + |value|) at every output point, and
    BouncingBall's bounces within 1e-5 s."""
    path = fmu(version, model)
    ours = me_run(quadfmu_bin, tmp_path, path, "dopri5")
    theirs = cvode(fmusim, tmp_path, path)
    if model == "BouncingBall":
        a, b = bounce_errors(ours), bounce_errors(theirs)
        assert sorted(a) == sorted(b)
        assert max(abs(a[k] - b[k]) for k in a) < 1e-5
        return
    # fmusim records the event instants too: compare at the output points.
    at = {t: k for k, t in enumerate(theirs["time"])}
    rows = [at[min(at, key=lambda s: abs(s - t))] for t in ours["time"]]
    assert all(abs(theirs["time"][k] - t) < 1e-9 for k, t in zip(rows, ours["time"]))
    for name in theirs:
        assert worst(ours[name], [theirs[name][k] for k in rows]) < 1e-5, name


def test_resource_reads_its_file_in_both_interfaces(quadfmu_bin, tmp_path):
    """Resource's output is the first byte of resources/y.txt ('a', 97): the FMI 3.0 one
    appends the file name to its resource path, which rust-fmi gives without the trailing
    separator the standard asks for (the master links the files beside it)."""
    for version in ("2.0", "3.0"):
        for interface in ("cs", "me"):
            out = tmp_path / f"{version}{interface}.csv"
            quadfmu(quadfmu_bin, fmu(version, "Resource"), "--interface", interface, "--out", out)
            assert set(read(out)["y"]) == {"97.0"}, (version, interface)


FEEDTHROUGH = {
    "Float32": "0.1",
    "Float64": "-1e300",
    "Int8": "-128",
    "UInt8": "255",
    "Int16": "-32768",
    "UInt16": "65535",
    "Int32": "-2147483648",
    "UInt32": "4294967295",
    "Int64": "-9223372036854775808",
    "UInt64": "18446744073709551615",
    "Boolean": "true",
    # fmusim writes strings in quotes without doubling those inside: none here.
    "String": "a string, with a comma",
    "Binary": "00ff10",
    "Enumeration": "2",
}


def feedthrough_inputs(name):
    return {"Float32": "Float32_continuous", "Float64": "Float64_continuous"}.get(name, name) + "_input"


def feedthrough_outputs(name):
    return {"Float32": "Float32_continuous", "Float64": "Float64_continuous"}.get(name, name) + "_output"


def test_every_fmi3_type_with_its_own_getter_and_setter(quadfmu_bin, fmusim, tmp_path):
    """Feedthrough's inputs set to their types' extremes come out as fmusim has them
    (Float32 rounded to a float, the 64-bit integers exact, the string quoted, the bytes in
    hexadecimal)."""
    path = fmu("3.0", "Feedthrough")
    sets, starts = [], []
    for ty, value in FEEDTHROUGH.items():
        sets += ["--set", f"{feedthrough_inputs(ty)}={value}"]
        starts += ["--start-value", feedthrough_inputs(ty), value]
    quadfmu(quadfmu_bin, path, "--out", tmp_path / "q.csv", *sets)
    theirs = simulate(fmusim, path, tmp_path / "f.csv", "--interface-type", "cs", *starts)
    ours = read(tmp_path / "q.csv")
    assert_equal_columns(ours, theirs, 1e-15, "Feedthrough's extremes")
    assert ours["UInt64_output"][0] == "18446744073709551615"
    assert ours["Binary_output"][0] == "00ff10"
    assert float(ours["Float32_continuous_output"][0]) == 0.10000000149011612


def test_a_float32_beyond_its_range_is_refused_not_made_infinite(quadfmu_bin, tmp_path):
    """1e39 as a Float32 is inf: the set is refused with the range (it was set as inf);
    3e38 is a Float32 and is set."""
    path = fmu("3.0", "Feedthrough")
    done = run(quadfmu_bin, "run", path, "--set", "Float32_continuous_input=1e39", "--out", tmp_path / "x.csv")
    assert done.returncode == 1 and "is outside the range of Float32 (±3.4028235e38)" in done.stderr, done.stderr
    quadfmu(quadfmu_bin, path, "--set", "Float32_continuous_input=3e38", "--stop", "0.1", "--out", tmp_path / "q.csv")
    assert float(read(tmp_path / "q.csv")["Float32_continuous_output"][0]) == pytest.approx(3e38, rel=1e-7)


def test_every_fmi3_type_moves_between_fmus(quadfmu_bin, tmp_path):
    """Two Feedthroughs, a's outputs connected to b's inputs of the same type: b's outputs
    are the values set on a's inputs, through two FMUs and a connection each."""
    path = fmu("3.0", "Feedthrough")
    ssp = make_ssp(tmp_path / "two.ssp", a=path, b=path)
    wires = "".join(
        f'<ssd:Connection startElement="a" startConnector="{feedthrough_outputs(ty)}" '
        f'endElement="b" endConnector="{feedthrough_inputs(ty)}"/>'
        for ty in FEEDTHROUGH
    )
    wired = rewrite_member(
        ssp, tmp_path / "wired.ssp", "SystemStructure.ssd",
        lambda text: text.replace("    </ssd:Elements>\n", f"    </ssd:Elements>\n    <ssd:Connections>{wires}</ssd:Connections>\n"),
    )
    sets = []
    for ty, value in FEEDTHROUGH.items():
        sets += ["--set", f"a.{feedthrough_inputs(ty)}={value}"]
    quadfmu(quadfmu_bin, wired, "--stop", "0.1", "--step", "0.05", "--out", tmp_path / "q.csv", *sets)
    ours = read(tmp_path / "q.csv")
    for ty in FEEDTHROUGH:
        a, b = ours[f"a.{feedthrough_outputs(ty)}"], ours[f"b.{feedthrough_outputs(ty)}"]
        assert a == b, (ty, a, b)
    assert ours["b.Int64_output"][0] == FEEDTHROUGH["Int64"]
    quoted = 'say "hi", twice'
    quadfmu(quadfmu_bin, wired, "--stop", "0.1", "--step", "0.05", "--out", tmp_path / "s.csv",
            "--set", f"a.String_input={quoted}")
    assert read(tmp_path / "s.csv")["b.String_output"] == [quoted] * 3


def test_array_values_are_set_whole_or_by_element(quadfmu_bin, fmusim, tmp_path):
    """`--set 'u=4 5 6'` sets an array in row-major order (fmusim's `--start-value u "4 5 6"`
    alike), `--set u[2]=7` one element (the others keep theirs); a structural parameter,
    a wrong count and an unknown element are refused as usage errors (exit 2), before the FMU
    is loaded."""
    path = fmu("3.0", "StateSpace")
    quadfmu(quadfmu_bin, path, "--set", "u=4 5 6", "--set", "x0=1 0 -1", "--out", tmp_path / "q.csv")
    theirs = simulate(fmusim, path, tmp_path / "f.csv", "--interface-type", "cs",
                      "--start-value", "u", "4 5 6", "--start-value", "x0", "1 0 -1")
    assert_equal_columns(read(tmp_path / "q.csv"), theirs, 1e-12, "StateSpace set whole")
    quadfmu(quadfmu_bin, path, "--set", "u[2]=7", "--stop", "0.1", "--step", "0.1", "--out", tmp_path / "e.csv")
    assert [read(tmp_path / "e.csv")[f"y[{i}]"][0] for i in (1, 2, 3)] == ["1.0", "7.0", "3.0"]
    for bad, why in [
        ("n=2", "StateSpace.n is a structural parameter; this master keeps structural parameters"),
        ("u=1 2", "the array has 3 elements, the value gives 2"),
        ("u[4]=1", "has no variable u[4]"),
    ]:
        done = run(quadfmu_bin, "run", path, "--set", bad, "--out", tmp_path / "x.csv")
        assert done.returncode == 2 and why in done.stderr, done.stderr


def test_a_system_sets_a_components_array_whole_and_a_campaign_by_element(quadfmu_bin, tmp_path):
    """In a system, `--set 'a.u=4 5 6'` sets component a's array (the check once knew only
    scalars and refused it); the count is checked, and a campaign, which varies numbers,
    takes an array's elements, refusing the whole."""
    path = fmu("3.0", "StateSpace")
    ssp = make_ssp(tmp_path / "two.ssp", a=path, b=path)
    quadfmu(quadfmu_bin, ssp, "--set", "a.u=4 5 6", "--stop", "0.1", "--out", tmp_path / "s.csv")
    first = {k: v[0] for k, v in read(tmp_path / "s.csv").items()}
    assert [first[f"a.y[{i}]"] for i in (1, 2, 3)] == ["4.0", "5.0", "6.0"]
    assert [first[f"b.y[{i}]"] for i in (1, 2, 3)] == ["1.0", "2.0", "3.0"]
    done = run(quadfmu_bin, "run", ssp, "--set", "a.u=4 5", "--out", tmp_path / "x.csv")
    assert done.returncode == 2 and "a.u: the array has 3 elements, the value gives 2" in done.stderr
    campaign = tmp_path / "c.toml"
    campaign.write_text('system = "two.ssp"\n[grid]\n"a.u" = [1.0, 2.0]\n')
    done = run(quadfmu_bin, "sweep", campaign, "--quiet", "--out", tmp_path / "sweep")
    assert done.returncode == 2 and "u is an array; a campaign varies its elements one by one (u[1], …)" \
        in done.stderr, done.stderr
    campaign.write_text('system = "two.ssp"\n[set]\n"a.u" = "4 5 6"\n[grid]\n"a.u[1]" = [1.0, 2.0]\n')
    done = run(quadfmu_bin, "sweep", campaign, "--quiet", "--out", tmp_path / "sweep")
    assert done.returncode == 0, done.stderr


def test_arrays_connect_whole(quadfmu_bin, tmp_path):
    """A connection between two arrays of the same size is one per element, in order: b's
    input u is a's output y at every point (a: u = (1, 2, 3), so y(0) = u)."""
    path = fmu("3.0", "StateSpace")
    ssp = make_ssp(tmp_path / "two.ssp", a=path, b=path)

    def whole(text):
        # The components declare the arrays as connectors (not their elements), and
        # connect them by those names.
        for name, kind in (("u", "input"), ("y", "output")):
            text = text.replace(f'<ssd:Connector name="{name}[1]" kind="{kind}"><ssc:Real/></ssd:Connector>',
                                f'<ssd:Connector name="{name}" kind="{kind}"/>')
            text = re.sub(rf'\s*<ssd:Connector name="{name}\[[23]\]"[^\n]*</ssd:Connector>', "", text)
        return text.replace(
            "    </ssd:Elements>\n",
            '    </ssd:Elements>\n    <ssd:Connections><ssd:Connection startElement="a" startConnector="y" '
            'endElement="b" endConnector="u"/></ssd:Connections>\n',
        )

    wired = rewrite_member(ssp, tmp_path / "wired.ssp", "SystemStructure.ssd", whole)
    quadfmu(quadfmu_bin, wired, "--stop", "1", "--step", "0.1", "--all-variables", "--out", tmp_path / "q.csv")
    ours = read(tmp_path / "q.csv")
    for i in (1, 2, 3):
        assert ours[f"b.u[{i}]"] == ours[f"a.y[{i}]"]
    assert [ours[f"b.y[{i}]"][0] for i in (1, 2, 3)] == ["1.0", "2.0", "3.0"]


def test_every_variable_is_recorded_on_request(quadfmu_bin, fmusim, tmp_path):
    """--all-variables records the locals and parameters too, each equal to fmusim's
    --output-variable of it."""
    path = fmu("3.0", "BouncingBall")
    quadfmu(quadfmu_bin, path, "--all-variables", "--out", tmp_path / "q.csv")
    ours = read(tmp_path / "q.csv")
    names = ["h", "der(h)", "v", "der(v)", "g", "e", "v_min"]
    assert sorted(ours) == sorted(["time", *names])
    wanted = [a for n in names for a in ("--output-variable", n)]
    theirs = simulate(fmusim, path, tmp_path / "f.csv", "--interface-type", "cs", *wanted)
    assert_equal_columns(ours, theirs, 1e-12, "every variable")


def test_clocks_are_refused_with_the_reason(quadfmu_bin, tmp_path):
    path = fmu("3.0", "Clocks")
    done = run(quadfmu_bin, "run", path, "--out", tmp_path / "c.csv")
    assert done.returncode == 1
    assert "inClock1 is a Clock; this master does not run FMI 3.0 Clocks or clocked variables" in done.stderr
    done = run(ROOT / "target" / "release" / "quadfmu-package", "ssp", tmp_path / "c.ssp", f"m={path}")
    assert done.returncode != 0 and "SSP 1.0 has no connectors for clocks" in done.stderr


@pytest.mark.parametrize("kind", ["cs", "me"])
def test_fmi1_fmus_are_refused_with_the_reason(quadfmu_bin, tmp_path, kind):
    """FMI 1.0 is not supported: alone, or inside a system (an SSP whose FMU is swapped for
    an FMI 1.0 one), the message names the FMU and says which versions are."""
    path = FMUS / "1.0" / kind / "Dahlquist.fmu"
    done = run(quadfmu_bin, "run", path, "--out", tmp_path / "d.csv")
    assert done.returncode == 1
    assert 'fmiVersion="1.0": FMI 1.0 is not supported (FMI 2.0 and 3.0 are)' in done.stderr
    ssp = make_ssp(tmp_path / "d.ssp", m=fmu("2.0", "Dahlquist"))
    swapped = tmp_path / "swapped.ssp"
    with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(swapped, "w") as dst:
        for item in src.infolist():
            data = path.read_bytes() if item.filename == "resources/Dahlquist.fmu" else src.read(item.filename)
            dst.writestr(item, data)
    done = run(quadfmu_bin, "run", swapped, "--out", tmp_path / "d.csv")
    assert done.returncode == 1
    assert "m (" in done.stderr and "resources/Dahlquist.fmu): modelDescription.xml: fmiVersion=\"1.0\"" in done.stderr


def test_an_fmu_alone_is_named_after_its_model(quadfmu_bin, tmp_path):
    """Alone, the results go to results/<model>.csv, the columns named by variable; the
    options that belong to systems (--plant) or to an FMU alone (--interface) are usage
    errors elsewhere (exit 2); an interface the FMU does not have is refused, a usage error
    too."""
    path = fmu("3.0", "Dahlquist")
    done = run(quadfmu_bin, "run", path, "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "results" / "Dahlquist.csv").read_text().startswith("time,x\n")
    done = run(quadfmu_bin, "run", path, "--plant", path, cwd=tmp_path)
    assert done.returncode == 2 and "an FMU run alone has none to replace" in done.stderr
    ssp = make_ssp(tmp_path / "d.ssp", m=path)
    done = run(quadfmu_bin, "run", ssp, "--interface", "me", cwd=tmp_path)
    assert done.returncode == 2 and "--interface chooses how an FMU run alone is instantiated" in done.stderr
    done = run(quadfmu_bin, "run", ssp, "--set", "x=2", cwd=tmp_path)
    assert done.returncode == 2 and "expected INSTANCE.VARIABLE=VALUE" in done.stderr
    done = run(quadfmu_bin, "run", fmu("3.0", "Clocks"), "--interface", "me", cwd=tmp_path)
    assert done.returncode == 2 and "--interface me: " in done.stderr and "has no <ModelExchange>" in done.stderr
