"""Ordering by the variable-level dependency graph and algebraic loops, with a third-party
FMU (pythonfmu) in systems written by hand: `Affine`, y1 = a·u1 + b (feed-through from u1
only), y2 = u2 held over each step (no feed-through)."""

import numpy as np
import pytest

from master_helpers import build_pythonfmu, read_csv, rewrite_member, run


@pytest.fixture(scope="module")
def affine(tmp_path_factory):
    where = tmp_path_factory.mktemp("affine")
    built = build_pythonfmu("Affine.py", where)
    # pythonfmu declares no dependencies (every output on every input); say what the
    # model does: y1 (index 5) on u1 (index 1), y2 (index 6) on nothing.
    def exact(xml):
        edited = xml.replace('<Unknown index="5"/>', '<Unknown index="5" dependencies="1"/>')
        edited = edited.replace('<Unknown index="6"/>', '<Unknown index="6" dependencies=""/>')
        assert edited.count("dependencies=") == 2, xml
        return edited
    return rewrite_member(built, where / "AffineExact.fmu", "modelDescription.xml", exact)


def system(path, fmu, names, connections, parameters=None):
    """An SSP of Affine components `names` with `connections` (a, y, b, u) and parameter
    values {component: {name: value}}, written by hand."""
    import zipfile

    connectors = "".join(
        f'<ssd:Connector name="{n}" kind="{k}"><ssc:Real/></ssd:Connector>'
        for n, k in (("u1", "input"), ("u2", "input"), ("a", "parameter"), ("b", "parameter"),
                     ("y1", "output"), ("y2", "output")))
    def bindings(name):
        values = (parameters or {}).get(name)
        if not values:
            return ""
        entries = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v}"/></ssv:Parameter>' for k, v in values.items())
        return ('<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
                f'<ssv:ParameterSet version="1.0" name="{name}"><ssv:Parameters>{entries}</ssv:Parameters>'
                '</ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>')
    elements = "".join(
        f'<ssd:Component name="{n}" type="application/x-fmu-sharedlibrary" source="resources/Affine.fmu">'
        f'<ssd:Connectors>{connectors}</ssd:Connectors>{bindings(n)}</ssd:Component>' for n in names)
    wires = "".join(f'<ssd:Connection startElement="{a}" startConnector="{y}" endElement="{b}" endConnector="{u}"/>'
                    for a, y, b, u in connections)
    ssd = ('<?xml version="1.0" encoding="UTF-8"?>'
           '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
           'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
           'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="Loops">'
           f'<ssd:System name="Loops"><ssd:Elements>{elements}</ssd:Elements>'
           f'<ssd:Connections>{wires}</ssd:Connections></ssd:System>'
           '<ssd:DefaultExperiment startTime="0" stopTime="0.05"/></ssd:SystemStructureDescription>')
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.write(fmu, "resources/Affine.fmu")
    return path


def fly(quadfmu_bin, ssp, tmp_path, *more):
    out = tmp_path / "r.csv"
    done = run(quadfmu_bin, "run", ssp, "--out", out, "--step", "0.01", *more)
    return done, (read_csv(out) if done.returncode == 0 else None)


