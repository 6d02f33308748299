//! Simscape Multibody XML (the SolidWorks "Simscape Multibody Link" export, version 2.0):
//! `SimscapeMultibodyImportXML` in namespace `urn:mathworks:SimscapeMultibody:import`.
//!
//! Read: `DataUnits` (the unit of every number in the file; converted to SI), the
//! `RootAssembly/InstanceTree` of nested `Instance`s (each a `Transform` — `Rotation`, 9
//! numbers, a column-major 3×3 whose columns are the instance's axes in its parent's frame,
//! and `Translation` — and an `entityUid` naming a `Part` or an `Assembly`), `Joints` (the
//! revolute ones are rotor candidates; a joint turns about the z axis of its frames, whose
//! `InstancePath` of `Uid`s names the instance and whose `Transform` places the frame in it;
//! the follower is the rotor), and `Parts/Part` with `MassProperties` (`Mass`,
//! `CenterOfMass`, `Inertia` as `Ixx Iyy Izz Iyz Izx Ixy` about the centre of mass in the part
//! frame, tensor entries) and `GeometryFile` (STL is drawn; STEP is used for mass only).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Point3, Vector3};

use super::assembly::{Assembly, Frame, Part, RotorJoint};
use super::stl;
use anyhow::{Error, Result};

const NS: &str = "urn:mathworks:SimscapeMultibody:import";

fn mass_unit(name: &str) -> Option<f64> {
    Some(match name.to_ascii_lowercase().as_str() {
        "kilogram" | "kg" => 1.0,
        "gram" | "g" => 1e-3,
        "pound" | "lbm" | "lb" => 0.453_592_37,
        "slug" => 14.593_902_937_206_364,
        _ => return None,
    })
}

fn length_unit(name: &str) -> Option<f64> {
    Some(match name.to_ascii_lowercase().as_str() {
        "meter" | "metre" | "m" => 1.0,
        "centimeter" | "cm" => 1e-2,
        "millimeter" | "mm" => 1e-3,
        "inch" | "in" => 0.0254,
        "foot" | "ft" => 0.3048,
        _ => return None,
    })
}

struct Reader<'a> {
    label: String,
    doc: &'a roxmltree::Document<'a>,
    length: f64,
}

impl<'a> Reader<'a> {
    fn error(&self, node: roxmltree::Node, why: String) -> Error {
        Error::msg(format!(
            "{}:{}: {why}",
            self.label,
            self.doc.text_pos_at(node.range().start).row
        ))
    }

    fn child(&self, node: roxmltree::Node<'a, 'a>, tag: &str) -> Option<roxmltree::Node<'a, 'a>> {
        node.children().find(|c| c.has_tag_name((NS, tag)))
    }

    fn need(&self, node: roxmltree::Node<'a, 'a>, tag: &str) -> Result<roxmltree::Node<'a, 'a>> {
        self.child(node, tag)
            .ok_or_else(|| self.error(node, format!("<{}> needs <{tag}>", node.tag_name().name())))
    }

    fn numbers(&self, node: roxmltree::Node, n: usize) -> Result<Vec<f64>> {
        let text = node.text().unwrap_or("");
        let v: Vec<f64> = text
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        if v.len() != n || text.split_whitespace().count() != n {
            return Err(self.error(
                node,
                format!(
                    "<{}> needs {n} numbers, has \"{}\"",
                    node.tag_name().name(),
                    text.trim()
                ),
            ));
        }
        Ok(v)
    }

    fn transform(&self, node: roxmltree::Node<'a, 'a>) -> Result<Frame> {
        let Some(t) = self.child(node, "Transform") else {
            return Ok(Frame::IDENTITY);
        };
        let r = self.numbers(self.need(t, "Rotation")?, 9)?;
        let p = self.numbers(self.need(t, "Translation")?, 3)?;
        Ok(Frame {
            rotation: Matrix3::from_column_slice(&r),
            translation: Vector3::new(p[0], p[1], p[2]) * self.length,
        })
    }
}

