//! The IMU's noise against its definitions: the Allan deviation of a static IMU recovers the
//! configured white-noise density N (σ(τ) = N/√τ) and bias random walk K (σ(τ) = K√(τ/3));
//! scale error, saturation and the turn-on bias; the GPS shows each fix exactly
//! `gps_latency` after it measured.

use fmu::{Logger, Model};
use sensors::Sensors;

const G: f64 = 9.81;

/// Overlapping Allan variance of samples `y` at interval `dt`, for cluster sizes `m`.
fn allan_deviation(y: &[f64], dt: f64, m: usize) -> f64 {
    let mut theta = Vec::with_capacity(y.len() + 1);
    theta.push(0.0);
    for v in y {
        theta.push(theta.last().unwrap() + v * dt);
    }
    let n = theta.len();
    let tau = m as f64 * dt;
    let sum: f64 = (0..n - 2 * m)
        .map(|k| (theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k]).powi(2))
        .sum();
    (sum / (2.0 * tau * tau * (n - 2 * m) as f64)).sqrt()
}

/// A static, level IMU stepped at its own rate for `seconds`: each sample's accel and gyro.
fn static_imu(setup: impl FnOnce(&mut Sensors), seconds: f64) -> (f64, Vec<[f64; 6]>) {
    let log = Logger::silent();
    let mut s = Sensors::new();
    s.truth.specific_force = [0.0, 0.0, G];
    setup(&mut s);
    s.initialize(0.0, &log).unwrap();
    let dt = 1.0 / s.params.imu_rate;
    let n = (seconds / dt) as usize;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        s.calculate_outputs().unwrap();
        let o = &s.out;
        assert_eq!(o.imu_count as usize, k + 1);
        out.push([
            o.accel[0],
            o.accel[1],
            o.accel[2] - G,
            o.gyro[0],
            o.gyro[1],
            o.gyro[2],
        ]);
        s.do_step(k as f64 * dt, dt, &log).unwrap();
    }
    (dt, out)
}

