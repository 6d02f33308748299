use super::*;

const SOURCE: Coefficients = Coefficients::SOURCE;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1e-300)
}

/// gym-pybullet-drones' `_downwash` for one pair, written as the source writes it.
fn source_force(dz: f64, dxy: f64) -> f64 {
    let (r, c1, c2, c3) = (2.31348e-2, 2267.18, 0.16, -0.11);
    if dz > 0.0 && dxy < 10.0 {
        let alpha = c1 * (r / (4.0 * dz)) * (r / (4.0 * dz));
        let beta = c2 * dz + c3;
        -alpha * (-0.5 * (dxy / beta) * (dxy / beta)).exp()
    } else {
        0.0
    }
}

fn downwash(positions: &[[f64; 3]]) -> Downwash {
    let mut d = Downwash::new();
    d.params.vehicles = positions.len() as i32;
    d.validate().unwrap();
    for (s, p) in d.slots.iter_mut().zip(positions) {
        s.position = *p;
    }
    d.initialize(0.0, &Logger::silent()).unwrap();
    d
}

/// Worked by hand: R/4 = 5.7837e-3 m, (R/4)² = 3.34512e-5 m², times C1 = 2267.18 N:
/// α = 0.0758399 N at Δz = 1 m, where β = 0.16 − 0.11 = 0.05 m; one β aside the force is
/// α·e^(−1/2) = 0.0459992 N.
#[test]
fn the_force_is_the_hand_worked_one() {
    assert!(close(SOURCE.force(1.0, 0.0), -0.0758399, 1e-6));
    assert!(close(SOURCE.force(1.0, 0.05), -0.0459992, 1e-6));
    // Δz = 2 m: α/4, β = 0.21 m.
    let expected = -0.0758399 / 4.0 * (-0.5f64 * (0.2 / 0.21f64).powi(2)).exp();
    assert!(close(SOURCE.force(2.0, 0.2), expected, 1e-6));
}

#[test]
fn the_force_is_the_sources_formula() {
    for dz in [0.05, 0.3, 0.5, 0.9, 1.0, 1.7, 3.0, 8.0] {
        for dxy in [0.0, 0.01, 0.05, 0.2, 1.0, 4.0, 9.99] {
            let (ours, theirs) = (SOURCE.force(dz, dxy), source_force(dz, dxy));
            assert!(
                close(ours, theirs, 1e-13),
                "dz {dz} dxy {dxy}: {ours} vs {theirs}"
            );
            assert!(ours <= 0.0, "the wake pushes down");
        }
    }
}

#[test]
fn the_force_is_zero_from_below_level_or_beyond_the_cutoff() {
    for dxy in [0.0, 0.1, 1.0] {
        assert_eq!(SOURCE.force(0.0, dxy), 0.0);
        assert_eq!(SOURCE.force(-0.5, dxy), 0.0);
    }
    assert_eq!(SOURCE.force(1.0, 10.0), 0.0);
    assert!(SOURCE.force(1.0, 9.99) <= 0.0);
    // A vehicle below feels the one above; the one above feels nothing.
    let d = downwash(&[[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]]);
    assert!(close(d.slots[0].force, -0.0758399, 1e-6));
    assert_eq!(d.slots[1].force, 0.0);
    assert_eq!(d.slots[1].wind, [0.0; 3]);
    // Level: neither.
    let d = downwash(&[[0.0, 0.0, 1.0], [0.1, 0.0, 1.0]]);
    assert_eq!((d.slots[0].force, d.slots[1].force), (0.0, 0.0));
}

/// Where the wake's width is 0 (Δz = 0.6875 m) the source divides 0 by 0 directly below;
/// here the force is −α there and 0 beside it.
#[test]
fn the_zero_width_wake_is_a_number() {
    let dz = 0.11 / 0.16;
    let alpha = 2267.18 * (2.31348e-2f64 / (4.0 * dz)).powi(2);
    assert!(close(SOURCE.force(dz, 0.0), -alpha, 1e-12));
    assert_eq!(SOURCE.force(dz, 1e-3), 0.0);
}

#[test]
fn several_vehicles_above_add() {
    let below = [0.0, 0.0, 1.0];
    let above = [[0.02, 0.0, 2.0], [0.0, -0.1, 1.5], [0.3, 0.3, 2.5]];
    let mut all = vec![below];
    all.extend(above);
    let d = downwash(&all);
    let sum: f64 = above
        .iter()
        .map(|q| source_force(q[2] - below[2], q[0].hypot(q[1])))
        .sum();
    assert!(close(d.slots[0].force, sum, 1e-12), "{}", d.slots[0].force);
    // The wind carries the sum, not a sum of winds.
    let conversion = Conversion::default();
    assert!(close(d.slots[0].wind[2], conversion.wind_for(sum), 1e-15));
    // The top vehicle feels nothing; slots not in use read 0.
    assert_eq!(d.slots[3].force, 0.0);
    assert_eq!(d.slots[4].wind, [0.0; 3]);
}

#[test]
fn off_means_no_wind_and_no_force() {
    let mut d = Downwash::new();
    d.params.vehicles = 2;
    d.params.enabled = false;
    d.slots[1].position = [0.0, 0.0, 1.0];
    d.initialize(0.0, &Logger::silent()).unwrap();
    assert!(d.slots.iter().all(|s| s.force == 0.0 && s.wind == [0.0; 3]));
}

