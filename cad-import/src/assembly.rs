//! A CAD assembly reduced to what the plant needs: rigid parts with mass properties in one
//! assembly frame, and the rotor joints. Aggregation gives the vehicle's mass, centre of
//! mass, inertia tensor about it (parallel-axis theorem), rotor hubs and rotor inertia.

use nalgebra::{Matrix3, Point3, Vector3};

use anyhow::{Error, Result};

/// A rigid placement: `p_parent = rotation · p + translation`.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Frame {
    pub const IDENTITY: Frame = Frame {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    /// `inner` placed in this frame.
    pub fn then(&self, inner: &Frame) -> Frame {
        Frame {
            rotation: self.rotation * inner.rotation,
            translation: self.rotation * inner.translation + self.translation,
        }
    }

    pub fn apply(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation * p.coords + self.translation)
    }
}

/// A rigid part, everything in the assembly frame (z up along the thrust).
#[derive(Debug, Clone)]
pub struct Part {
    pub name: String,
    pub mass: f64,
    pub com: Point3<f64>,
    /// Inertia tensor about the part's own centre of mass, in assembly axes.
    pub inertia: Matrix3<f64>,
    /// Triangles of the part's mesh, in assembly coordinates.
    pub mesh: Vec<[Point3<f64>; 3]>,
}

#[derive(Debug, Clone)]
pub struct RotorJoint {
    pub name: String,
    pub origin: Point3<f64>,
    pub axis: Vector3<f64>,
    /// Index of the part the joint turns.
    pub part: usize,
    /// +1 counter-clockwise seen from above, −1 clockwise, None when the CAD does not say.
    pub spin: Option<f64>,
}

#[derive(Debug, Default)]
pub struct Assembly {
    pub parts: Vec<Part>,
    pub rotors: Vec<RotorJoint>,
    /// What the reader had to leave out or assume, for the user.
    pub notes: Vec<String>,
}

/// The plant's view of the vehicle.
#[derive(Debug)]
pub struct Vehicle {
    pub mass: f64,
    pub com: Point3<f64>,
    /// About the centre of mass, tensor entries (J[x,y] = −∫xy dm).
    pub inertia: Matrix3<f64>,
    /// Hub positions relative to the centre of mass, in the plant's rotor order 1..4.
    pub hubs: [Vector3<f64>; 4],
    pub l: f64,
    pub spin: [f64; 4],
    pub rotor_inertia: f64,
    /// Body mesh (all but the rotors) in the centre-of-mass frame, and rotor 1's mesh
    /// centred on its hub.
    pub body_mesh: Vec<[Point3<f64>; 3]>,
    pub rotor_mesh: Vec<[Point3<f64>; 3]>,
    pub warnings: Vec<String>,
}

/// Inertia of a point mass `m` at offset `d`: m·(|d|²·E − d·dᵀ).
pub fn parallel_axis(m: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
}

/// The plant's rotor number (0-based) for a hub at (x, y): 1 (−,−), 2 (+,+), 3 (−,+), 4 (+,−).
fn rotor_slot(x: f64, y: f64) -> usize {
    match (x > 0.0, y > 0.0) {
        (false, false) => 0,
        (true, true) => 1,
        (false, true) => 2,
        (true, false) => 3,
    }
}

