"""Builds the CAD test assemblies for `quadfmu import` from primitives with analytic mass
properties, and the values the import must find: the same vehicle as a URDF and as
Simscape Multibody XML (SI, and millimetres and grams).

    python tests/cad/make_assemblies.py [OUT_DIR]     (default: tests/cad)

Writes quad.urdf (a box body, an off-centre battery, two diagonal arms, four cylindrical
rotors on continuous joints), its STL meshes under meshes/, expected.json, and broken
variants for the error tests. The expected values come from closed-form inertias of boxes
and cylinders and the parallel-axis theorem, computed here independently of the importer.
"""

import json
import math
import pathlib
import sys

import numpy as np

BODY = dict(size=(0.20, 0.16, 0.06), mass=0.80)
BATTERY = dict(size=(0.10, 0.05, 0.03), mass=0.30, at=(0.03, -0.01, -0.045))
ARM = dict(size=(0.56, 0.02, 0.01), mass=0.05)
ROTOR = dict(radius=0.11, height=0.01, mass=0.02)
HUB = 0.2  # hubs at (±HUB, ±HUB, HUB_Z)
HUB_Z = 0.04


def box_inertia(m, a, b, c):
    return np.diag([m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12])


def cylinder_inertia(m, r, h):
    side = m * (3 * r * r + h * h) / 12
    return np.diag([side, side, m * r * r / 2])


def rz(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def box_stl(name, a, b, c):
    v = lambda i: ((1 if i & 1 else -1) * a / 2, (1 if i & 2 else -1) * b / 2, (1 if i & 4 else -1) * c / 2)
    faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    out = [f"solid {name}"]
    for p, q, r, t in faces:
        for tri in ((p, q, r), (p, r, t)):
            out += ["facet normal 0 0 0", "outer loop"] + [f"vertex {x:.9g} {y:.9g} {z:.9g}" for x, y, z in map(v, tri)]
            out += ["endloop", "endfacet"]
    return "\n".join(out + [f"endsolid {name}", ""])


def cylinder_stl(name, r, h, n=24):
    out = [f"solid {name}"]
    ring = [(r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n)) for k in range(n)]
    def tri(*pts):
        out.extend(["facet normal 0 0 0", "outer loop"] + [f"vertex {x:.9g} {y:.9g} {z:.9g}" for x, y, z in pts] + ["endloop", "endfacet"])
    for k in range(n):
        (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % n]
        tri((0, 0, h / 2), (x0, y0, h / 2), (x1, y1, h / 2))
        tri((0, 0, -h / 2), (x1, y1, -h / 2), (x0, y0, -h / 2))
        tri((x0, y0, -h / 2), (x1, y1, -h / 2), (x1, y1, h / 2))
        tri((x0, y0, -h / 2), (x1, y1, h / 2), (x0, y0, h / 2))
    return "\n".join(out + [f"endsolid {name}", ""])


def inertia_xml(m, tensor):
    i = np.asarray(tensor, dtype=float).tolist()
    return (f'<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{m!r}"/>'
            f'<inertia ixx="{i[0][0]!r}" ixy="{i[0][1]!r}" ixz="{i[0][2]!r}" iyy="{i[1][1]!r}" iyz="{i[1][2]!r}" izz="{i[2][2]!r}"/></inertial>')


