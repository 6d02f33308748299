//! URDF robots: links with `inertial` (origin, mass, inertia) and `visual` STL meshes,
//! joints with origin and axis. The rotors are the `continuous`/`revolute` joints.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use super::assembly::{Assembly, Frame, Part, RotorJoint};
use super::stl;
use anyhow::{Error, Result};

fn numbers(text: Option<&str>, n: usize, what: &str) -> Result<Vec<f64>> {
    let Some(text) = text else {
        return Ok(vec![0.0; n]);
    };
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|w| w.parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| Error::msg(format!("{what}=\"{text}\" is not {n} numbers")))?;
    if v.len() != n {
        return Err(Error::msg(format!("{what}=\"{text}\" is not {n} numbers")));
    }
    Ok(v)
}

/// `<origin xyz rpy>`: URDF's rpy are fixed-axis roll, pitch, yaw: R = Rz(y)·Ry(p)·Rx(r).
fn origin(node: Option<roxmltree::Node>) -> Result<Frame> {
    let Some(o) = node else {
        return Ok(Frame::IDENTITY);
    };
    let xyz = numbers(o.attribute("xyz"), 3, "xyz")?;
    let rpy = numbers(o.attribute("rpy"), 3, "rpy")?;
    Ok(Frame {
        rotation: *Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).matrix(),
        translation: Vector3::new(xyz[0], xyz[1], xyz[2]),
    })
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|c| c.has_tag_name(tag))
}

