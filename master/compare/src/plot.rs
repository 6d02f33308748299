//! The study's plots: per trajectory and condition, x, y and z against the reference and
//! the 3-D error over time, one colour per controller. Drawn with plotters into a PNG; the text needs a TrueType font, DejaVu Sans
//! from Debian's fonts-dejavu-core (installed by `make`).

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Result, anyhow};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::Results;
use crate::study::{Condition, TrajectoryKind};

const FONTS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Registers the font once; the error says where it looked.
pub fn font() -> Result<()> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let path = FONTS
            .iter()
            .find(|p| Path::new(p).is_file())
            .ok_or_else(|| format!("no TrueType font for the plots' text at {} (Debian: apt install fonts-dejavu-core)", FONTS.join(", ")))?;
        let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
        // plotters keeps registered fonts for the life of the process.
        register_font("sans-serif", FontStyle::Normal, Box::leak(bytes.into_boxed_slice()))
            .map_err(|_| format!("{path}: not a font plotters can read"))
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

// matplotlib's tab10: the six built-in controllers keep the first six.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub fn tracking(
    results: &Results,
    trajectory: TrajectoryKind,
    condition: &Condition,
    path: &Path,
) -> Result<()> {
    font()?;
    let flights: Vec<(&str, &crate::Flight)> = results
        .outcomes
        .iter()
        .filter(|o| o.trajectory == trajectory && o.condition == *condition)
        .filter_map(|o| o.flight.as_ref().ok().map(|f| (o.controller.as_str(), f)))
        .collect();
    if flights.is_empty() {
        return Err(anyhow!(
            "no run of {} succeeded: nothing to plot",
            trajectory.name()
        ));
    }
    let root = BitMapBackend::new(path, (1200, 1500)).into_drawing_area();
    let draw = |e: DrawingAreaErrorKind<_>| anyhow!("{}: {e:?}", path.display());
    root.fill(&WHITE).map_err(draw)?;
    let (title, body) = root.split_vertically(50);
    title
        .titled(
            &format!(
                "{} — {} plant: tracking per controller (reference dashed)",
                trajectory.name(),
                condition.name
            ),
            ("sans-serif", 26),
        )
        .map_err(draw)?;
    let panels = body.split_evenly((4, 1));
    let stop = results.study.stop;
    for (k, panel) in panels.iter().enumerate() {
        let value = |s: &(f64, [f64; 3], [f64; 3])| -> (f64, f64) {
            if k < 3 {
                (s.0, s.2[k])
            } else {
                let e: f64 = (0..3).map(|i| (s.1[i] - s.2[i]).powi(2)).sum();
                (s.0, e.sqrt())
            }
        };
        let mut low = f64::INFINITY;
        let mut high = f64::NEG_INFINITY;
        for (_, f) in &flights {
            for s in &f.series {
                let (_, v) = value(s);
                low = low.min(v);
                high = high.max(v);
                if k < 3 {
                    low = low.min(s.1[k]);
                    high = high.max(s.1[k]);
                }
            }
        }
        let pad = ((high - low) * 0.05).max(1e-3);
        let label = ["x [m]", "y [m]", "z [m]", "3-D error [m]"][k];
        let mut chart = ChartBuilder::on(panel)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..stop, (low - pad)..(high + pad))
            .map_err(draw)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(label)
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(draw)?;
        if k < 3 {
            let reference = &flights[0].1.series;
            chart
                .draw_series(DashedLineSeries::new(
                    reference.iter().map(|s| (s.0, s.1[k])),
                    8,
                    5,
                    BLACK.stroke_width(2),
                ))
                .map_err(draw)?
                .label("reference")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        for (i, (name, f)) in flights.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(
                    f.series.iter().map(value),
                    colour.stroke_width(2),
                ))
                .map_err(draw)?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(draw)?;
    }
    root.present().map_err(draw)?;
    Ok(())
}
