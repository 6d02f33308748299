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

/// The point of a surface nearest a point `p`, the surface's outward unit normal there
/// and the signed distance from `p` (positive outside): outside, `p = point +
/// distance · normal`; inside, `normal` is that of the nearest face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    pub point: [f64; 3],
    pub normal: [f64; 3],
    pub distance: f64,
}

/// The nearest point of an axis-aligned box of half extents `h` (centred on the origin)
/// to `p`, in `N` dimensions: the point, the normal and the signed distance.
fn box_nearest<const N: usize>(p: [f64; N], h: [f64; N]) -> ([f64; N], [f64; N], f64) {
    let q: [f64; N] = std::array::from_fn(|i| p[i].abs() - h[i]);
    let sign = |x: f64| if x < 0.0 { -1.0 } else { 1.0 };
    if q.iter().any(|&v| v > 0.0) {
        let point: [f64; N] = std::array::from_fn(|i| p[i].clamp(-h[i], h[i]));
        let diff: [f64; N] = std::array::from_fn(|i| p[i] - point[i]);
        let d = diff.iter().map(|v| v * v).sum::<f64>().sqrt();
        (point, diff.map(|v| v / d), d)
    } else {
        // Inside: out through the nearest face.
        let i = (0..N).max_by(|&a, &b| q[a].total_cmp(&q[b])).unwrap_or(0);
        let mut point = p;
        point[i] = sign(p[i]) * h[i];
        let normal: [f64; N] = std::array::from_fn(|j| if j == i { sign(p[i]) } else { 0.0 });
        (point, normal, q[i])
    }
}

/// The smallest root t ≥ 0 of a·t² + 2b·t + c = 0 (a > 0), if any.
fn first_root(a: f64, b: f64, c: f64) -> Option<f64> {
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / a;
    (t >= 0.0).then_some(t)
}

