//! A propeller's geometry: blade count, radius, hub, and chord and pitch angle along the
//! span, with the airfoil of its sections; read from TOML (the shape of
//! `propulsion/propellers/*.toml`, which say where their numbers come from).
//!
//! ```toml
//! name = "APC 10x4.7 Slow Flyer"
//! source = "where the numbers come from"
//! blades = 2
//! radius = 0.127        # m (tip)
//! hub_radius = 0.0127   # m: no lift inside it
//! # r/R, c/R, pitch angle β (degrees from the rotor plane), as the UIUC database lists them
//! geometry = [[0.15, 0.138, 37.86], [0.20, 0.154, 45.82]]
//!
//! [airfoil]
//! lift_slope = 6.28           # per radian
//! zero_lift_angle_deg = -2.0
//! cd_min = 0.01
//! cl_at_cd_min = 0.2
//! drag_k = 0.02
//! stall_angle_deg = 15.0
//! stall_transition = 50.0     # per radian
//! cd_90 = 2.0
//! ```

use std::path::Path;

use serde::Deserialize;

use crate::airfoil::Polar;

/// A blade section: at `r` (m from the axis), chord `chord` (m), pitch angle `pitch`
/// (radians from the rotor plane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Station {
    pub r: f64,
    pub chord: f64,
    pub pitch: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Propeller {
    pub name: String,
    pub source: String,
    pub blades: u32,
    pub radius: f64,
    pub hub_radius: f64,
    /// Sections from root to tip, `r` increasing; linear between them.
    pub stations: Vec<Station>,
    pub polar: Polar,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    source: String,
    blades: u32,
    radius: f64,
    hub_radius: f64,
    geometry: Vec<[f64; 3]>,
    airfoil: AirfoilFile,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AirfoilFile {
    lift_slope: f64,
    zero_lift_angle_deg: f64,
    cd_min: f64,
    cl_at_cd_min: f64,
    drag_k: f64,
    stall_angle_deg: f64,
    stall_transition: f64,
    cd_90: f64,
}

impl Propeller {
    /// Reads a propeller file.
    pub fn load(path: &Path) -> Result<Propeller, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read the propeller {}: {e}", path.display()))?;
        Propeller::parse(&text).map_err(|e| format!("the propeller {}: {e}", path.display()))
    }

    /// Reads a propeller from the text of its file.
    pub fn parse(text: &str) -> Result<Propeller, String> {
        let f: File = toml::from_str(text).map_err(|e| e.to_string())?;
        let a = f.airfoil;
        let prop = Propeller {
            name: f.name,
            source: f.source,
            blades: f.blades,
            radius: f.radius,
            hub_radius: f.hub_radius,
            stations: f
                .geometry
                .iter()
                .map(|&[r, c, beta]| Station {
                    r: r * f.radius,
                    chord: c * f.radius,
                    pitch: beta.to_radians(),
                })
                .collect(),
            polar: Polar {
                lift_slope: a.lift_slope,
                zero_lift_angle: a.zero_lift_angle_deg.to_radians(),
                cd_min: a.cd_min,
                cl_at_cd_min: a.cl_at_cd_min,
                drag_k: a.drag_k,
                stall_angle: a.stall_angle_deg.to_radians(),
                stall_transition: a.stall_transition,
                cd_90: a.cd_90,
            },
        };
        prop.check()?;
        Ok(prop)
    }

    /// Checks what the equations need: a blade, a hub inside the tip, sections inside the
    /// disk in increasing radius with positive chords.
    pub fn check(&self) -> Result<(), String> {
        if self.blades == 0 {
            return Err("blades is 0; a propeller needs at least one".into());
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(format!("radius is {}; it must be > 0", self.radius));
        }
        if !(self.hub_radius.is_finite() && (0.0..self.radius).contains(&self.hub_radius)) {
            return Err(format!(
                "hub_radius is {}; it must be in [0, radius = {})",
                self.hub_radius, self.radius
            ));
        }
        if self.stations.len() < 2 {
            return Err("geometry needs at least two sections [r/R, c/R, beta_deg]".into());
        }
        for (k, s) in self.stations.iter().enumerate() {
            let bad = !(s.r.is_finite() && s.chord.is_finite() && s.pitch.is_finite())
                || s.chord <= 0.0
                || s.r <= 0.0
                || s.r > self.radius * (1.0 + 1e-12);
            if bad {
                return Err(format!(
                    "geometry row {}: r/R {}, c/R {}, beta {} deg: r/R must be in (0, 1], c/R > 0",
                    k + 1,
                    s.r / self.radius,
                    s.chord / self.radius,
                    s.pitch.to_degrees()
                ));
            }
            if k > 0 && s.r <= self.stations[k - 1].r {
                return Err(format!("geometry row {}: r/R must increase", k + 1));
            }
        }
        self.polar.check()
    }

    /// The chord and pitch angle at radius `r`: linear between sections, the end
    /// sections' values beyond them.
    pub fn section(&self, r: f64) -> (f64, f64) {
        let s = &self.stations;
        let k = s.partition_point(|x| x.r < r);
        if k == 0 {
            return (s[0].chord, s[0].pitch);
        }
        if k == s.len() {
            let last = s[s.len() - 1];
            return (last.chord, last.pitch);
        }
        let (a, b) = (s[k - 1], s[k]);
        let t = (r - a.r) / (b.r - a.r);
        (
            a.chord + t * (b.chord - a.chord),
            a.pitch + t * (b.pitch - a.pitch),
        )
    }

    /// Diameter (m).
    pub fn diameter(&self) -> f64 {
        2.0 * self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"
        name = "test"
        source = "made up"
        blades = 2
        radius = 0.1
        hub_radius = 0.01
        geometry = [[0.2, 0.2, 25.0], [1.0, 0.1, 9.0]]
        [airfoil]
        lift_slope = 6.283
        zero_lift_angle_deg = -2.0
        cd_min = 0.01
        cl_at_cd_min = 0.2
        drag_k = 0.02
        stall_angle_deg = 15.0
        stall_transition = 50.0
        cd_90 = 2.0
    "#;

    #[test]
    fn a_file_reads_into_metres_and_radians_and_interpolates() {
        let p = Propeller::parse(TEXT).unwrap();
        assert_eq!(p.stations[1].r, 0.1);
        let (c, beta) = p.section(0.06);
        assert!((c - 0.015).abs() < 1e-15 && (beta.to_degrees() - 17.0).abs() < 1e-12);
        let (c, beta) = p.section(0.0);
        assert!((c - 0.02).abs() < 1e-15 && beta == 25f64.to_radians());
    }

    #[test]
    fn mistakes_are_refused_with_where_they_are() {
        let e = Propeller::parse(&TEXT.replace("blades = 2", "blades = 2\ncolour = 1"));
        assert!(e.unwrap_err().contains("colour"));
        let e = Propeller::parse(&TEXT.replace("[1.0, 0.1, 9.0]", "[0.1, 0.1, 9.0]"));
        assert!(e.unwrap_err().contains("must increase"));
        let e = Propeller::parse(&TEXT.replace("hub_radius = 0.01", "hub_radius = 0.2"));
        assert!(e.unwrap_err().contains("hub_radius"));
    }
}
