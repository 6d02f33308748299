//! The integral of a position error with the two usual anti-windup measures.

use serde::{Deserialize, Serialize};

/// `∫e dt` per axis, each component bounded by `limit`; a component is only integrated
/// while `|e| ≤ zone` (conditional integration: a take-off or a step does not wind it up).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Integral {
    pub value: [f64; 3],
}

impl Integral {
    pub fn advance(&mut self, error: [f64; 3], h: f64, limit: f64, zone: f64) {
        for (v, e) in self.value.iter_mut().zip(error) {
            if e.abs() <= zone {
                *v = (*v + e * h).clamp(-limit, limit);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_inside_the_zone_and_stays_bounded() {
        let mut i = Integral::default();
        i.advance([0.1, 2.0, -0.2], 0.5, 1.0, 0.5);
        assert_eq!(i.value, [0.05, 0.0, -0.1]);
        for _ in 0..100 {
            i.advance([0.4, 0.0, 0.0], 1.0, 1.0, 0.5);
        }
        assert_eq!(i.value[0], 1.0);
    }
}
