//! The Quadrotor with its propulsion models on: propellers by blade-element momentum
//! theory, DC motors and their ESCs, the battery; against closed forms.

use std::path::Path;

use fmu::{Logger, Model};
use plant::Quadrotor;
use propulsion::{Battery, Motor, Propeller, RotorTable};

const STEP: f64 = 1e-3;
const PROPELLERS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../propulsion/propellers");

fn apc() -> (Propeller, RotorTable) {
    let p = Propeller::load(&Path::new(PROPELLERS).join("apcsf-10x4.7.toml")).unwrap();
    let t = RotorTable::build(&p).unwrap();
    (p, t)
}

fn plant(setup: impl FnOnce(&mut Quadrotor)) -> Quadrotor {
    let mut q = Quadrotor::new();
    q.set_resources(Path::new(PROPELLERS));
    q.params.power.bemt = true;
    q.params.rotor_inertia = 3e-5;
    setup(&mut q);
    q.initialize(0.0, &Logger::silent())
        .expect("valid parameters");
    q.calculate_outputs().unwrap();
    q
}

fn fly(q: &mut Quadrotor, duration: f64) {
    let steps = (duration / STEP).round() as usize;
    for k in 0..steps {
        q.do_step(k as f64 * STEP, STEP, &Logger::silent())
            .expect("step");
    }
    q.calculate_outputs().unwrap();
}

/// The rotor speed at which four propellers carry the vehicle in still air: the
/// table's hover thrust `ρ n² D⁴ C_T(0, 0)` equal to m g/4.
fn hover_speed(q: &Quadrotor, table: &RotorTable) -> f64 {
    let rho = q.params.power.air_density;
    let (t1, _) = table.loads(1.0, 0.0, 0.0, rho);
    (q.params.frame.m * q.params.frame.g / (4.0 * t1)).sqrt()
}

#[test]
fn bemt_propellers_hover_at_their_own_speed() {
    let (_, table) = apc();
    let mut q = plant(|q| q.params.position0 = [0.0, 0.0, 1.0]);
    let w = hover_speed(&q, &table);
    q.omega_cmd = [w; 4];
    fly(&mut q, 2.0);
    let z = q.out.position[2];
    // (The edgewise speed is smoothed at 1 µm/s: a thrust 1e-8 from the balance.)
    assert!(
        (z - 1.0).abs() < 1e-6,
        "hover drifted to z = {z} at {w} rad/s"
    );
    // The thrust outputs carry the weight, and equal kb ω² of the equivalent kb.
    let total: f64 = q.power_out.thrust.iter().sum();
    let weight = q.params.frame.m * q.params.frame.g;
    assert!(
        (total - weight).abs() < 1e-7 * weight,
        "{total} vs {weight}"
    );
    // The ideal map would need a 23 % larger kb for the same speed: BEMT's is its own.
    assert!(w > q.params.frame.hover_speed());
}

#[test]
fn climbing_unloads_the_propellers_and_forward_flight_loads_them() {
    let (_, table) = apc();
    let (hover, _) = table.loads(450.0, 0.0, 0.0, 1.225);
    let (climb, _) = table.loads(450.0, 3.0, 0.0, 1.225);
    let (forward, _) = table.loads(450.0, 0.0, 5.0, 1.225);
    assert!(
        climb < hover && forward > hover,
        "{climb} {hover} {forward}"
    );
}

