//! The campaign's summary: the distribution of each metric over the runs that succeeded
//! (quantiles), as Markdown, and plots — a histogram per metric, and each metric against
//! each varied parameter.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};
use plotters::prelude::*;

use crate::campaign::{Axis, Campaign};
use crate::table::Row;

const LABELS: [&str; 6] = [
    "RMS x error, 3-10 s [m]",
    "RMS y error, 3-10 s [m]",
    "RMS z error, 3-10 s [m]",
    "max abs yaw error, 3-10 s [rad]",
    "altitude overshoot [%]",
    "z settling time, 2 % band [s]",
];

/// The labels of the World's metrics, after [`LABELS`] (a system with a World).
const WORLD_LABELS: [&str; 3] = [
    "collisions (events)",
    "smallest clearance of any vehicle [m]",
    "crashes",
];

/// The settling time's place in [`LABELS`] (and in a row's metrics).
const SETTLING: usize = 5;
/// The collision count's and the smallest clearance's places in a row's metrics.
const COLLISIONS: usize = 6;
const CLEARANCE: usize = 7;

/// The labels of the metrics `rows` have (with a World's when they have them).
fn labels(rows: &[Row]) -> Vec<&'static str> {
    let world = rows.first().is_some_and(|r| r.metrics.len() > LABELS.len());
    let extra: &[&str] = if world { &WORLD_LABELS } else { &[] };
    LABELS.iter().chain(extra).copied().collect()
}

/// The p-quantile of sorted `v` by linear interpolation (numpy's default).
pub fn quantile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let x = p * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < v.len() {
        v[i] + (v[i + 1] - v[i]) * f
    } else {
        v[i]
    }
}

fn values(rows: &[Row], m: usize) -> Vec<f64> {
    let mut v: Vec<f64> = rows
        .iter()
        .filter(|r| r.ok())
        .map(|r| r.metrics[m])
        .filter(|x| x.is_finite())
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

fn fmt(x: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.4}")
    }
}