def build(out, rotors=4, tilt=0.0, mesh="meshes/body.stl"):
    """The URDF text and its expected import result."""
    parts = []  # (mass, com, inertia about own com in assembly axes)
    links, joints = [], []
    body_i = box_inertia(BODY["mass"], *BODY["size"])
    links.append(f'<link name="base_link">{inertia_xml(BODY["mass"], body_i)}'
                 f'<visual><geometry><mesh filename="{mesh}"/></geometry></visual></link>')
    parts.append((BODY["mass"], np.zeros(3), body_i))
    bat_i = box_inertia(BATTERY["mass"], *BATTERY["size"])
    links.append(f'<link name="battery">{inertia_xml(BATTERY["mass"], bat_i)}'
                 f'<visual><geometry><mesh filename="meshes/battery.stl"/></geometry></visual></link>')
    joints.append('<joint name="battery_mount" type="fixed"><parent link="base_link"/><child link="battery"/>'
                  f'<origin xyz="{" ".join(map(repr, BATTERY["at"]))}" rpy="0 0 0"/></joint>')
    parts.append((BATTERY["mass"], np.array(BATTERY["at"]), bat_i))
    arm_local = box_inertia(ARM["mass"], *ARM["size"])
    for k, yaw in enumerate((math.pi / 4, -math.pi / 4)):
        links.append(f'<link name="arm{k + 1}">{inertia_xml(ARM["mass"], arm_local)}</link>')
        joints.append(f'<joint name="arm{k + 1}_mount" type="fixed"><parent link="base_link"/><child link="arm{k + 1}"/>'
                      f'<origin xyz="0 0 0" rpy="0 0 {yaw!r}"/></joint>')
        r = rz(yaw)
        parts.append((ARM["mass"], np.zeros(3), r @ arm_local @ r.T))
    rot_i = cylinder_inertia(ROTOR["mass"], ROTOR["radius"], ROTOR["height"])
    hubs = [(-HUB, -HUB), (HUB, HUB), (-HUB, HUB), (HUB, -HUB)][:rotors]
    for k, (x, y) in enumerate(hubs):
        links.append(f'<link name="rotor{k + 1}">{inertia_xml(ROTOR["mass"], rot_i)}'
                     f'<visual><geometry><mesh filename="meshes/rotor.stl"/></geometry></visual></link>')
        rpy = f"{tilt!r} 0 0" if k == 0 else "0 0 0"
        joints.append(f'<joint name="rotor{k + 1}_spin" type="continuous"><parent link="base_link"/><child link="rotor{k + 1}"/>'
                      f'<origin xyz="{x!r} {y!r} {HUB_Z!r}" rpy="{rpy}"/><axis xyz="0 0 1"/></joint>')
        parts.append((ROTOR["mass"], np.array([x, y, HUB_Z]), rot_i))
    urdf = '<?xml version="1.0"?>\n<robot name="test_quad">\n  ' + "\n  ".join(links + joints) + "\n</robot>\n"

    mass = sum(m for m, _, _ in parts)
    com = sum(m * c for m, c, _ in parts) / mass
    inertia = sum(i + m * (np.dot(c - com, c - com) * np.eye(3) - np.outer(c - com, c - com)) for m, c, i in parts)
    hub_rel = [(np.array([x, y, HUB_Z]) - com).tolist() for x, y in hubs]
    arms = [abs(v) for h in hub_rel for v in h[:2]]
    inertia = inertia.tolist()
    expected = dict(m=float(mass), com=com.tolist(), Jx=inertia[0][0], Jy=inertia[1][1], Jz=inertia[2][2],
                    Jxy=inertia[0][1], Jxz=inertia[0][2], Jyz=inertia[1][2], l=float(sum(arms) / len(arms)),
                    rotor_inertia=ROTOR["mass"] * ROTOR["radius"] ** 2 / 2, hubs=hub_rel)
    return urdf, expected


