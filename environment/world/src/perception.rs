//! What each vehicle perceives of the world: the range-finder rays in its body frame and
//! how they are cast.

use crate::obstacles::{Obstacle, Shape};

/// How many rays a vehicle may carry (FMI 2.0 fixes the variables: the World has this
/// many per vehicle and `ray_directions` says how many are in use).
pub const MAX_RAYS: usize = 8;

/// ArduPilot's rangefinder layout of its JSON simulator interface, `rng_1` … `rng_6`:
/// forward, right, back, left, up, down, in the body frame (x forward, y left, z up).
pub const ARDUPILOT_RAYS: &str = "1 0 0; 0 -1 0; -1 0 0; 0 1 0; 0 0 1; 0 0 -1";

/// The ray directions of a `ray_directions` text ("x y z; x y z; …", body frame), each
/// made a unit vector. Empty: no rays.
pub fn directions(text: &str) -> Result<Vec<[f64; 3]>, String> {
    let mut list = Vec::new();
    for (j, item) in text.split(';').map(str::trim).enumerate() {
        if item.is_empty() {
            continue;
        }
        let v: Vec<f64> = item
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("ray_directions: ray {} \"{item}\": {e}", j + 1))?;
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if v.len() != 3 || !n.is_finite() || n == 0.0 {
            return Err(format!(
                "ray_directions: ray {} \"{item}\" must be three numbers x y z, not all 0",
                j + 1
            ));
        }
        list.push([v[0] / n, v[1] / n, v[2] / n]);
    }
    if list.len() > MAX_RAYS {
        return Err(format!(
            "ray_directions: {} rays, at most {MAX_RAYS}",
            list.len()
        ));
    }
    Ok(list)
}

/// `v` (body frame) in the inertial frame, for ZYX Euler angles: R = Rz(ψ)·Ry(θ)·Rx(φ).
pub fn to_inertial([phi, theta, psi]: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let r = [
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ];
    std::array::from_fn(|i| (0..3).map(|j| r[i][j] * v[j]).sum())
}

/// The distance along the ray from `o` in direction `d` (unit, inertial) to the first
/// thing it meets: an obstacle, the ground (z = 0) or another vehicle's sphere of
/// `radius` (centres in `others`); infinite if nothing.
pub fn cast(
    o: [f64; 3],
    d: [f64; 3],
    obstacles: &[Obstacle],
    others: &[[f64; 3]],
    radius: f64,
) -> f64 {
    let ground = if o[2] <= 0.0 {
        Some(0.0)
    } else if d[2] < 0.0 {
        Some(-o[2] / d[2])
    } else {
        None
    };
    let vehicles = others.iter().filter_map(|c| {
        (radius > 0.0)
            .then(|| {
                Shape::Sphere {
                    center: *c,
                    radius,
                    name: None,
                }
                .ray(o, d)
            })
            .flatten()
    });
    obstacles
        .iter()
        .filter_map(|ob| ob.shape.ray(o, d))
        .chain(ground)
        .chain(vehicles)
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ardupilots_layout_is_the_default_six() {
        let d = directions(ARDUPILOT_RAYS).unwrap();
        assert_eq!(d.len(), 6);
        assert_eq!(d[1], [0.0, -1.0, 0.0], "rng_2 looks right");
        assert_eq!(d[5], [0.0, 0.0, -1.0], "rng_6 looks down");
        assert!((directions("1 1 0").unwrap()[0][0] - 0.5f64.sqrt()).abs() < 1e-15);
        assert!(directions("").unwrap().is_empty());
        assert!(directions("1 0").unwrap_err().contains("ray 1"));
        assert!(directions("0 0 0").unwrap_err().contains("not all 0"));
        assert!(
            directions(&["1 0 0"; 9].join(";"))
                .unwrap_err()
                .contains("at most 8")
        );
    }

    #[test]
    fn a_yawed_vehicle_looks_forward_along_its_heading() {
        let f = to_inertial([0.0, 0.0, std::f64::consts::FRAC_PI_2], [1.0, 0.0, 0.0]);
        assert!((f[0]).abs() < 1e-15 && (f[1] - 1.0).abs() < 1e-15);
        // Pitched nose down (θ > 0 turns x_b towards −z).
        let f = to_inertial([0.0, 0.3, 0.0], [1.0, 0.0, 0.0]);
        assert!((f[2] + 0.3f64.sin()).abs() < 1e-15);
    }

    #[test]
    fn the_ground_and_other_vehicles_are_seen() {
        let down = [0.0, 0.0, -1.0];
        assert_eq!(cast([0.0, 0.0, 2.0], down, &[], &[], 0.45), 2.0);
        assert_eq!(
            cast([0.0, 0.0, 2.0], [1.0, 0.0, 0.0], &[], &[], 0.45),
            f64::INFINITY
        );
        let other = [[3.0, 0.0, 2.0]];
        assert!((cast([0.0, 0.0, 2.0], [1.0, 0.0, 0.0], &[], &other, 0.45) - 2.55).abs() < 1e-12);
    }
}
