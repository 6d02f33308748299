"""SSP 1.0 features in systems written by pyssp-standard (not by quadfmu's generator):
parameter sets (.ssv) with units, parameter mappings (.ssm) with transformations,
transformations and units on connections, and system-level connectors. Each result is
compared with the same run set up another way (`--set`), exactly."""

import zipfile

import numpy as np
import pytest
from lxml import etree
from pyssp_standard.common_content_ssc import TypeReal
from pyssp_standard.ssd import Connection, Connector, ParameterBinding, ParameterMapping
from pyssp_standard.ssm import SSM
from pyssp_standard.ssp import SSP
from pyssp_standard.ssv import SSV
from pyssp_standard.transformation_types import Transformation
from pyssp_standard.unit import BaseUnit, Unit

from master_helpers import read_csv, rewrite_member, run

SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSM_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"


def derived(base, out, resources=(), edit=None):
    """A copy of the seed system written by pyssp-standard: `resources` added, then
    `edit(ssd)` applied to its SystemStructure.ssd."""
    with SSP(base, target_path=out) as ssp:
        for r in resources:
            ssp.add_resource(r)
        with ssp.system_structure as ssd:
            if edit:
                edit(ssd)
    return out


def binding(ssv, ssm):
    """A parameter binding of the archive's `resources/<ssv>` through `resources/<ssm>`."""
    return ParameterBinding(source=f"resources/{ssv.name}",
                            parameter_mapping=ParameterMapping(source=f"resources/{ssm.name}"))


def component(ssd, name):
    return next(c for c in ssd.system.elements if c.name == name)


def fly(quadfmu_bin, ssp, out, *more):
    done = run(quadfmu_bin, "run", ssp, "--out", out, "--quiet", *more)
    assert done.returncode == 0, done.stderr
    assert "warning" not in done.stderr, done.stderr
    return read_csv(out)


def same(a, b, columns):
    for c in columns:
        assert np.array_equal(a[c], b[c]), c


PLANT = [f"plant.{v}" for v in ("x", "y", "z", "phi", "theta", "psi", "omega[1]")]


def add_map_entries(ssm_path, kind, target, pairs):
    """Adds a map transformation (`pairs` of source, target) to the entry for `target`:
    pyssp-standard writes only a single source/target pair, SSP 1.0 has a list."""
    tree = etree.parse(str(ssm_path))
    entry = tree.find(f"{{{SSM_NS}}}MappingEntry[@target='{target}']")
    mapping = etree.SubElement(entry, f"{{{SSC}}}{kind}MappingTransformation")
    for a, b in pairs:
        etree.SubElement(mapping, f"{{{SSC}}}MapEntry", source=str(a), target=str(b))
    tree.write(str(ssm_path), xml_declaration=True, encoding="utf-8")


def test_a_parameter_set_with_units_through_a_mapping(quadfmu_bin, circle_tracking_ssp, tmp_path):
    """r_cm = 50 cm in an .ssv, mapped by an .ssm onto the trajectory's radius (in m)."""
    ssv, ssm = tmp_path / "Radius.ssv", tmp_path / "Radius.ssm"
    with SSV(ssv, mode="w") as s:
        s.add_parameter("r_cm", "Real", value=50, unit="cm")
        s.add_unit("cm", {"m": 1, "factor": 0.01})
    with SSM(ssm, mode="w") as m:
        m.add_mapping("r_cm", "radius")

    def bind(ssd):
        component(ssd, "trajectory").parameter_bindings = [binding(ssv, ssm)]
    ssp = derived(circle_tracking_ssp, tmp_path / "Radius.ssp", [ssv, ssm], bind)
    mapped = fly(quadfmu_bin, ssp, tmp_path / "mapped.csv")
    x = mapped["trajectory.x_ref"]
    assert x.max() - x.min() == pytest.approx(1.0, abs=1e-6)
    direct = fly(quadfmu_bin, circle_tracking_ssp, tmp_path / "direct.csv", "--set", "trajectory.radius=0.5")
    same(mapped, direct, PLANT + ["trajectory.x_ref"])


def test_mapping_transformations_linear_integer_enumeration_and_boolean(quadfmu_bin, circle_tracking_ssp, tmp_path):
    ssv, ssm = tmp_path / "Set.ssv", tmp_path / "Map.ssm"
    with SSV(ssv, mode="w") as s:
        s.add_parameter("alt", "Real", value=0.7, unit="m")
        s.add_unit("m", {"m": 1})
        s.add_parameter("mode", "Integer", value=7)
    with SSM(ssm, mode="w") as m:
        m.add_mapping("alt", "altitude",
                      transformation=Transformation("LinearTransformation", {"factor": 2.0, "offset": 0.1}))
        m.add_mapping("mode", "shape_override")
    add_map_entries(ssm, "Integer", "shape_override", [(7, 2), (8, 3)])  # 2: step
    ctrl_ssv, ctrl_ssm = tmp_path / "Ctrl.ssv", tmp_path / "Ctrl.ssm"
    with SSV(ctrl_ssv, mode="w") as s:
        s.add_parameter("ff", "Boolean", value="true")
    with SSM(ctrl_ssm, mode="w") as m:
        m.add_mapping("ff", "accel_feedforward")
    add_map_entries(ctrl_ssm, "Boolean", "accel_feedforward", [("true", "false"), ("false", "true")])

    def bind(ssd):
        component(ssd, "trajectory").parameter_bindings = [binding(ssv, ssm)]
        component(ssd, "controller").parameter_bindings = [binding(ctrl_ssv, ctrl_ssm)]
    ssp = derived(circle_tracking_ssp, tmp_path / "Mapped.ssp", [ssv, ssm, ctrl_ssv, ctrl_ssm], bind)
    mapped = fly(quadfmu_bin, ssp, tmp_path / "mapped.csv")
    direct = fly(quadfmu_bin, circle_tracking_ssp, tmp_path / "direct.csv", "--set", "trajectory.altitude=1.5",
                 "--set", "trajectory.shape_override=2", "--set", "controller.accel_feedforward=false")
    same(mapped, direct, PLANT + ["trajectory.x_ref", "trajectory.z_ref", "controller.u1"])
    assert mapped["trajectory.z_ref"][0] == pytest.approx(1.5)


