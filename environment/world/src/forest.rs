//! A random forest: vertical poles ("trees") placed uniformly at random over a square
//! around the origin, `density` per square metre, none within `clearing` of the origin's
//! vertical, seeded — the cluttered worlds of obstacle-avoidance studies (Karaman and
//! Frazzoli's "forest" of trees, 2012), made from parameters so that a campaign can vary
//! the density as a number.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::obstacles::{Obstacle, Shape};

/// How a forest is drawn (the World's `forest_*` parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forest {
    /// Trees per square metre; 0: none.
    pub density: f64,
    pub seed: i32,
    /// The square |x|, |y| ≤ half_width (m).
    pub half_width: f64,
    pub radius: f64,
    pub height: f64,
    /// No tree's surface within this of the z axis (m): where a vehicle starts.
    pub clearing: f64,
}

impl Forest {
    /// How many trees: the density times the square's area, rounded.
    pub fn count(&self) -> usize {
        (self.density * (2.0 * self.half_width).powi(2)).round() as usize
    }

    /// The trees, named "tree 1", "tree 2", …; each axis drawn uniformly on the square
    /// and drawn again while the tree would reach into the clearing. Errors when the
    /// clearing leaves (almost) no room: a tree not placed in [`TRIES`] draws.
    pub fn trees(&self) -> Result<Vec<Obstacle>, String> {
        let mut rng = Pcg64Mcg::seed_from_u64(self.seed as u64);
        let w = self.half_width;
        let reach = self.clearing + self.radius;
        (1..=self.count())
            .map(|k| {
                let center = (0..TRIES)
                    .map(|_| [rng.random_range(-w..=w), rng.random_range(-w..=w)])
                    .find(|c| c[0].hypot(c[1]) >= reach)
                    .ok_or_else(|| {
                        format!(
                            "forest_clearing = {} leaves too little room for trees of radius {} \
                             in the forest's square (forest_half_width = {w}): tree {k} found \
                             no place in {TRIES} draws",
                            self.clearing, self.radius
                        )
                    })?;
                Ok(Obstacle {
                    name: format!("tree {k}"),
                    shape: Shape::Cylinder {
                        center,
                        radius: self.radius,
                        bottom: 0.0,
                        top: self.height,
                        name: None,
                    },
                })
            })
            .collect()
    }
}

/// Draws per tree before the clearing is judged to leave no room.
pub const TRIES: usize = 10_000;

#[cfg(test)]
mod tests {
    use super::*;

    fn forest(density: f64, seed: i32) -> Forest {
        Forest {
            density,
            seed,
            half_width: 3.0,
            radius: 0.1,
            height: 3.0,
            clearing: 0.5,
        }
    }

    #[test]
    fn the_count_is_the_density_times_the_area_and_the_clearing_stays_clear() {
        let trees = forest(0.25, 7).trees().unwrap();
        assert_eq!(trees.len(), 9);
        for t in &trees {
            let Shape::Cylinder { center, .. } = t.shape else {
                panic!("a tree is a cylinder")
            };
            assert!(center[0].abs() <= 3.0 && center[1].abs() <= 3.0);
            assert!(
                center[0].hypot(center[1]) >= 0.5 + 0.1,
                "the surface outside the clearing"
            );
        }
        assert_eq!(trees, forest(0.25, 7).trees().unwrap(), "seeded");
        assert_ne!(trees, forest(0.25, 8).trees().unwrap());
        assert!(forest(0.0, 1).trees().unwrap().is_empty());
    }

    #[test]
    fn a_clearing_over_the_whole_square_is_refused() {
        let mut f = forest(0.1, 1);
        f.clearing = 5.0;
        assert!(f.trees().unwrap_err().contains("too little room"));
        // Just inside the square's corners: refused after its draws, not a hang.
        f.clearing = 0.9999 * 3.0 * std::f64::consts::SQRT_2 - f.radius;
        assert!(f.trees().unwrap_err().contains("no place in 10000 draws"));
    }
}