pub fn load(path: &Path) -> Result<Assembly> {
    let text =
        std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let doc = roxmltree::Document::parse(&text)
        .map_err(|e| Error::msg(format!("{}: not well-formed XML: {e}", path.display())))?;
    let at = |n: roxmltree::Node, why: String| {
        Error::msg(format!(
            "{}:{}: {why}",
            path.display(),
            doc.text_pos_at(n.range().start).row
        ))
    };
    let robot = doc.root_element();
    if !robot.has_tag_name("robot") {
        return Err(at(robot, "the root element must be <robot>".into()));
    }
    let links: Vec<roxmltree::Node> = robot
        .children()
        .filter(|c| c.has_tag_name("link"))
        .collect();
    let joints: Vec<roxmltree::Node> = robot
        .children()
        .filter(|c| c.has_tag_name("joint"))
        .collect();
    let name_of = |n: roxmltree::Node| n.attribute("name").unwrap_or("").to_string();
    // Each child link's joint: poses follow from the root down.
    let mut parent_joint: HashMap<String, roxmltree::Node> = HashMap::new();
    for j in &joints {
        let c = child(*j, "child")
            .and_then(|c| c.attribute("link"))
            .ok_or_else(|| at(*j, format!("joint {} has no <child link>", name_of(*j))))?;
        parent_joint.insert(c.to_string(), *j);
    }
    let link_names: Vec<String> = links.iter().map(|l| name_of(*l)).collect();
    let mut poses: HashMap<String, Frame> = HashMap::new();
    fn pose_of(
        name: &str,
        parent_joint: &HashMap<String, roxmltree::Node>,
        poses: &mut HashMap<String, Frame>,
        depth: usize,
    ) -> Result<Frame> {
        if let Some(p) = poses.get(name) {
            return Ok(*p);
        }
        if depth > 1000 {
            return Err(Error::msg(format!("the joints form a loop at link {name}")));
        }
        let pose = match parent_joint.get(name) {
            None => Frame::IDENTITY,
            Some(j) => {
                let parent = child(*j, "parent")
                    .and_then(|p| p.attribute("link"))
                    .ok_or_else(|| {
                        Error::msg(format!(
                            "joint {} has no <parent link>",
                            j.attribute("name").unwrap_or("")
                        ))
                    })?;
                pose_of(parent, parent_joint, poses, depth + 1)?.then(&origin(child(*j, "origin"))?)
            }
        };
        poses.insert(name.to_string(), pose);
        Ok(pose)
    }
    let mut assembly = Assembly::default();
    let mut part_of_link: HashMap<String, usize> = HashMap::new();
    let dir = path.parent().unwrap_or(Path::new("."));
    for (link, name) in links.iter().zip(&link_names) {
        let pose = pose_of(name, &parent_joint, &mut poses, 0)?;
        let mut part = Part {
            name: name.clone(),
            mass: 0.0,
            com: pose.apply(&Point3::origin()),
            inertia: Matrix3::zeros(),
            mesh: Vec::new(),
        };
        if let Some(inertial) = child(*link, "inertial") {
            let frame = pose.then(&origin(child(inertial, "origin"))?);
            let mass = child(inertial, "mass")
                .and_then(|m| m.attribute("value"))
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| {
                    at(
                        inertial,
                        format!("link {name}: <inertial> needs <mass value>"),
                    )
                })?;
            if mass.is_nan() || mass <= 0.0 {
                return Err(at(
                    inertial,
                    format!("link {name}: mass {mass} must be > 0"),
                ));
            }
            let i = child(inertial, "inertia")
                .ok_or_else(|| at(inertial, format!("link {name}: <inertial> needs <inertia>")))?;
            let get = |k: &str| -> Result<f64> {
                numbers(i.attribute(k).or(Some("0")), 1, k).map(|v| v[0])
            };
            let local = Matrix3::new(
                get("ixx")?,
                get("ixy")?,
                get("ixz")?,
                get("ixy")?,
                get("iyy")?,
                get("iyz")?,
                get("ixz")?,
                get("iyz")?,
                get("izz")?,
            );
            part.mass = mass;
            part.com = frame.apply(&Point3::origin());
            part.inertia = frame.rotation * local * frame.rotation.transpose();
        }
        for visual in link.children().filter(|c| c.has_tag_name("visual")) {
            let frame = pose.then(&origin(child(visual, "origin"))?);
            if let Some(mesh) = child(visual, "geometry").and_then(|g| child(g, "mesh")) {
                let file = mesh
                    .attribute("filename")
                    .ok_or_else(|| at(mesh, format!("link {name}: <mesh> without filename")))?;
                if file.contains("://") {
                    return Err(at(
                        mesh,
                        format!(
                            "link {name}: mesh {file}: only paths relative to the URDF are supported"
                        ),
                    ));
                }
                let scale = numbers(mesh.attribute("scale").or(Some("1 1 1")), 3, "scale")?;
                let mesh_path = dir.join(file);
                if !file.to_ascii_lowercase().ends_with(".stl") {
                    return Err(at(
                        mesh,
                        format!("link {name}: mesh {file}: only STL meshes are read"),
                    ));
                }
                for t in stl::read(&mesh_path)? {
                    part.mesh.push(t.map(|p| {
                        frame.apply(&Point3::new(p.x * scale[0], p.y * scale[1], p.z * scale[2]))
                    }));
                }
            }
        }
        part_of_link.insert(name.clone(), assembly.parts.len());
        assembly.parts.push(part);
    }
    for j in &joints {
        let kind = j.attribute("type").unwrap_or("");
        if kind != "continuous" && kind != "revolute" {
            continue;
        }
        let parent = child(*j, "parent")
            .and_then(|p| p.attribute("link"))
            .unwrap_or("");
        let child_link = child(*j, "child")
            .and_then(|p| p.attribute("link"))
            .unwrap_or("");
        let frame =
            pose_of(parent, &parent_joint, &mut poses, 0)?.then(&origin(child(*j, "origin"))?);
        let axis = numbers(
            child(*j, "axis")
                .and_then(|a| a.attribute("xyz"))
                .or(Some("1 0 0")),
            3,
            "axis",
        )?;
        let part = *part_of_link.get(child_link).ok_or_else(|| {
            at(
                *j,
                format!("joint {} turns the unknown link {child_link}", name_of(*j)),
            )
        })?;
        assembly.rotors.push(RotorJoint {
            name: name_of(*j),
            origin: frame.apply(&Point3::origin()),
            axis: frame.rotation * Vector3::new(axis[0], axis[1], axis[2]),
            part,
            spin: None,
        });
    }
    Ok(assembly)
}