fn describe(axis: &Axis) -> String {
    match axis {
        Axis::Values(v) if v.len() <= 6 => format!(
            "grid: {}",
            v.iter()
                .map(|x| x.text.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Axis::Values(v) => format!(
            "grid: {} values, {} … {}",
            v.len(),
            v[0].text,
            v[v.len() - 1].text
        ),
        Axis::Uniform(a, b) => format!("uniform on [{a}, {b}]"),
        Axis::Normal(m, s) => format!("normal, mean {m}, sd {s}"),
        Axis::LogNormal(m, s) => format!("lognormal, exp(N({m}, {s}²))"),
        Axis::Integers(low, high) => format!("whole numbers {low} ≤ k < {high}, uniform"),
    }
}

pub fn markdown(campaign: &Campaign, system: &Path, rows: &[Row], plots: &[PathBuf]) -> String {
    let ok = rows.iter().filter(|r| r.ok()).count();
    let mut s = format!("# Campaign `{}`\n\n", campaign.name);
    s += &format!(
        "System `{}`; {} runs ({} ok, {} failed); {} Monte Carlo sample(s) per grid point, seed {}.\n\n",
        system.display(),
        rows.len(),
        ok,
        rows.len() - ok,
        campaign.samples,
        campaign.seed
    );
    if !campaign.set.is_empty() {
        s += "Set in every run: ";
        s += &campaign
            .set
            .iter()
            .map(|(k, v)| format!("`{k} = {}`", v.text))
            .collect::<Vec<_>>()
            .join(", ");
        s += "\n\n";
    }
    for (k, a) in &campaign.axes {
        s += &format!("- `{k}`: {}\n", describe(a));
    }
    s += "\nThe metrics over the runs that succeeded (quantiles interpolated linearly); runs: how \
          many runs each row's mean and quantiles cover.\n\n";
    s += "| metric | runs | mean | min | 5 % | 25 % | median | 75 % | 95 % | max |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|\n";
    for (m, label) in labels(rows).iter().enumerate() {
        let v = values(rows, m);
        let mean = if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        };
        let q: Vec<String> = [0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0]
            .iter()
            .map(|&p| fmt(quantile(&v, p)))
            .collect();
        s += &format!(
            "| {label} | {} | {} | {} |\n",
            v.len(),
            fmt(mean),
            q.join(" | ")
        );
    }
    let never = rows
        .iter()
        .filter(|r| r.ok() && r.metrics[SETTLING].is_infinite())
        .count();
    if never > 0 {
        s += &format!(
            "\nThe settling time leaves out the {never} run(s) that never settled (`inf` in the table): \
             its quantiles are over the {} that did.\n",
            values(rows, SETTLING).len()
        );
    }
    if labels(rows).len() > LABELS.len() {
        s += &safety_tables(campaign, rows);
    }
    let failed: Vec<&Row> = rows.iter().filter(|r| !r.ok()).collect();
    if !failed.is_empty() {
        s += "\nFailed runs:\n\n";
        for r in failed.iter().take(20) {
            s += &format!("- run {}: {}\n", r.run, r.error);
        }
        if failed.len() > 20 {
            s += &format!("- … and {} more (see the table)\n", failed.len() - 20);
        }
    }
    if !plots.is_empty() {
        s += "\n";
        for p in plots {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            s += &format!("![{name}]({name})\n");
        }
    }
    s
}

/// A varied parameter's values in the order they first come, with the runs (that
/// succeeded) at each.
fn by_value(rows: &[Row], p: usize) -> Vec<(String, Option<f64>, Vec<&Row>)> {
    let mut out: Vec<(String, Option<f64>, Vec<&Row>)> = Vec::new();
    for r in rows.iter().filter(|r| r.ok()) {
        let v = &r.values[p];
        match out.iter_mut().find(|(t, _, _)| *t == v.text) {
            Some((_, _, runs)) => runs.push(r),
            None => out.push((v.text.clone(), v.number, vec![r])),
        }
    }
    out
}

/// The collision rate (runs with a collision, of the runs) and the smallest clearance's
/// median and minimum over `runs`.
fn safety(runs: &[&Row]) -> (f64, f64, f64) {
    let hit = runs.iter().filter(|r| r.metrics[COLLISIONS] > 0.0).count();
    let mut c: Vec<f64> = runs.iter().map(|r| r.metrics[CLEARANCE]).collect();
    c.sort_by(f64::total_cmp);
    let rate = hit as f64 / runs.len().max(1) as f64;
    (
        rate,
        quantile(&c, 0.5),
        c.first().copied().unwrap_or(f64::NAN),
    )
}

/// The grid parameters but seeds, whose values the safety tables and plots group by.
fn grouping(campaign: &Campaign) -> Vec<(usize, String)> {
    let grid: Vec<&String> = campaign
        .axes
        .iter()
        .filter(|(_, a)| matches!(a, Axis::Values(_)))
        .map(|(k, _)| k)
        .collect();
    campaign
        .parameters()
        .iter()
        .enumerate()
        .filter(|(_, name)| !is_seed(name) && grid.iter().any(|g| g.as_str() == **name))
        .map(|(p, name)| (p, name.to_string()))
        .collect()
}

/// Per value of each grid parameter but seeds: the collision rate and the smallest
/// clearance, in Markdown.
fn safety_tables(campaign: &Campaign, rows: &[Row]) -> String {
    let mut s = String::new();
    for (p, name) in grouping(campaign) {
        s += &format!(
            "\nCollisions against `{name}`: the share of runs with a collision, and the \
             smallest clearance of any vehicle (median and minimum over the runs).\n\n"
        );
        s += &format!(
            "| {name} | runs | collision rate | min clearance, median [m] | min clearance, min [m] |\n|---|---|---|---|---|\n"
        );
        for (text, _, runs) in by_value(rows, p) {
            let (rate, median, min) = safety(&runs);
            s += &format!(
                "| {text} | {} | {:.2} | {} | {} |\n",
                runs.len(),
                rate,
                fmt(median),
                fmt(min)
            );
        }
    }
    s
}

fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

const BLUE: RGBColor = RGBColor(31, 119, 180);

/// Whether a varied parameter is a random seed (its variable's name has `seed` in it): a
/// metric against a seed shows nothing but noise, so it is not plotted.
pub fn is_seed(parameter: &str) -> bool {
    let variable = parameter.rsplit_once('.').map_or(parameter, |(_, v)| v);
    variable.to_ascii_lowercase().contains("seed")
}

/// A histogram per metric, and for each numeric varied parameter but seeds
/// ([`is_seed`]) every metric against it: PNG files beside `stem`. Returns the files
/// written.
pub fn plots(campaign: &Campaign, rows: &[Row], dir: &Path) -> Result<Vec<PathBuf>> {
    compare::plot::font()?;
    let mut files = Vec::new();
    let hist = dir.join(format!("{}_histograms.png", file_safe(&campaign.name)));
    let labels = labels(rows);
    grid(
        &hist,
        &format!("{}: metric distributions", campaign.name),
        labels.len(),
        |m, area| {
            let v = values(rows, m);
            histogram(area, labels[m], &v)
        },
    )?;
    files.push(hist);
    for (p, name) in campaign.parameters().iter().enumerate() {
        if is_seed(name) {
            continue;
        }
        let points: Vec<(f64, &[f64])> = rows
            .iter()
            .filter(|r| r.ok())
            .filter_map(|r| r.values[p].number.map(|x| (x, r.metrics.as_slice())))
            .collect();
        if points.is_empty() {
            continue;
        }
        let file = dir.join(format!(
            "{}_vs_{}.png",
            file_safe(&campaign.name),
            file_safe(name)
        ));
        grid(
            &file,
            &format!("{}: metrics against {name}", campaign.name),
            labels.len(),
            |m, area| {
                let xy: Vec<(f64, f64)> = points
                    .iter()
                    .map(|(x, ms)| (*x, ms[m]))
                    .filter(|(_, y)| y.is_finite())
                    .collect();
                scatter(area, name, labels[m], &xy)
            },
        )?;
        files.push(file);
    }
    if labels.len() > LABELS.len() {
        files.extend(safety_plots(campaign, rows, dir)?);
    }
    Ok(files)
}

/// A line of the safety plots: its label and (x, collision rate, median clearance).
type Line = (String, Vec<(f64, f64, f64)>);

/// For a campaign over a system with a World: against each numeric grid parameter but
/// seeds, the collision rate and the smallest clearance (median over the runs), a line
/// per value of the other grid parameter when there is exactly one other.
fn safety_plots(campaign: &Campaign, rows: &[Row], dir: &Path) -> Result<Vec<PathBuf>> {
    let groups = grouping(campaign);
    let mut files = Vec::new();
    for (p, name) in &groups {
        let numeric = by_value(rows, *p).iter().all(|(_, x, _)| x.is_some());
        if !numeric {
            continue;
        }
        let other = match groups.as_slice() {
            [a, b] => Some(if a.0 == *p { b.clone() } else { a.clone() }),
            _ => None,
        };
        // (line label, [(x, rate, median clearance)]).
        let subsets: Vec<(String, Vec<&Row>)> = match &other {
            Some((q, qname)) => by_value(rows, *q)
                .into_iter()
                .map(|(t, _, runs)| (format!("{qname} = {t}"), runs))
                .collect(),
            None => vec![(String::new(), rows.iter().filter(|r| r.ok()).collect())],
        };
        let lines: Vec<Line> = subsets
            .into_iter()
            .map(|(label, runs)| {
                let owned: Vec<Row> = runs.into_iter().cloned().collect();
                let points = by_value(&owned, *p)
                    .into_iter()
                    .filter_map(|(_, x, runs)| {
                        let (rate, median, _) = safety(&runs);
                        Some((x?, rate, median))
                    })
                    .collect();
                (label, points)
            })
            .collect();
        let file = dir.join(format!(
            "{}_safety_vs_{}.png",
            file_safe(&campaign.name),
            file_safe(name)
        ));
        let root = BitMapBackend::new(&file, (1500, 550)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let root = root
            .titled(
                &format!("{}: collisions against {name}", campaign.name),
                ("sans-serif", 24),
            )
            .map_err(|e| anyhow!("{e}"))?;
        let panels = root.split_evenly((1, 2));
        let rate = |l: &[(f64, f64, f64)]| l.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>();
        let clearance = |l: &[(f64, f64, f64)]| l.iter().map(|p| (p.0, p.2)).collect::<Vec<_>>();
        let rates: Vec<(String, Vec<(f64, f64)>)> =
            lines.iter().map(|(n, l)| (n.clone(), rate(l))).collect();
        let clearances: Vec<(String, Vec<(f64, f64)>)> = lines
            .iter()
            .map(|(n, l)| (n.clone(), clearance(l)))
            .collect();
        line_chart(
            &panels[0],
            name,
            "collision rate (runs with a collision)",
            &rates,
        )?;
        line_chart(
            &panels[1],
            name,
            "smallest clearance, median over runs [m]",
            &clearances,
        )?;
        root.present()
            .map_err(|e| anyhow!("{}: {e}", file.display()))?;
        files.push(file.clone());
    }
    Ok(files)
}

/// Lines of (x, y) points, one colour and legend entry each.
fn line_chart(
    area: &Area,
    x_label: &str,
    y_label: &str,
    lines: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    let all = || lines.iter().flat_map(|(_, l)| l.iter());
    let (x0, x1) = range(all().map(|p| p.0));
    let (y0, y1) = range(all().map(|p| p.1).filter(|y| y.is_finite()));
    let mut chart = axes(area, x_label, y_label, (x0, x1), (y0, y1))?;
    for (k, (label, points)) in lines.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        let points: Vec<(f64, f64)> = points.iter().copied().filter(|p| p.1.is_finite()).collect();
        let series = chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
            .map_err(|e| anyhow!("{e}"))?;
        if !label.is_empty() {
            series.label(label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
            });
        }
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
            .map_err(|e| anyhow!("{e}"))?;
    }
    if lines.iter().any(|(l, _)| !l.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
    }
    Ok(())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// `panels` panels, three to a row.
fn grid(
    path: &Path,
    title: &str,
    panels: usize,
    mut each: impl FnMut(usize, &Area) -> Result<()>,
) -> Result<()> {
    let rows = panels.div_ceil(3);
    let root = BitMapBackend::new(path, (1500, 450 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let root = root
        .titled(title, ("sans-serif", 24))
        .map_err(|e| anyhow!("{e}"))?;
    for (m, area) in root.split_evenly((rows, 3)).iter().enumerate().take(panels) {
        each(m, area)?;
    }
    root.present()
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(())
}

fn range(v: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let lo = v.clone().fold(f64::INFINITY, f64::min);
    let hi = v.fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-6)
    };
    (lo - pad, hi + pad)
}

fn histogram(area: &Area, label: &str, v: &[f64]) -> Result<()> {
    let (lo, hi) = range(v.iter().copied());
    let bins = 20usize;
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u32; bins];
    for x in v {
        let b = (((x - lo) / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1);
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(label, ("sans-serif", 16))
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(lo..hi, 0u32..top + 1)
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .y_desc("runs")
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .draw_series(counts.iter().enumerate().map(|(b, &c)| {
            let x0 = lo + b as f64 * width;
            Rectangle::new([(x0, 0), (x0 + width, c)], BLUE.mix(0.7).filled())
        }))
        .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A panel's axes over `x` and `y`, captioned `y_label`.
fn axes<'a, 'b>(
    area: &'a Area<'b>,
    x_label: &str,
    y_label: &str,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<Chart<'a, 'b>> {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(y_label, ("sans-serif", 16))
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    Ok(chart)
}

fn scatter(area: &Area, x_label: &str, y_label: &str, xy: &[(f64, f64)]) -> Result<()> {
    let (x0, x1) = range(xy.iter().map(|p| p.0));
    let (y0, y1) = range(xy.iter().map(|p| p.1));
    let mut chart = axes(area, x_label, y_label, (x0, x1), (y0, y1))?;
    chart
        .draw_series(
            xy.iter()
                .map(|&(x, y)| Circle::new((x, y), 3, BLUE.filled())),
        )
        .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_as_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert!((quantile(&v, 0.25) - 1.75).abs() < 1e-15);
    }

    #[test]
    fn seeds_are_told_apart_from_parameters() {
        assert!(is_seed("wind.seed") && is_seed("sensors.noise_seed") && is_seed("Seed"));
        assert!(!is_seed("plant.m") && !is_seed("seedling.m"));
    }
}
