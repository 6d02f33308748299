//! The per-step sequence of a master like the Gymnasium environment, for counting
//! instructions: `fmi2SetReal` of the 4 commands, one 1 ms `fmi2DoStep`, `fmi2GetReal` of
//! the 13 state outputs, N times (first argument, default 10,000). Run it under
//! `valgrind --tool=callgrind` with N and with 0: the difference over N is one sequence.

use fmu::sys::*;
use plant::Quadrotor;
use quadrotor_fmu::*;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map_or(10_000, |a| a.parse().expect("a number of steps"));
    let vr = |name: &str| {
        <Quadrotor as fmu::Model>::variables()
            .iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}")) as u32
    };
    let inputs = [
        "omega_cmd[1]",
        "omega_cmd[2]",
        "omega_cmd[3]",
        "omega_cmd[4]",
    ]
    .map(vr);
    let outputs = [
        "x", "y", "z", "vx", "vy", "vz", "q_w", "q_x", "q_y", "q_z", "p", "q", "r",
    ]
    .map(vr);
    let c = fmu::testing::initializing::<Quadrotor>("sequence", &fmu::testing::SILENT);
    let w = airframe::TABLE1.hover_speed();
    let mut values = [0.0; 13];
    let mut sum = 0.0;
    // SAFETY: a live instance made above; arrays match their lengths; freed once at the end.
    unsafe {
        let start = [vr("z0"), vr("r0")];
        let values0 = [1.0, 0.5];
        assert_eq!(
            fmi2SetReal(c, start.as_ptr(), 2, values0.as_ptr()),
            fmi2Status_fmi2OK
        );
        assert_eq!(fmi2ExitInitializationMode(c), fmi2Status_fmi2OK);
        let mut t = 0.0;
        for i in 0..n {
            // Zero-mean wiggles about hover: the vehicle flies and turns, clear of the ground.
            let d = ((i % 7) as f64 - 3.0) * 0.05;
            let cmd = [w + d, w - d, w + 0.5 * d, w - 0.5 * d];
            assert_eq!(
                fmi2SetReal(c, inputs.as_ptr(), 4, cmd.as_ptr()),
                fmi2Status_fmi2OK
            );
            assert_eq!(fmi2DoStep(c, t, 1e-3, 1), fmi2Status_fmi2OK);
            t += 1e-3;
            assert_eq!(
                fmi2GetReal(c, outputs.as_ptr(), 13, values.as_mut_ptr()),
                fmi2Status_fmi2OK
            );
            sum += values.iter().sum::<f64>();
        }
        fmi2FreeInstance(c);
    }
    println!("{n} steps, sum of outputs {sum:.17e}, last {values:?}");
}