def test_an_acyclic_system_with_feed_through_both_ways_is_ordered_by_variable(quadfmu_bin, affine, tmp_path):
    """A feeds B and B feeds A, but through different variables: no loop. Judged per FMU,
    it would be one."""
    ssp = system(tmp_path / "Acyclic.ssp", affine, ["A", "B"],
                 [("B", "y2", "A", "u1"), ("A", "y1", "B", "u1"), ("B", "y1", "A", "u2"), ("A", "y2", "B", "u2")],
                 {"A": {"a": 0.5, "b": 1.0}, "B": {"a": -2.0, "b": 3.0}})
    done, csv = fly(quadfmu_bin, ssp, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "loop" not in done.stdout + done.stderr
    # At every communication point the feed-through holds without a step of delay.
    assert np.array_equal(csv["A.y1"], 0.5 * csv["B.y2"] + 1.0)
    assert np.array_equal(csv["B.y1"], -2.0 * csv["A.y1"] + 3.0)
    # And the held values follow: B.y2 = A.y2 of the step before, A.y2 = B.y1 of the step before.
    assert np.array_equal(csv["A.y2"][1:], csv["B.y1"][:-1])
    assert np.array_equal(csv["B.y2"][1:], csv["A.y2"][:-1])
    assert len(set(csv["B.y1"])) > 1  # it does something


def loop_values(a_a, b_a, a_b, b_b):
    """The solution of y_A = a_A·y_B + b_A, y_B = a_B·y_A + b_B."""
    y_a = (a_a * b_b + b_a) / (1 - a_a * a_b)
    return y_a, a_b * y_a + b_b


@pytest.mark.parametrize("algorithm", ["jacobi-feedthrough", "gauss-seidel"])
def test_an_algebraic_loop_is_solved_at_initialization_and_every_point(quadfmu_bin, affine, tmp_path, algorithm):
    ssp = system(tmp_path / "Loop.ssp", affine, ["A", "B"],
                 [("A", "y1", "B", "u1"), ("B", "y1", "A", "u1"), ("A", "y2", "B", "u2"), ("B", "y2", "A", "u2")],
                 {"A": {"a": 0.5, "b": 1.0}, "B": {"a": -0.4, "b": 2.0}})
    done, csv = fly(quadfmu_bin, ssp, tmp_path, "--algorithm", algorithm)
    assert done.returncode == 0, done.stderr
    assert "algebraic loop" in done.stderr and "A.y1" in done.stderr and "B.y1" in done.stderr, done.stderr
    y_a, y_b = loop_values(0.5, 1.0, -0.4, 2.0)
    assert np.allclose(csv["A.y1"], y_a, rtol=1e-9, atol=0) and np.allclose(csv["B.y1"], y_b, rtol=1e-9, atol=0)
    assert csv["time"][0] == 0.0  # including the values initialization gives


def test_a_loop_that_does_not_converge_is_refused(quadfmu_bin, affine, tmp_path):
    ssp = system(tmp_path / "Diverging.ssp", affine, ["A", "B"],
                 [("A", "y1", "B", "u1"), ("B", "y1", "A", "u1"), ("A", "y2", "B", "u2"), ("B", "y2", "A", "u2")],
                 {"A": {"a": 2.0, "b": 1.0}, "B": {"a": -1.0, "b": 0.0}})
    done, _ = fly(quadfmu_bin, ssp, tmp_path, "--loop-iterations", "30")
    assert done.returncode == 1
    last = done.stderr.strip().splitlines()[-1]
    assert "did not converge" in last and "30" in last, done.stderr


def test_a_self_loop_is_a_loop(quadfmu_bin, affine, tmp_path):
    """A.y1 back into A.u1: y = a·y + b, so y = b / (1 − a)."""
    ssp = system(tmp_path / "Self.ssp", affine, ["A"], [("A", "y1", "A", "u1"), ("A", "y2", "A", "u2")],
                 {"A": {"a": 0.5, "b": 1.0}})
    done, csv = fly(quadfmu_bin, ssp, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "algebraic loop" in done.stderr, done.stderr
    assert np.allclose(csv["A.y1"], 2.0, rtol=1e-9, atol=0)


def test_plain_jacobi_needs_no_iteration_and_lags(quadfmu_bin, affine, tmp_path):
    ssp = system(tmp_path / "Loop.ssp", affine, ["A", "B"],
                 [("A", "y1", "B", "u1"), ("B", "y1", "A", "u1"), ("A", "y2", "B", "u2"), ("B", "y2", "A", "u2")],
                 {"A": {"a": 0.5, "b": 1.0}, "B": {"a": -0.4, "b": 2.0}})
    done, csv = fly(quadfmu_bin, ssp, tmp_path, "--algorithm", "jacobi")
    assert done.returncode == 0, done.stderr
    # Each input is the other's output of the communication point before.
    assert np.allclose(csv["A.y1"][1:], 0.5 * csv["B.y1"][:-1] + 1.0, rtol=1e-12)