def simscape_xml(mass_unit="kilogram", length_unit="meter", mass_scale=1.0, length_scale=1.0,
                 mesh_dir="meshes", rotors=4):
    """The vehicle as a Simscape Multibody XML export (version 2.0). Rotations are written
    column-major: the columns are the instance's axes in the parent frame."""
    L, M = length_scale, mass_scale

    def nums(v):
        return " ".join(repr(float(x)) for x in v)

    def transform(rot, at):
        return f"<Transform><Rotation>{nums(np.asarray(rot).T.reshape(-1))}</Rotation><Translation>{nums(np.asarray(at) * L)}</Translation></Transform>"

    def part(uid, name, m, com, inertia, geometry, kind):
        i = np.asarray(inertia) * M * L * L
        order = [i[0, 0], i[1, 1], i[2, 2], i[1, 2], i[2, 0], i[0, 1]]  # Ixx Iyy Izz Iyz Izx Ixy
        return (f'<Part name="{name}" uid="{uid}"><ModelUnits mass="{mass_unit}" length="{length_unit}"/>'
                f"<MassProperties><Mass>{m * M!r}</Mass><CenterOfMass>{nums(np.asarray(com) * L)}</CenterOfMass>"
                f"<Inertia>{nums(order)}</Inertia></MassProperties>"
                f'<GeometryFile name="{geometry}" type="{kind}"/></Part>')

    eye = np.eye(3)
    # The battery part's frame is at a corner: its centre of mass is half a size away.
    bat_com = np.array(BATTERY["size"]) / 2
    instances = [
        f'<Instance name="body" uid="i_body" entityUid="p_body" grounded="true">{transform(eye, (0, 0, 0))}</Instance>',
        f'<Instance name="battery" uid="i_battery" entityUid="p_battery">{transform(eye, np.array(BATTERY["at"]) - bat_com)}</Instance>',
    ]
    for k, yaw in enumerate((math.pi / 4, -math.pi / 4)):
        instances.append(f'<Instance name="arm{k + 1}" uid="i_arm{k + 1}" entityUid="p_arm">{transform(rz(yaw), (0, 0, 0))}</Instance>')
    hubs = [(-HUB, -HUB), (HUB, HUB), (-HUB, HUB), (HUB, -HUB)][:rotors]
    joints = []
    for k, (x, y) in enumerate(hubs):
        instances.append(f'<Instance name="rotor{k + 1}" uid="i_rotor{k + 1}" entityUid="p_rotor">{transform(eye, (x, y, HUB_Z))}</Instance>')
        joints.append(f'<RevoluteJoint name="rotor{k + 1}_spin">'
                      f"<BaseFrame><InstancePath><Uid>i_body</Uid></InstancePath>{transform(eye, (x, y, HUB_Z))}</BaseFrame>"
                      f"<FollowerFrame><InstancePath><Uid>i_rotor{k + 1}</Uid></InstancePath>{transform(eye, (0, 0, 0))}</FollowerFrame>"
                      "</RevoluteJoint>")
    parts = [
        part("p_body", "body", BODY["mass"], (0, 0, 0), box_inertia(BODY["mass"], *BODY["size"]), f"{mesh_dir}/body.stl", "STL"),
        part("p_battery", "battery", BATTERY["mass"], bat_com, box_inertia(BATTERY["mass"], *BATTERY["size"]), "battery.step", "STEP"),
        part("p_arm", "arm", ARM["mass"], (0, 0, 0), box_inertia(ARM["mass"], *ARM["size"]), "arm.step", "STEP"),
        part("p_rotor", "rotor", ROTOR["mass"], (0, 0, 0), cylinder_inertia(ROTOR["mass"], ROTOR["radius"], ROTOR["height"]),
             f"{mesh_dir}/rotor.stl", "STL"),
    ]
    return ('<?xml version="1.0" encoding="utf-8"?>\n'
            '<SimscapeMultibodyImportXML xmlns="urn:mathworks:SimscapeMultibody:import" version="2.0">\n'
            '  <Created by="make_assemblies.py" from="primitives" using="quadfmu tests"/>\n'
            f'  <ModelUnits mass="{mass_unit}" length="{length_unit}"/>\n'
            f'  <DataUnits mass="{mass_unit}" length="{length_unit}"/>\n'
            '  <RootAssembly name="test_quad" uid="root" version="1">\n'
            f'    <InstanceTree>{"".join(instances)}</InstanceTree>\n'
            f'    <Constraints/>\n    <Joints>{"".join(joints)}</Joints>\n'
            '  </RootAssembly>\n  <Assemblies/>\n'
            f'  <Parts>{"".join(parts)}</Parts>\n'
            '</SimscapeMultibodyImportXML>\n')


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).parent)
    (out / "meshes").mkdir(parents=True, exist_ok=True)
    (out / "meshes/body.stl").write_text(box_stl("body", *BODY["size"]))
    (out / "meshes/battery.stl").write_text(box_stl("battery", *BATTERY["size"]))
    (out / "meshes/rotor.stl").write_text(cylinder_stl("rotor", ROTOR["radius"], ROTOR["height"]))
    urdf, expected = build(out)
    (out / "quad.urdf").write_text(urdf)
    (out / "expected.json").write_text(json.dumps(expected, indent=2) + "\n")
    # Broken variants for the error tests.
    (out / "three_rotors.urdf").write_text(build(out, rotors=3)[0])
    (out / "tilted_rotor.urdf").write_text(build(out, tilt=0.2)[0])
    (out / "missing_mesh.urdf").write_text(build(out, mesh="meshes/nowhere.stl")[0])
    (out / "malformed.urdf").write_text(urdf[: len(urdf) // 2])
    # The same vehicle as Simscape Multibody XML: SI, and millimetres and grams (with its
    # meshes in millimetres).
    (out / "quad_si.xml").write_text(simscape_xml())
    (out / "meshes_mm").mkdir(exist_ok=True)
    (out / "meshes_mm/body.stl").write_text(box_stl("body", *(1000 * np.array(BODY["size"]))))
    (out / "meshes_mm/rotor.stl").write_text(cylinder_stl("rotor", 1000 * ROTOR["radius"], 1000 * ROTOR["height"]))
    (out / "quad_mm_g.xml").write_text(simscape_xml("gram", "millimeter", 1e3, 1e3, "meshes_mm"))
    (out / "unknown_unit.xml").write_text(simscape_xml("gram", "furlong", 1e3, 1e3))
    (out / "three_rotors.xml").write_text(simscape_xml(rotors=3))


if __name__ == "__main__":
    main()
