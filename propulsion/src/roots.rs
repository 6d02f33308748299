//! Brent's method for a scalar root in a bracket (R. P. Brent, *Algorithms for
//! Minimization without Derivatives*, 1973, ch. 4). Written here, not taken from a crate:
//! one bracketed f64 root per blade section per step, without allocation or a generic
//! solver's machinery, in forty lines.

/// A root of `f` in `[a, b]`, where `f(a)` and `f(b)` differ in sign, to within `tol`;
/// `None` without a sign change.
pub fn brent(mut f: impl FnMut(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> Option<f64> {
    let (mut fa, mut fb) = (f(a), f(b));
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() || !fa.is_finite() || !fb.is_finite() {
        return None;
    }
    let (mut c, mut fc) = (a, fa);
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..200 {
        if fb.signum() == fc.signum() {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, b, c) = (b, c, b);
            (fa, fb, fc) = (fb, fc, fb);
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol1 || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation (secant when two points coincide).
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let (qa, r) = (fa / fc, fb / fc);
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = d;
            }
        } else {
            d = m;
            e = d;
        }
        (a, fa) = (b, fb);
        b += if d.abs() > tol1 { d } else { tol1.copysign(m) };
        fb = f(b);
    }
    Some(b)
}

/// The first root of `f` along `samples` (from the first sample on): Brent's method in
/// the first interval between neighbouring samples with a sign change whose root is a
/// zero of `f` (not a jump: `|f| ≤ zero` there). Samples where `f` is NaN are skipped.
pub fn largest_root(
    mut f: impl FnMut(f64) -> f64,
    samples: &[f64],
    tol: f64,
    zero: f64,
) -> Option<f64> {
    let mut upper = (samples[0], f(samples[0]));
    for &x in &samples[1..] {
        let fx = f(x);
        if !fx.is_nan() && !upper.1.is_nan() && fx.signum() != upper.1.signum() {
            let (a, b) = (x.min(upper.0), x.max(upper.0));
            if let Some(root) = brent(&mut f, a, b, tol).filter(|&r| f(r).abs() <= zero) {
                return Some(root);
            }
        }
        upper = (x, fx);
    }
    None
}

/// The root of `f` nearest to `center` within `[lo, hi]`: `f` sampled `step` apart on
/// both sides of `center` in turn, Brent's method in the first interval with a sign change
/// whose root is a zero of `f`. Follows a branch of roots as a parameter moves it.
pub fn nearest_root(
    mut f: impl FnMut(f64) -> f64,
    center: f64,
    step: f64,
    (lo, hi): (f64, f64),
    tol: f64,
    zero: f64,
) -> Option<f64> {
    let c = center.clamp(lo, hi);
    let fc = f(c);
    if fc == 0.0 {
        return Some(c);
    }
    let (mut up, mut down) = ((c, fc), (c, fc));
    let mut k = 1.0;
    while up.0 < hi || down.0 > lo {
        for side in [1.0, -1.0] {
            let last = if side > 0.0 { up } else { down };
            let x = (c + side * k * step).clamp(lo, hi);
            if x == last.0 {
                continue;
            }
            let fx = f(x);
            if !fx.is_nan() && !last.1.is_nan() && fx.signum() != last.1.signum() {
                let (a, b) = (x.min(last.0), x.max(last.0));
                if let Some(root) = brent(&mut f, a, b, tol).filter(|&r| f(r).abs() <= zero) {
                    return Some(root);
                }
            }
            if side > 0.0 {
                up = (x, fx);
            } else {
                down = (x, fx);
            }
        }
        k += 1.0;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_roots_to_the_tolerance_and_refuses_no_bracket() {
        let r = brent(|x| x * x - 2.0, 0.0, 2.0, 1e-14).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-13);
        let r = brent(|x| x.cos() - x, 0.0, 1.0, 1e-14).unwrap();
        assert!((r.cos() - r).abs() < 1e-13);
        assert_eq!(brent(|x| x * x + 1.0, -1.0, 1.0, 1e-12), None);
    }

    #[test]
    fn the_nearest_root_is_found_on_either_side() {
        let f = |x: f64| (x - 1.0) * (x - 2.0) * (x - 4.0);
        let r = nearest_root(f, 2.8, 0.25, (0.0, 5.0), 1e-14, 1e-9).unwrap();
        assert!((r - 2.0).abs() < 1e-12, "{r}");
        let r = nearest_root(f, 3.4, 0.25, (0.0, 5.0), 1e-14, 1e-9).unwrap();
        assert!((r - 4.0).abs() < 1e-12, "{r}");
    }

    #[test]
    fn the_largest_root_skips_jumps() {
        // Roots at 1 and 2, a jump through zero at 3.
        let f = |x: f64| if x < 3.0 { (x - 1.0) * (x - 2.0) } else { -1.0 };
        let samples: Vec<f64> = (0..=16).map(|k| 4.0 - 0.25 * k as f64).collect();
        let r = largest_root(f, &samples, 1e-14, 1e-9).unwrap();
        assert!((r - 2.0).abs() < 1e-12, "{r}");
    }
}
