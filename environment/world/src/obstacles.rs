//! Obstacles and their signed distances, and the world description they are read from.
//!
//! A world is a list of obstacles in TOML or JSON, inertial frame (z up), metres:
//!
//! ```toml
//! [[obstacle]]
//! name = "pole"
//! shape = "cylinder"     # vertical: axis at center = [x, y], from bottom to top
//! center = [0.0, 0.0]
//! radius = 0.15
//! bottom = 0.0
//! top = 3.0
//!
//! [[obstacle]]
//! name = "crate"
//! shape = "box"          # center = [x, y, z], size = full edge lengths, yaw in degrees
//! center = [4.5, 0.0, 0.5]
//! size = [1.0, 1.0, 1.0]
//! yaw = 30.0
//!
//! [[obstacle]]
//! shape = "sphere"       # name optional: "sphere 3" then
//! center = [0.0, 4.5, 1.5]
//! radius = 0.4
//! ```
//!
//! JSON is the same document: `{"obstacle": [{"shape": "box", ...}, ...]}`.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum Shape {
    /// A box of edge lengths `size` centred at `center`, turned by `yaw` degrees about z.
    Box {
        center: [f64; 3],
        size: [f64; 3],
        #[serde(default)]
        yaw: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
    /// A vertical cylinder: axis through `center` (x, y), from z = `bottom` to `top`.
    Cylinder {
        center: [f64; 2],
        radius: f64,
        #[serde(default)]
        bottom: f64,
        top: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
    Sphere {
        center: [f64; 3],
        radius: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
}

/// An obstacle with its name (its own, or "SHAPE k" by its place in the list); as JSON
/// the shape's fields beside the name: `{"name": "pole", "shape": "cylinder", ...}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    pub name: String,
    #[serde(flatten)]
    pub shape: Shape,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Document {
    #[serde(default)]
    obstacle: Vec<Shape>,
}

/// The obstacles of a world description, TOML or JSON (JSON when it starts with `{`).
pub fn parse(text: &str) -> Result<Vec<Obstacle>, String> {
    let doc: Document = if text.trim_start().starts_with('{') {
        serde_json::from_str(text).map_err(|e| format!("world (JSON): {e}"))?
    } else {
        toml::from_str(text).map_err(|e| format!("world (TOML): {e}"))?
    };
    let mut list = Vec::new();
    for (k, mut shape) in doc.obstacle.into_iter().enumerate() {
        // The name moves to the obstacle.
        let (kind, name) = match &mut shape {
            Shape::Box { name, .. } => ("box", name.take()),
            Shape::Cylinder { name, .. } => ("cylinder", name.take()),
            Shape::Sphere { name, .. } => ("sphere", name.take()),
        };
        let name = name.unwrap_or_else(|| format!("{kind} {}", k + 1));
        check(&name, &shape)?;
        list.push(Obstacle { name, shape });
    }
    Ok(list)
}

fn check(name: &str, shape: &Shape) -> Result<(), String> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let bad = |what: &str| Err(format!("obstacle \"{name}\": {what}"));
    match shape {
        Shape::Box {
            center, size, yaw, ..
        } => {
            if !finite(center) || !finite(&[*yaw]) {
                return bad("center and yaw must be finite");
            }
            if !size.iter().all(|s| s.is_finite() && *s > 0.0) {
                return bad("every edge of size must be positive");
            }
        }
        Shape::Cylinder {
            center,
            radius,
            bottom,
            top,
            ..
        } => {
            if !finite(center) || !finite(&[*bottom, *top]) {
                return bad("center, bottom and top must be finite");
            }
            if !(radius.is_finite() && *radius > 0.0) {
                return bad("radius must be positive");
            }
            if top <= bottom {
                return bad("top must be above bottom");
            }
        }
        Shape::Sphere { center, radius, .. } => {
            if !finite(center) {
                return bad("center must be finite");
            }
            if !(radius.is_finite() && *radius > 0.0) {
                return bad("radius must be positive");
            }
        }
    }
    Ok(())
}

/// The distance from `q` (per axis, beyond a box's half extents) out of the box, or
/// minus the depth inside it.
fn box_distance(q: &[f64]) -> f64 {
    let outside = q.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
    let inside = q.iter().copied().fold(f64::NEG_INFINITY, f64::max).min(0.0);
    outside + inside
}

impl Shape {
    /// The signed distance from point `p` to the surface: positive outside, negative
    /// inside (exact for each of the three shapes).
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        match self {
            Shape::Sphere { center, radius, .. } => {
                let d: f64 = (0..3).map(|i| (p[i] - center[i]).powi(2)).sum();
                d.sqrt() - radius
            }
            Shape::Box {
                center, size, yaw, ..
            } => {
                let (s, c) = yaw.to_radians().sin_cos();
                let (dx, dy) = (p[0] - center[0], p[1] - center[1]);
                // p in the box's frame: turned back by yaw.
                let local = [c * dx + s * dy, -s * dx + c * dy, p[2] - center[2]];
                let q: Vec<f64> = (0..3).map(|i| local[i].abs() - size[i] / 2.0).collect();
                box_distance(&q)
            }
            Shape::Cylinder {
                center,
                radius,
                bottom,
                top,
                ..
            } => {
                let r = (p[0] - center[0]).hypot(p[1] - center[1]);
                let mid = (bottom + top) / 2.0;
                box_distance(&[r - radius, (p[2] - mid).abs() - (top - bottom) / 2.0])
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const COURSE: &str = r#"
[[obstacle]]
name = "pole"
shape = "cylinder"
center = [1.0, 2.0]
radius = 0.5
top = 3.0

[[obstacle]]
shape = "box"
center = [0.0, 0.0, 1.0]
size = [2.0, 4.0, 2.0]
yaw = 90.0

[[obstacle]]
shape = "sphere"
center = [5.0, 5.0, 5.0]
radius = 1.0
"#;

    #[test]
    fn toml_and_json_give_the_same_obstacles() {
        let a = parse(COURSE).unwrap();
        let json = r#"{"obstacle": [
            {"name": "pole", "shape": "cylinder", "center": [1, 2], "radius": 0.5, "top": 3},
            {"shape": "box", "center": [0, 0, 1], "size": [2, 4, 2], "yaw": 90},
            {"shape": "sphere", "center": [5, 5, 5], "radius": 1}]}"#;
        assert_eq!(a, parse(json).unwrap());
        let names: Vec<&str> = a.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["pole", "box 2", "sphere 3"]);
        assert!(parse("").unwrap().is_empty());
        // As JSON, the name beside the shape's fields.
        let out = serde_json::to_value(&a[0]).unwrap();
        assert_eq!(out["name"], "pole");
        assert_eq!(out["shape"], "cylinder");
        assert_eq!(out["radius"], 0.5);
    }

    #[test]
    fn bad_worlds_say_what_is_wrong() {
        let e =
            parse("[[obstacle]]\nshape = \"sphere\"\ncenter = [0, 0, 0]\nradius = -1").unwrap_err();
        assert!(e.contains("radius must be positive"), "{e}");
        let e = parse("[[obstacle]]\nshape = \"cone\"").unwrap_err();
        assert!(e.contains("cone"), "{e}");
        let e =
            parse("[[obstacle]]\nshape = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\ncolour = 2")
                .unwrap_err();
        assert!(e.contains("colour"), "{e}");
        let e = parse(
            "[[obstacle]]\nshape = \"cylinder\"\ncenter = [0, 0]\nradius = 1\nbottom = 2\ntop = 1",
        )
        .unwrap_err();
        assert!(e.contains("top must be above bottom"), "{e}");
    }

    /// Distances against the geometry worked by hand: faces, edges, corners, inside.
    #[test]
    fn signed_distances_are_exact() {
        let w = parse(COURSE).unwrap();
        let (pole, crate_, ball) = (&w[0].shape, &w[1].shape, &w[2].shape);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        // Cylinder: beside the side, above the top, beyond the rim's edge, inside.
        assert!(close(pole.distance([3.0, 2.0, 1.0]), 1.5));
        assert!(close(pole.distance([1.0, 2.0, 4.0]), 1.0));
        assert!(close(pole.distance([1.0 + 3.5, 2.0, 7.0]), 5.0)); // 3-4-5 off the rim
        assert!(close(pole.distance([1.0, 2.2, 1.0]), -0.3));
        assert!(close(pole.distance([1.0, 2.0, 2.9]), -0.1));
        // Box 2 × 4 × 2 turned 90°: 4 m along x, 2 m along y.
        assert!(close(crate_.distance([3.0, 0.0, 1.0]), 1.0));
        assert!(close(crate_.distance([0.0, 2.0, 1.0]), 1.0));
        assert!(close(crate_.distance([5.0, 3.0, 1.0]), 13.0f64.sqrt())); // corner edge
        assert!(close(crate_.distance([0.0, 0.0, 1.5]), -0.5));
        // Sphere.
        assert!(close(ball.distance([5.0, 5.0, 8.0]), 2.0));
        assert!(close(ball.distance([5.0, 5.0, 5.0]), -1.0));
    }
}