/// A rotor on the ground spun up at a constant throttle from an ideal supply: its steady
/// speed and current are the DC motor's closed form against the propeller's hover torque
/// `kq ω²` (the table's at J = μ = 0).
#[test]
fn a_throttled_motor_settles_at_the_closed_form_speed() {
    let (_, table) = apc();
    let mut q = plant(|q| {
        q.params.frame.m = 100.0; // held on the ground
        q.params.power.electric = true;
        q.params.power.throttle_control = true;
        q.params.power.supply_voltage = 14.8;
    });
    q.throttle = [0.6; 4];
    fly(&mut q, 3.0);
    let motor = Motor {
        kv: 920.0,
        resistance: 0.11,
        no_load_current: 0.5,
        inductance: 0.0,
    };
    let (_, q1) = table.loads(1.0, 0.0, 0.0, 1.225);
    let (w_ss, i_ss) = motor.steady_state(0.6 * 14.8, q1);
    let w = q.out.omega[0];
    // The no-load current fades in over the first rad/s (power.rs): 1e-4 of the speed.
    assert!((w - w_ss).abs() < 1e-4 * w_ss, "{w} vs {w_ss}");
    // The bus carries the duty times each motor's current.
    let i = q.power_out.battery_current;
    assert!(
        (i - 4.0 * 0.6 * i_ss).abs() < 1e-3 * i,
        "{i} vs {}",
        4.0 * 0.6 * i_ss
    );
    assert_eq!(q.out.position[2], 0.0);
}

/// A speed-controlled hover on a small battery until the ESCs cut off: the charge the
/// run took is the electrical energy over the power drawn, and the open-circuit energy
/// exceeds it by the losses in the battery's resistances.
#[test]
fn hover_endurance_is_the_batterys_energy_over_the_power() {
    let (_, table) = apc();
    let w = hover_speed(&plant(|_| ()), &table);
    let mut q = plant(|q| {
        q.params.position0 = [0.0, 0.0, 1.0];
        q.params.power.electric = true;
        q.params.power.battery = true;
        q.params.power.capacity = 0.1;
        q.params.motor_time_constant = 0.02;
        // Spinning at hover from the start.
        q.omega_cmd = [w; 4];
    });
    q.do_step(0.0, STEP, &Logger::silent()).unwrap();
    q.calculate_outputs().unwrap();
    let power = q.power_out.battery_power;
    let mut t = STEP;
    let mut delivered = 0.0;
    let mut last = power;
    while !q.cut_off {
        last = q.power_out.battery_power;
        q.do_step(t, STEP, &Logger::silent()).unwrap();
        q.calculate_outputs().unwrap();
        delivered += q.power_out.battery_power * STEP;
        t += STEP;
        assert!(t < 3600.0, "no cut-off within an hour");
    }
    // Hovering at constant speed, the ESCs draw constant power until the cut-off (within
    // 1 %: the hover climbs half a metre over the minutes, which loads the propellers a
    // little differently).
    assert!(
        (last - power).abs() < 1e-2 * power,
        "{last} W at the end, {power} W at the start"
    );
    // Cut off: the motors draw nothing.
    assert_eq!(q.power_out.battery_power, 0.0);
    assert!((delivered - power * t).abs() < 1e-2 * power * t);
    let battery = Battery {
        capacity: 0.1,
        ..Battery::lipo(4, 1, 0.1)
    };
    let open_circuit = battery.energy(1.0, q.battery.0);
    let loss = 1.0 - power * t / open_circuit;
    // I²(R_0 + R_1) of about 6 A through 4 × 0.8 Ω … a few per cent.
    assert!(
        loss > 0.0 && loss < 0.25,
        "loss {loss}: {power} W for {t} s of {open_circuit} J"
    );
    eprintln!(
        "hover: {power:.1} W, cut off after {t:.1} s at soc {:.3}, losses {:.1} %",
        q.battery.0,
        100.0 * loss
    );
}

#[test]
fn electric_needs_a_rotor_inertia_and_the_rigid_body() {
    let mut q = Quadrotor::new();
    q.params.power.electric = true;
    let e = q.initialize(0.0, &Logger::silent()).unwrap_err();
    assert!(format!("{e:?}").contains("rotor_inertia"), "{e:?}");
    let mut q = Quadrotor::new();
    q.params.power.bemt = true;
    let e = q.initialize(0.0, &Logger::silent()).unwrap_err();
    assert!(format!("{e:?}").contains("propeller_file"), "{e:?}");
}