impl Shape {
    /// The nearest point of the surface to `p`, its normal and the signed distance
    /// (exact for each of the three shapes).
    pub fn nearest(&self, p: [f64; 3]) -> Nearest {
        match self {
            Shape::Sphere { center, radius, .. } => {
                let diff: [f64; 3] = std::array::from_fn(|i| p[i] - center[i]);
                let r = diff.iter().map(|v| v * v).sum::<f64>().sqrt();
                // At the centre every direction is nearest: up.
                let normal = if r > 0.0 {
                    diff.map(|v| v / r)
                } else {
                    [0.0, 0.0, 1.0]
                };
                Nearest {
                    point: std::array::from_fn(|i| center[i] + radius * normal[i]),
                    normal,
                    distance: r - radius,
                }
            }
            Shape::Box {
                center, size, yaw, ..
            } => {
                let (s, c) = yaw.to_radians().sin_cos();
                let (dx, dy) = (p[0] - center[0], p[1] - center[1]);
                let local = [c * dx + s * dy, -s * dx + c * dy, p[2] - center[2]];
                let (point, normal, distance) = box_nearest(local, size.map(|v| v / 2.0));
                // Back to the inertial frame: turned by yaw.
                let turn = |v: [f64; 3]| [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]];
                let pt = turn(point);
                Nearest {
                    point: [pt[0] + center[0], pt[1] + center[1], pt[2] + center[2]],
                    normal: turn(normal),
                    distance,
                }
            }
            Shape::Cylinder {
                center,
                radius,
                bottom,
                top,
                ..
            } => {
                let (dx, dy) = (p[0] - center[0], p[1] - center[1]);
                let r = dx.hypot(dy);
                // The radial direction (on the axis: along x).
                let u = if r > 0.0 {
                    [dx / r, dy / r]
                } else {
                    [1.0, 0.0]
                };
                let mid = (bottom + top) / 2.0;
                // In the half-plane through the axis and p, the cylinder is a rectangle
                // of half extents (radius, height / 2) centred on (0, mid); p is at r ≥ 0.
                let (point, normal, distance) =
                    box_nearest([r, p[2] - mid], [*radius, (top - bottom) / 2.0]);
                Nearest {
                    point: [
                        center[0] + point[0] * u[0],
                        center[1] + point[0] * u[1],
                        mid + point[1],
                    ],
                    normal: [normal[0] * u[0], normal[0] * u[1], normal[1]],
                    distance,
                }
            }
        }
    }

    /// Where a ray from `o` along the unit vector `d` first meets the surface: the
    /// distance t ≥ 0 along it (0 from inside), or none.
    pub fn ray(&self, o: [f64; 3], d: [f64; 3]) -> Option<f64> {
        if self.distance(o) <= 0.0 {
            return Some(0.0);
        }
        match self {
            Shape::Sphere { center, radius, .. } => {
                let oc: [f64; 3] = std::array::from_fn(|i| o[i] - center[i]);
                let b = (0..3).map(|i| oc[i] * d[i]).sum();
                let c = oc.iter().map(|v| v * v).sum::<f64>() - radius * radius;
                first_root(1.0, b, c)
            }
            Shape::Box {
                center, size, yaw, ..
            } => {
                let (s, c) = yaw.to_radians().sin_cos();
                let back = |v: [f64; 3]| [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]];
                let lo = back(std::array::from_fn(|i| o[i] - center[i]));
                let ld = back(d);
                // Slabs (Kay and Kajiya): the ray's interval inside each pair of faces.
                let (mut enter, mut leave) = (0.0f64, f64::INFINITY);
                for i in 0..3 {
                    let h = size[i] / 2.0;
                    if ld[i] == 0.0 {
                        if lo[i].abs() > h {
                            return None;
                        }
                        continue;
                    }
                    let (t1, t2) = ((-h - lo[i]) / ld[i], (h - lo[i]) / ld[i]);
                    enter = enter.max(t1.min(t2));
                    leave = leave.min(t1.max(t2));
                }
                (enter <= leave).then_some(enter)
            }
            Shape::Cylinder {
                center,
                radius,
                bottom,
                top,
                ..
            } => {
                let (ox, oy) = (o[0] - center[0], o[1] - center[1]);
                let at = |t: f64| [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
                let mut hits = Vec::with_capacity(3);
                // The side.
                let a = d[0] * d[0] + d[1] * d[1];
                if a > 0.0 {
                    let b = ox * d[0] + oy * d[1];
                    let c = ox * ox + oy * oy - radius * radius;
                    if let Some(t) = first_root(a, b, c) {
                        let z = at(t)[2];
                        if (*bottom..=*top).contains(&z) {
                            hits.push(t);
                        }
                    }
                }
                // The two caps.
                if d[2] != 0.0 {
                    for cap in [*bottom, *top] {
                        let t = (cap - o[2]) / d[2];
                        let q = at(t);
                        if t >= 0.0 && (q[0] - center[0]).hypot(q[1] - center[1]) <= *radius {
                            hits.push(t);
                        }
                    }
                }
                hits.into_iter().min_by(f64::total_cmp)
            }
        }
    }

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

    /// Nearest points and normals worked by hand, and their distance the same as
    /// `distance`'s everywhere on a grid around each shape.
    #[test]
    fn nearest_points_and_normals_are_exact() {
        let w = parse(COURSE).unwrap();
        let (pole, crate_, ball) = (&w[0].shape, &w[1].shape, &w[2].shape);
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12);
        // Beside the pole, above it, inside near the top cap.
        let n = pole.nearest([3.0, 2.0, 1.0]);
        assert!(close(n.point, [1.5, 2.0, 1.0]) && close(n.normal, [1.0, 0.0, 0.0]));
        let n = pole.nearest([1.0, 2.0, 4.0]);
        assert!(close(n.point, [1.0, 2.0, 3.0]) && close(n.normal, [0.0, 0.0, 1.0]));
        let n = pole.nearest([1.0, 2.0, 2.9]);
        assert!(close(n.point, [1.0, 2.0, 3.0]) && (n.distance + 0.1).abs() < 1e-12);
        // The box turned 90°: its long side along x; beyond its +y face, off a corner edge.
        let n = crate_.nearest([0.0, 2.0, 1.0]);
        assert!(close(n.point, [0.0, 1.0, 1.0]) && close(n.normal, [0.0, 1.0, 0.0]));
        let n = crate_.nearest([5.0, 3.0, 1.0]);
        assert!(close(n.point, [2.0, 1.0, 1.0]));
        let s = 13.0f64.sqrt();
        assert!(close(n.normal, [3.0 / s, 2.0 / s, 0.0]));
        let n = ball.nearest([5.0, 5.0, 8.0]);
        assert!(close(n.point, [5.0, 5.0, 6.0]) && close(n.normal, [0.0, 0.0, 1.0]));
        for o in &w {
            for i in -8..=8 {
                for j in -8..=8 {
                    for k in -2..=8 {
                        let p = [i as f64 * 0.7, j as f64 * 0.7, k as f64 * 0.7];
                        let n = o.shape.nearest(p);
                        assert!((n.distance - o.shape.distance(p)).abs() < 1e-12);
                        // Outside, p is the point moved out along the normal.
                        if n.distance > 0.0 {
                            let back: [f64; 3] =
                                std::array::from_fn(|a| n.point[a] + n.distance * n.normal[a]);
                            assert!(close(back, p), "{p:?}: {n:?}");
                        }
                    }
                }
            }
        }
    }

    /// Rays against hits worked by hand: each shape's faces, a miss, from inside.
    #[test]
    fn rays_meet_the_surfaces_where_they_are() {
        let w = parse(COURSE).unwrap();
        let (pole, crate_, ball) = (&w[0].shape, &w[1].shape, &w[2].shape);
        let hit = |s: &Shape, o: [f64; 3], d: [f64; 3]| s.ray(o, d);
        // The pole's side, its top cap from above, a ray passing over it, from inside.
        assert_eq!(hit(pole, [4.0, 2.0, 1.0], [-1.0, 0.0, 0.0]), Some(2.5));
        assert_eq!(hit(pole, [1.2, 2.0, 5.0], [0.0, 0.0, -1.0]), Some(2.0));
        assert_eq!(hit(pole, [4.0, 2.0, 3.5], [-1.0, 0.0, 0.0]), None);
        assert_eq!(hit(pole, [4.0, 2.0, 1.0], [1.0, 0.0, 0.0]), None);
        assert_eq!(hit(pole, [1.0, 2.0, 1.0], [1.0, 0.0, 0.0]), Some(0.0));
        // The box (±2 in x, ±1 in y, 0 to 2 in z): its +y face, from below, a miss.
        assert_eq!(hit(crate_, [0.5, 4.0, 1.0], [0.0, -1.0, 0.0]), Some(3.0));
        assert_eq!(hit(crate_, [1.5, 0.5, -1.0], [0.0, 0.0, 1.0]), Some(1.0));
        assert_eq!(hit(crate_, [2.5, 4.0, 1.0], [0.0, -1.0, 0.0]), None);
        // The sphere, head on and diagonally through its centre.
        assert_eq!(hit(ball, [5.0, 5.0, 9.0], [0.0, 0.0, -1.0]), Some(3.0));
        let r = 0.5f64.sqrt();
        let t = hit(ball, [2.0, 2.0, 5.0], [r, r, 0.0]).unwrap();
        assert!((t - (18.0f64.sqrt() - 1.0)).abs() < 1e-12);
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