/// Fits σ²(τ) = N²/τ + K²τ/3 by least squares over log-spaced τ, per channel, and returns
/// the (N, K) of each.
fn fit(dt: f64, out: &[[f64; 6]], taus: &[f64]) -> Vec<(f64, f64)> {
    (0..6)
        .map(|c| {
            let y: Vec<f64> = out.iter().map(|o| o[c]).collect();
            // Normal equations of σ² = a/τ + bτ, weighted by 1/σ² (relative errors).
            let (mut s11, mut s12, mut s22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for &tau in taus {
                let m = (tau / dt).round() as usize;
                let tau = m as f64 * dt;
                let v = allan_deviation(&y, dt, m).powi(2);
                let (f1, f2) = (1.0 / tau / v, tau / v);
                s11 += f1 * f1;
                s12 += f1 * f2;
                s22 += f2 * f2;
                r1 += f1;
                r2 += f2;
            }
            let det = s11 * s22 - s12 * s12;
            let a = (r1 * s22 - r2 * s12) / det;
            let b = (s11 * r2 - s12 * r1) / det;
            (a.sqrt(), (3.0 * b).sqrt())
        })
        .collect()
}

#[test]
fn allan_deviation_recovers_noise_density_and_bias_random_walk() {
    // ADIS16448's accelerometer as configured by default, the gyro's walk raised tenfold so
    // that both slopes show within an hour and a half of data; pure random walks (τ_c = 0),
    // no turn-on bias (a constant drops out of the Allan deviation anyway).
    let (gyro_n, gyro_k) = (3.394e-4, 3.8785e-4);
    let (accel_n, accel_k) = (0.004, 0.006);
    let (dt, out) = static_imu(
        |s| {
            s.params.accel.correlation_time = 0.0;
            s.params.gyro.correlation_time = 0.0;
            s.params.gyro.random_walk = gyro_k;
            s.params.accel.turn_on_bias = 0.0;
            s.params.gyro.turn_on_bias = 0.0;
            s.params.seed = 11;
        },
        5000.0,
    );
    let taus = [
        0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0,
    ];
    for (c, (n, k)) in fit(dt, &out, &taus).into_iter().enumerate() {
        let (n0, k0) = if c < 3 {
            (accel_n, accel_k)
        } else {
            (gyro_n, gyro_k)
        };
        eprintln!("channel {c}: N = {n:.4e} ({n0:.4e}), K = {k:.4e} ({k0:.4e})");
        assert!(
            (n / n0 - 1.0).abs() < 0.05,
            "channel {c}: N = {n}, configured {n0}"
        );
        assert!(
            (k / k0 - 1.0).abs() < 0.2,
            "channel {c}: K = {k}, configured {k0}"
        );
    }
    // The short-τ end alone is the white noise: σ(τ)·√τ = N.
    let y: Vec<f64> = out.iter().map(|o| o[3]).collect();
    let m = (0.1 / dt) as usize;
    let n = allan_deviation(&y, dt, m) * (m as f64 * dt).sqrt();
    assert!(
        (n / gyro_n - 1.0).abs() < 0.05,
        "gyro N from τ = 0.1 s: {n}"
    );
}

#[test]
fn the_gauss_markov_bias_stays_bounded_at_its_stationary_spread() {
    // Default accelerometer: τ_c = 300 s, steady σ_b = K√(τ_c/2) = 0.0735 m/s².
    let (_, out) = static_imu(
        |s| {
            s.params.accel.turn_on_bias = 0.0;
            s.params.accel.noise_density = 0.0;
            s.params.seed = 3;
        },
        20_000.0,
    );
    let sigma_b = 0.006 * 150f64.sqrt();
    let var: f64 = out.iter().map(|o| o[0] * o[0]).sum::<f64>() / out.len() as f64;
    let ratio = var.sqrt() / sigma_b;
    // 20 000 s is ~33 correlation times: the spread of one record is about ±25 %.
    assert!(
        (0.6..1.4).contains(&ratio),
        "spread {} vs {sigma_b}",
        var.sqrt()
    );
}

#[test]
fn scale_error_saturation_and_turn_on_bias() {
    let log = Logger::silent();
    let mut s = Sensors::new();
    let p = &mut s.params;
    p.accel = sensors::Inertial {
        noise_density: 0.0,
        random_walk: 0.0,
        turn_on_bias: 0.0,
        scale_error: 0.01,
        range: 2.0 * G,
        ..p.accel
    };
    p.gyro = sensors::Inertial {
        noise_density: 0.0,
        random_walk: 0.0,
        scale_error: 0.0,
        ..p.gyro
    };
    s.truth.specific_force = [1.0, -50.0, G];
    s.truth.rates = [0.1, 0.0, -0.2];
    s.initialize(0.0, &log).unwrap();
    s.calculate_outputs().unwrap();
    assert_eq!(s.out.accel, [1.01, -2.0 * G, 1.01 * G]);
    // The turn-on bias: one draw per axis per run, N(0, σ²) over many seeds.
    let mut biases = Vec::new();
    for seed in 0..2000 {
        s.params.seed = seed;
        s.initialize(0.0, &log).unwrap();
        s.calculate_outputs().unwrap();
        biases.push(s.out.gyro[1]);
        assert!(s.out.gyro[1] == s.out.gyro[1] && (s.out.gyro[0] - 0.1).abs() < 0.06);
    }
    let rms = (biases.iter().map(|b| b * b).sum::<f64>() / biases.len() as f64).sqrt();
    assert!((rms / 0.0087 - 1.0).abs() < 0.1, "turn-on bias rms {rms}");
}

#[test]
fn gps_fixes_show_exactly_their_latency_later() {
    let log = Logger::silent();
    let mut s = Sensors::new();
    s.params.gps_noise_horizontal = 0.0;
    s.params.gps_noise_vertical = 0.0;
    s.params.gps_velocity_noise = 0.0;
    s.params.gps_latency = 0.11;
    s.initialize(0.0, &log).unwrap();
    let h = 1e-3;
    let position = |t: f64| [t, 2.0 * t, -t * t];
    let mut shown = Vec::new();
    for k in 0..1000 {
        let t = k as f64 * h;
        s.truth.position = position(t);
        s.calculate_outputs().unwrap();
        let fix = s.out.gps;
        shown.push((t, fix.count, fix.time, fix.position));
        s.do_step(t, h, &log).unwrap();
    }
    for (t, count, time, position_shown) in &shown {
        // The newest fix measured at a multiple of 0.1 s no later than t − 0.11 s.
        let expected = ((t - 0.11 + 1e-9) / 0.1).floor();
        if expected < 0.0 {
            assert_eq!(*count, 0, "no fix before the first latency, t = {t}");
            continue;
        }
        assert_eq!(*count as f64, expected + 1.0, "t = {t}");
        assert!((time - expected * 0.1).abs() < 1e-12);
        assert_eq!(*position_shown, position(*time), "t = {t}");
    }
    // Without latency a fix shows when it is taken.
    s.params.gps_latency = 0.0;
    s.initialize(0.0, &log).unwrap();
    s.truth.position = [3.0, 4.0, 5.0];
    s.calculate_outputs().unwrap();
    assert_eq!((s.out.gps.count, s.out.gps.position), (1, [3.0, 4.0, 5.0]));
}

#[test]
fn barometer_and_magnetometer_read_the_atmosphere_and_the_rotated_field() {
    let log = Logger::silent();
    let mut s = Sensors::new();
    s.params.baro_noise = 0.0;
    s.params.mag_noise = 0.0;
    s.truth.position = [0.0, 0.0, 100.0];
    // Yawed 90°: the field's x (north-ish) component appears along −y_b.
    let half = std::f64::consts::FRAC_PI_4;
    s.truth.quaternion = [half.cos(), 0.0, 0.0, half.sin()];
    s.initialize(0.0, &log).unwrap();
    s.calculate_outputs().unwrap();
    assert!(
        (s.out.baro_pressure - 101_325.0 * (1.0 - 2.25577e-5 * 100.0f64).powf(5.25588)).abs()
            < 1e-9
    );
    let [mx, my, mz] = s.out.mag;
    assert!(mx.abs() < 1e-12 && (my + 20.0).abs() < 1e-12 && (mz + 45.0).abs() < 1e-12);
}

#[test]
fn same_seed_same_readings_and_samples_hold_between_instants() {
    let run = |seed| {
        let log = Logger::silent();
        let mut s = Sensors::new();
        s.params.seed = seed;
        s.truth.specific_force = [0.0, 0.0, G];
        s.initialize(0.0, &log).unwrap();
        let mut out = Vec::new();
        for k in 0..100 {
            s.calculate_outputs().unwrap();
            out.push((s.out.accel, s.out.imu_count));
            s.do_step(k as f64 * 1e-3, 1e-3, &log).unwrap();
        }
        out
    };
    let (a, b) = (run(5), run(5));
    assert_eq!(a, b);
    assert_ne!(a, run(6));
    // 250 Hz on a 1 ms grid: four equal readings per sample.
    assert!(a.chunks(4).all(|c| c.iter().all(|o| *o == c[0])));
    assert_ne!(a[0].0, a[4].0);
}

/// fmpy.ssp starts every connection at 0: a zero quaternion reads as level, not NaN.
#[test]
fn a_zero_quaternion_reads_as_level() {
    let mut s = Sensors::new();
    s.params.mag_noise = 0.0;
    s.truth.quaternion = [0.0; 4];
    s.initialize(0.0, &Logger::silent()).unwrap();
    s.calculate_outputs().unwrap();
    assert_eq!(s.out.mag, [20.0, 0.0, -45.0]);
}
