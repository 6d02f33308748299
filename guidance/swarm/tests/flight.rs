//! Eight Quadrotors flown by CascadedPid on the Swarm's references, in process, stepped as
//! a Jacobi master does (every model takes the others' outputs of the step's start): the
//! system of docs/swarm.md, each vehicle crossing to the point opposite its start through
//! the origin, where vehicle 5 holds.

use cascaded_pid::CascadedPid;
use fmu::{Logger, Model};
use plant::Quadrotor;
use shared::DropIn;
use swarm::Swarm;

const H: f64 = 1e-3;

#[test]
fn eight_quadrotors_cross_the_origin_without_collision() {
    let log = Logger::silent();
    // The packager's 3 m grid for 8 vehicles: 3 columns, row by row from the top left.
    let starts: Vec<[f64; 2]> = (0..8)
        .map(|k| [(k % 3) as f64 * 3.0 - 3.0, 3.0 - (k / 3) as f64 * 3.0])
        .collect();
    let goals: Vec<String> = starts
        .iter()
        .map(|s| format!("{} {} 1", -s[0], -s[1]))
        .collect();
    let mut swarm = Swarm::new();
    swarm.params.vehicles = 8;
    swarm.params.goals = goals.join("; ");
    swarm.validate().unwrap();
    let mut plants: Vec<Quadrotor> = starts
        .iter()
        .map(|s| {
            let mut p = Quadrotor::new();
            p.params.position0 = [s[0], s[1], 0.0];
            p.initialize(0.0, &log).unwrap();
            p
        })
        .collect();
    let mut controllers: Vec<CascadedPid> = (0..8)
        .map(|_| {
            let mut c = CascadedPid::new();
            c.initialize(0.0, &log).unwrap();
            c
        })
        .collect();
    // The master passes the plants' start to the Swarm in Initialization Mode.
    for (slot, p) in swarm.slots.iter_mut().zip(plants.iter_mut()) {
        p.calculate_outputs().unwrap();
        slot.position = p.out.position;
    }
    swarm.initialize(0.0, &log).unwrap();
    let (mut nearest, mut nearest_ref, mut worst_error) = (f64::INFINITY, f64::INFINITY, 0.0f64);
    let distance =
        |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt();
    let steps = (30.0 / H) as usize;
    for k in 0..steps {
        let t = k as f64 * H;
        swarm.calculate_outputs().unwrap();
        for p in plants.iter_mut() {
            p.calculate_outputs().unwrap();
        }
        let flat = |p: [f64; 3]| [p[0], p[1], 0.0];
        for (i, (pi, si)) in plants.iter().zip(&swarm.slots).enumerate() {
            for (pj, sj) in plants.iter().zip(&swarm.slots).take(8).skip(i + 1) {
                nearest = nearest.min(distance(pi.out.position, pj.out.position));
                nearest_ref = nearest_ref.min(distance(flat(si.p_ref), flat(sj.p_ref)));
            }
            if t > 1.0 {
                worst_error = worst_error.max(distance(pi.out.position, si.p_ref));
            }
        }
        // Jacobi: the Swarm and the controllers see the outputs of the step's start.
        for (i, c) in controllers.iter_mut().enumerate() {
            let (s, o) = (&swarm.slots[i], &plants[i].out);
            let ports = c.ports();
            ports.reference = shared::Reference {
                position: s.p_ref,
                velocity: s.v_ref,
                acceleration: s.a_ref,
                psi: s.psi_ref,
                ..Default::default()
            };
            ports.measured = shared::Measurement {
                position: o.position,
                attitude: o.attitude,
                velocity: o.velocity,
                rates: o.rates,
                ..Default::default()
            };
            c.calculate_outputs().unwrap();
        }
        for (i, p) in plants.iter_mut().enumerate() {
            swarm.slots[i].position = p.out.position;
            swarm.slots[i].velocity = p.out.velocity;
            p.omega_cmd = controllers[i].ports().out.omega_cmd;
        }
        swarm.do_step(t, H, &log).unwrap();
        for (c, p) in controllers.iter_mut().zip(plants.iter_mut()) {
            c.do_step(t, H, &log).unwrap();
            p.do_step(t, H, &log).unwrap();
        }
    }
    println!(
        "closest vehicles {nearest:.3} m, references {nearest_ref:.4} m, largest tracking error {worst_error:.3} m"
    );
    // The references keep 2·radius = 1.1 m; the vehicles stay clear of the World's
    // collision distance 2·0.45 m, their tracking errors within the 0.1 m margin each.
    assert!(
        nearest_ref >= 1.1 - 1e-6,
        "references {nearest_ref} m apart"
    );
    assert!(nearest > 0.9, "vehicles {nearest} m apart: a collision");
    for (i, p) in plants.iter().enumerate() {
        println!("vehicle {}: {:?}", i + 1, p.out.position);
        assert!(
            swarm.slots[i].arrived,
            "vehicle {} at {:?}",
            i + 1,
            p.out.position
        );
    }
}