def test_an_enumeration_mapping(quadfmu_bin, circle_tracking_ssp, tmp_path):
    ssv, ssm = tmp_path / "Shape.ssv", tmp_path / "Shape.ssm"
    with SSV(ssv, mode="w") as s:
        s.add_parameter("figure", "Enumeration", value="still", name="Figures")
    with SSM(ssm, mode="w") as m:
        m.add_mapping("figure", "shape")
    add_map_entries(ssm, "Enumeration", "shape", [("still", "hover"), ("eight", "lissajous")])

    def bind(ssd):
        component(ssd, "trajectory").parameter_bindings = [binding(ssv, ssm)]
    ssp = derived(circle_tracking_ssp, tmp_path / "Shape.ssp", [ssv, ssm], bind)
    mapped = fly(quadfmu_bin, ssp, tmp_path / "mapped.csv")
    assert np.ptp(mapped["trajectory.x_ref"]) == 0.0  # hovering
    direct = fly(quadfmu_bin, circle_tracking_ssp, tmp_path / "direct.csv", "--set", "trajectory.shape=hover")
    same(mapped, direct, PLANT)


def post_edit_ssd(ssp, out, edit):
    """`edit(root)` on the SSD of `ssp` with lxml: what pyssp-standard cannot write."""
    def apply(text):
        root = etree.fromstring(text.encode())
        edit(root)
        return etree.tostring(root, xml_declaration=True, encoding="utf-8").decode()
    return rewrite_member(ssp, out, "SystemStructure.ssd", apply)


def connection(root, start_element, start_connector, end_element):
    return next(c for c in root.iter(f"{{{SSD}}}Connection")
                if c.get("startElement") == start_element and c.get("startConnector") == start_connector
                and c.get("endElement") == end_element)


def test_a_linear_transformation_on_a_connection(quadfmu_bin, circle_tracking_ssp, tmp_path):
    """z_ref reaches the controller as 1.5·z_ref: the plant flies at 1.5 m."""
    written = derived(circle_tracking_ssp, tmp_path / "Pyssp.ssp")

    def scale(root):
        etree.SubElement(connection(root, "trajectory", "z_ref", "controller"), f"{{{SSC}}}LinearTransformation",
                         factor="1.5", offset="0")
    ssp = post_edit_ssd(written, tmp_path / "Scaled.ssp", scale)
    scaled = fly(quadfmu_bin, ssp, tmp_path / "scaled.csv")
    assert scaled["trajectory.z_ref"][-1] == pytest.approx(1.0)
    assert scaled["plant.z"][-1] == pytest.approx(1.5, abs=0.02)
    direct = fly(quadfmu_bin, circle_tracking_ssp, tmp_path / "direct.csv", "--set", "trajectory.altitude=1.5")
    same(scaled, direct, PLANT)


def test_system_connectors_with_units(quadfmu_bin, circle_tracking_ssp, tmp_path):
    """A system parameter `mass` (1500 g, bound inline) feeds plant.m and controller.m
    (in kg); a system output `altitude` in mm records plant.z (its column is the
    connector's name: the system's own outputs have no instance)."""
    ssv = tmp_path / "Vehicle.ssv"
    with SSV(ssv, mode="w") as s:
        s.add_parameter("mass", "Real", value=1500, unit="g")
        s.add_unit("g", {"kg": 1, "factor": 0.001})

    def edit(ssd):
        ssd.units.add_unit(Unit("g", base_unit=BaseUnit({"kg": 1, "factor": 0.001})))
        ssd.units.add_unit(Unit("kg", base_unit=BaseUnit({"kg": 1})))
        ssd.units.add_unit(Unit("mm", base_unit=BaseUnit({"m": 1, "factor": 0.001})))
        ssd.system.connectors.append(Connector(name="mass", kind="parameter", type_=TypeReal("g")))
        ssd.system.connectors.append(Connector(name="altitude", kind="output", type_=TypeReal("mm")))
        ssd.system.parameter_bindings = [ParameterBinding(source="resources/Vehicle.ssv")]
        for end in ("plant", "controller"):
            component(ssd, end).connectors.append(Connector(name="m", kind="parameter", type_=TypeReal("kg")))
            ssd.add_connection(Connection(start_connector="mass", end_element=end, end_connector="m"))
        ssd.add_connection(Connection(start_element="plant", start_connector="z", end_connector="altitude"))
    ssp = derived(circle_tracking_ssp, tmp_path / "System.ssp", [ssv], edit)
    text = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    assert 'name="mass" kind="parameter"' in text and "<ssd:Connection startConnector=\"mass\"" in text
    system = fly(quadfmu_bin, ssp, tmp_path / "system.csv")
    direct = fly(quadfmu_bin, circle_tracking_ssp, tmp_path / "direct.csv", "--set", "*.m=1.5")
    same(system, direct, PLANT + ["controller.u1"])
    assert np.allclose(system["altitude"], 1000 * system["plant.z"], rtol=1e-14, atol=0)