/// The conversion inverts the plant's hover law exactly, and at small forces is the
/// linearised 1/(4 ω_h k_z): 1.0453 N per m/s for the seed airframe and the demos' k_z.
#[test]
fn the_wind_inverts_the_hover_law() {
    let c = Conversion::default();
    assert!(close(c.hover_rotor_speed(), 442.9447, 1e-6));
    assert!(close(c.sensitivity(), 4.0 * 442.944_691_807 * 5.9e-4, 1e-9));
    for f in [-50.0, -1.0, -0.0758, -1e-6, 0.0, 1e-6, 0.3, 20.0] {
        let w = c.wind_for(f);
        assert!(
            (c.vertical_force(w) - f).abs() <= 1e-12 * f.abs().max(1.0),
            "{f}: {w}"
        );
        assert!(w * f >= 0.0, "the wind has the force's sign");
    }
    assert!(close(c.wind_for(-1e-6), -1e-6 / c.sensitivity(), 1e-6));
    // Body drag only, or rotor drag only.
    let body = Conversion {
        rotor_drag_axial: 0.0,
        ..c
    };
    assert!(close(body.wind_for(-0.018), -1.0, 1e-12));
    let rotor = Conversion { drag_z: 0.0, ..c };
    assert!(close(rotor.wind_for(-2.0), -2.0 / c.sensitivity(), 1e-12));
    // Forces near the largest number do not lose their root.
    assert!(c.wind_for(-1e300).is_finite() && c.wind_for(-1e300) < -1e150);
}

/// The plant's own aerodynamics (plant::aero, the demos' coefficients), hovering level in
/// the Downwash's wind, feel the Downwash's force.
#[test]
fn the_plant_feels_the_force_the_wind_carries() {
    use nalgebra::{Matrix3, Vector3};
    let frame = airframe::TABLE1;
    let aero = plant::aero::Aero {
        body_drag: [0.009, 0.009, 0.018],
        rotor_drag: 3e-4,
        rotor_drag_axial: 5.9e-4,
        ..Default::default()
    };
    let conversion = Conversion {
        m: frame.m,
        kb: frame.kb,
        g: frame.g,
        rotor_drag_axial: aero.rotor_drag_axial,
        drag_z: aero.body_drag[2],
    };
    let omega = [frame.hover_speed(); 4];
    let feel = |wind_z: f64, r: &Matrix3<f64>| {
        let air = plant::aero::Air {
            aero,
            wind: Vector3::new(0.0, 0.0, wind_z),
        };
        let (f, m) = air.wrench(
            &frame,
            r,
            &Vector3::zeros(),
            &Vector3::zeros(),
            5.0,
            &omega,
            None,
        );
        (r * f, m)
    };
    for force in [-0.0758399, -0.3, -2.0, -10.0] {
        let w = conversion.wind_for(force);
        let (f, m) = feel(w, &Matrix3::identity());
        assert!(close(f.z, force, 1e-12), "{force}: {f}");
        assert!(f.xy().norm() < 1e-15 && m.norm() < 1e-15, "{f} {m}");
    }
    // Tilted 10°, the vertical force is that within 2 %, and some of it turns sideways.
    let tilted = airframe::rotation_zyx(0.1745, 0.0, 0.0);
    let (f, _) = feel(conversion.wind_for(-0.3), &tilted);
    assert!(close(f.z, -0.3, 0.02), "{f}");
}

#[test]
fn bad_parameters_are_refused_with_their_names() {
    let refused = |change: &dyn Fn(&mut Parameters), words: &str| {
        let mut d = Downwash::new();
        change(&mut d.params);
        let e = d.validate().unwrap_err();
        assert!(e.0.contains(words), "{e}");
    };
    refused(&|p| p.vehicles = 17, "1 to 16");
    refused(&|p| p.vehicles = 0, "1 to 16");
    refused(&|p| p.coefficients.prop_radius = 0.0, "prop_radius");
    refused(&|p| p.coefficients.cutoff = f64::NAN, "cutoff");
    refused(&|p| p.coefficients.dw_coeff_1 = -1.0, "dw_coeff_1");
    refused(&|p| p.coefficients.dw_coeff_3 = f64::INFINITY, "dw_coeff_3");
    refused(&|p| p.conversion.kb = 0.0, "kb");
    refused(
        &|p| {
            p.conversion.rotor_drag_axial = 0.0;
            p.conversion.drag_z = 0.0;
        },
        "feels no vertical wind",
    );
    refused(&|p| p.conversion.m = 1e308, "too large");
    // Off, the conversion need not carry anything.
    let mut d = Downwash::new();
    d.params.enabled = false;
    d.params.conversion.rotor_drag_axial = 0.0;
    d.params.conversion.drag_z = 0.0;
    d.validate().unwrap();
}

#[test]
fn an_overflowing_force_is_an_error_not_a_panic() {
    let mut d = Downwash::new();
    d.params.vehicles = 2;
    d.slots[1].position = [0.0, 0.0, 1e-160];
    let e = d.initialize(0.0, &Logger::silent()).unwrap_err();
    assert!(e.0.contains("min_delta_z"), "{e}");
    d.params.coefficients.min_delta_z = 0.01;
    d.initialize(0.0, &Logger::silent()).unwrap();
    assert!(close(
        d.slots[0].force,
        -2267.18 * (2.31348e-2f64 / 0.04).powi(2),
        1e-12
    ));
}