pub fn load(path: &Path) -> Result<Assembly> {
    let text =
        std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let doc = roxmltree::Document::parse(&text)
        .map_err(|e| Error::msg(format!("{}: not well-formed XML: {e}", path.display())))?;
    let root = doc.root_element();
    let mut r = Reader {
        label: path.display().to_string(),
        doc: &doc,
        length: 1.0,
    };
    if !root.has_tag_name((NS, "SimscapeMultibodyImportXML")) {
        return Err(r.error(
            root,
            format!("the root element must be SimscapeMultibodyImportXML in namespace {NS}"),
        ));
    }
    let units = r
        .child(root, "DataUnits")
        .or_else(|| r.child(root, "ModelUnits"))
        .ok_or_else(|| r.error(root, "no <DataUnits>".into()))?;
    let (mass_name, length_name) = (
        units.attribute("mass").unwrap_or(""),
        units.attribute("length").unwrap_or(""),
    );
    let mass = mass_unit(mass_name)
        .ok_or_else(|| r.error(units, format!("unknown mass unit \"{mass_name}\"")))?;
    r.length = length_unit(length_name)
        .ok_or_else(|| r.error(units, format!("unknown length unit \"{length_name}\"")))?;
    let length = r.length;

    // Parts by uid: mass properties (SI) and mesh (part frame, SI).
    struct PartData {
        name: String,
        mass: f64,
        com: Point3<f64>,
        inertia: Matrix3<f64>,
        mesh: Vec<stl::Triangle>,
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut parts: HashMap<String, PartData> = HashMap::new();
    let mut notes = Vec::new();
    for p in root.descendants().filter(|n| n.has_tag_name((NS, "Part"))) {
        let uid = p
            .attribute("uid")
            .ok_or_else(|| r.error(p, "<Part> needs a uid".into()))?;
        let name = p.attribute("name").unwrap_or(uid).to_string();
        let props = r.need(p, "MassProperties")?;
        let m = r.numbers(r.need(props, "Mass")?, 1)?[0] * mass;
        let c = r.numbers(r.need(props, "CenterOfMass")?, 3)?;
        let i = r.numbers(r.need(props, "Inertia")?, 6)?;
        let k = mass * length * length;
        let (ixx, iyy, izz, iyz, izx, ixy) =
            (i[0] * k, i[1] * k, i[2] * k, i[3] * k, i[4] * k, i[5] * k);
        let mut mesh = Vec::new();
        if let Some(g) = r.child(p, "GeometryFile") {
            let file = g.attribute("name").unwrap_or("");
            if g.attribute("type")
                .unwrap_or("")
                .eq_ignore_ascii_case("stl")
            {
                mesh = stl::read(&dir.join(file))?
                    .iter()
                    .map(|t| t.map(|v| v * length))
                    .collect();
            } else {
                notes.push(format!(
                    "part {name}: geometry {file} is not STL; its mass properties are used, the viewer does not draw it"
                ));
            }
        }
        parts.insert(
            uid.to_string(),
            PartData {
                name,
                mass: m,
                com: Point3::new(c[0], c[1], c[2]) * length,
                inertia: Matrix3::new(ixx, ixy, izx, ixy, iyy, iyz, izx, iyz, izz),
                mesh,
            },
        );
    }

    // Walk the instance tree: each leaf instance of a part becomes a part of the assembly.
    let assembly_root = r.need(root, "RootAssembly")?;
    let tree = r.need(assembly_root, "InstanceTree")?;
    let mut assembly = Assembly {
        notes,
        ..Assembly::default()
    };
    let mut instances: HashMap<Vec<String>, (Frame, Option<usize>)> = HashMap::new();
    let mut stack: Vec<(roxmltree::Node, Frame, Vec<String>)> = tree
        .children()
        .filter(|c| c.has_tag_name((NS, "Instance")))
        .map(|c| (c, Frame::IDENTITY, vec![]))
        .collect();
    while let Some((node, parent, mut path_uids)) = stack.pop() {
        let uid = node
            .attribute("uid")
            .ok_or_else(|| r.error(node, "<Instance> needs a uid".into()))?;
        path_uids.push(uid.to_string());
        let frame = parent.then(&r.transform(node)?);
        let entity = node.attribute("entityUid").unwrap_or("");
        let mut part_index = None;
        if let Some(part) = parts.get(entity) {
            part_index = Some(assembly.parts.len());
            assembly.parts.push(Part {
                name: node.attribute("name").unwrap_or(&part.name).to_string(),
                mass: part.mass,
                com: frame.apply(&part.com),
                inertia: frame.rotation * part.inertia * frame.rotation.transpose(),
                mesh: part
                    .mesh
                    .iter()
                    .map(|t| t.map(|v| frame.apply(&v)))
                    .collect(),
            });
        }
        for c in node.children().filter(|c| c.has_tag_name((NS, "Instance"))) {
            stack.push((c, frame, path_uids.clone()));
        }
        if part_index.is_none() && !node.children().any(|c| c.has_tag_name((NS, "Instance"))) {
            return Err(r.error(
                node,
                format!("instance {uid} names \"{entity}\", which is no Part"),
            ));
        }
        instances.insert(path_uids, (frame, part_index));
    }

    // Joints anywhere under Joints elements; the revolute ones may be rotors.
    for joints in root
        .descendants()
        .filter(|n| n.has_tag_name((NS, "Joints")))
    {
        for j in joints.children().filter(|c| c.is_element()) {
            if !j.tag_name().name().contains("Revolute") {
                continue;
            }
            let name = j.attribute("name").unwrap_or("").to_string();
            let follower = r.need(j, "FollowerFrame")?;
            let uids: Vec<String> = r
                .need(follower, "InstancePath")?
                .children()
                .filter(|u| u.has_tag_name((NS, "Uid")))
                .map(|u| u.text().unwrap_or("").trim().to_string())
                .collect();
            let (instance, part) = instances
                .iter()
                .find(|(p, _)| p.ends_with(&uids) && !uids.is_empty())
                .map(|(_, v)| *v)
                .ok_or_else(|| {
                    r.error(
                        follower,
                        format!("joint {name}: no instance at path {}", uids.join("/")),
                    )
                })?;
            let part = part.ok_or_else(|| {
                r.error(
                    follower,
                    format!("joint {name}: the follower is an assembly, not a part"),
                )
            })?;
            let frame = instance.then(&r.transform(follower)?);
            assembly.rotors.push(RotorJoint {
                name,
                origin: Point3::from(frame.translation),
                axis: frame.rotation * Vector3::z(),
                part,
                spin: None,
            });
        }
    }
    Ok(assembly)
}