impl Assembly {
    pub fn vehicle(&self) -> Result<Vehicle> {
        let mass: f64 = self.parts.iter().map(|p| p.mass).sum();
        if self.parts.is_empty() || mass <= 0.0 {
            return Err(Error::msg("the assembly has no parts with mass"));
        }
        let com = Point3::from(
            self.parts
                .iter()
                .map(|p| p.com.coords * p.mass)
                .sum::<Vector3<f64>>()
                / mass,
        );
        let inertia = self
            .parts
            .iter()
            .map(|p| p.inertia + parallel_axis(p.mass, &(p.com - com)))
            .sum::<Matrix3<f64>>();
        let z = Vector3::z();
        let spinning: Vec<&RotorJoint> = self
            .rotors
            .iter()
            .filter(|r| r.axis.normalize().cross(&z).norm() < 1e-6)
            .collect();
        if spinning.len() != 4 {
            let names: Vec<String> = self
                .rotors
                .iter()
                .map(|r| {
                    format!(
                        "{} (axis {:.3} {:.3} {:.3})",
                        r.name, r.axis.x, r.axis.y, r.axis.z
                    )
                })
                .collect();
            return Err(Error::msg(format!(
                "a quadrotor needs four rotor joints with axes along the body z axis; found {}{}{}",
                spinning.len(),
                if names.is_empty() { "" } else { " among: " },
                names.join(", ")
            )));
        }
        let mut slots: [Option<&RotorJoint>; 4] = [None; 4];
        for r in &spinning {
            let d = r.origin - com;
            let k = rotor_slot(d.x, d.y);
            if let Some(other) = slots[k] {
                return Err(Error::msg(format!(
                    "rotor joints {} and {} sit in the same quadrant; an X frame has one rotor per quadrant",
                    other.name, r.name
                )));
            }
            slots[k] = Some(r);
        }
        let rotors: Vec<&RotorJoint> = slots
            .iter()
            .map(|s| s.expect("four rotors in four quadrants"))
            .collect();
        let hubs: [Vector3<f64>; 4] = std::array::from_fn(|i| rotors[i].origin - com);
        let arms: Vec<f64> = hubs.iter().flat_map(|h| [h.x.abs(), h.y.abs()]).collect();
        let l = arms.iter().sum::<f64>() / arms.len() as f64;
        let mut warnings: Vec<String> = self.notes.clone();
        warnings.extend(self.parts.iter().filter(|p| p.mass == 0.0).map(|p| {
            format!(
                "part {} has no mass properties; it counts as massless",
                p.name
            )
        }));
        if arms.iter().any(|a| (a - l).abs() > 0.01 * l) {
            warnings.push(format!(
                "the rotor hubs are not symmetric about the centre of mass (arms {:?} m); the plant uses their mean l = {l:.6} m",
                arms.iter().map(|a| (a * 1e6).round() / 1e6).collect::<Vec<_>>()
            ));
        }
        let default_spin = [1.0, 1.0, -1.0, -1.0];
        let spin: [f64; 4] = std::array::from_fn(|i| rotors[i].spin.unwrap_or(default_spin[i]));
        if rotors.iter().any(|r| r.spin.is_none()) {
            warnings.push("the CAD gives no spin directions: assumed rotors 1, 2 counter-clockwise and 3, 4 clockwise (the numbering of docs/conventions.md)".into());
        }
        if spin != default_spin {
            return Err(Error::msg(format!(
                "spin directions {spin:?} for rotors 1..4 do not match the plant's rotor map (1, 2 CCW; 3, 4 CW)"
            )));
        }
        let rotor_inertias: Vec<f64> = rotors
            .iter()
            .map(|r| {
                let a = r.axis.normalize();
                (a.transpose() * self.parts[r.part].inertia * a)[(0, 0)]
            })
            .collect();
        let rotor_inertia = rotor_inertias.iter().sum::<f64>() / 4.0;
        let rotor_parts: Vec<usize> = rotors.iter().map(|r| r.part).collect();
        let shift = |tri: &[Point3<f64>; 3], by: &Vector3<f64>| tri.map(|p| p - by);
        let body_mesh = self
            .parts
            .iter()
            .enumerate()
            .filter(|(i, _)| !rotor_parts.contains(i))
            .flat_map(|(_, p)| p.mesh.iter().map(|t| shift(t, &com.coords)))
            .collect();
        let rotor_mesh = self.parts[rotors[0].part]
            .mesh
            .iter()
            .map(|t| shift(t, &rotors[0].origin.coords))
            .collect();
        Ok(Vehicle {
            mass,
            com,
            inertia,
            hubs,
            l,
            spin,
            rotor_inertia,
            body_mesh,
            rotor_mesh,
            warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(name: &str, m: f64, at: [f64; 3]) -> Part {
        Part {
            name: name.into(),
            mass: m,
            com: Point3::from(at),
            inertia: Matrix3::zeros(),
            mesh: vec![],
        }
    }

    #[test]
    fn point_masses_aggregate_by_the_parallel_axis_theorem() {
        let mut a = Assembly::default();
        a.parts.push(point("body", 1.0, [0.0, 0.0, 0.0]));
        for (i, (x, y)) in [(-0.2, -0.2), (0.2, 0.2), (-0.2, 0.2), (0.2, -0.2)]
            .iter()
            .enumerate()
        {
            a.parts.push(point(&format!("r{i}"), 0.1, [*x, *y, 0.05]));
            a.rotors.push(RotorJoint {
                name: format!("j{i}"),
                origin: Point3::new(*x, *y, 0.05),
                axis: Vector3::z(),
                part: i + 1,
                spin: None,
            });
        }
        let v = a.vehicle().unwrap();
        assert!((v.mass - 1.4).abs() < 1e-15);
        let zc = 0.4 * 0.05 / 1.4;
        assert!((v.com.z - zc).abs() < 1e-15);
        // Jz: four 0.1 kg points at radius² = 0.08.
        assert!((v.inertia[(2, 2)] - 4.0 * 0.1 * 0.08).abs() < 1e-12);
        assert!((v.l - 0.2).abs() < 1e-12);
        assert_eq!(v.warnings.len(), 1, "{:?}", v.warnings); // spin assumed
        assert!((v.hubs[1] - Vector3::new(0.2, 0.2, 0.05 - zc)).norm() < 1e-12);
    }

    #[test]
    fn three_rotors_are_not_a_quadrotor() {
        let mut a = Assembly::default();
        a.parts.push(point("body", 1.0, [0.0; 3]));
        for i in 0..3 {
            a.rotors.push(RotorJoint {
                name: format!("j{i}"),
                origin: Point3::new(0.1 * i as f64, 0.0, 0.0),
                axis: Vector3::z(),
                part: 0,
                spin: None,
            });
        }
        let err = a.vehicle().unwrap_err().to_string();
        assert!(err.contains("found 3 among: j0"), "{err}");
    }
}
