//! RMSET-INT Pareto figures (SVG, plotters' SVG backend as in the paper module): one
//! faint point per run, each scheme's median (INT, RMSET) as a large dot, the medians
//! no other median beats on both axes joined by a line. Log-log axes: diverged runs
//! lie decades away.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::summary::Group;
use crate::Error;

const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 150, 60),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
];

/// The medians not dominated by another (lower or equal on both axes, lower on one),
/// by increasing INT.
pub fn front(medians: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut f: Vec<(f64, f64)> = medians
        .iter()
        .copied()
        .filter(|&(x, y)| {
            x.is_finite()
                && y.is_finite()
                && !medians
                    .iter()
                    .any(|&(a, b)| a <= x && b <= y && (a < x || b < y))
        })
        .collect();
    f.sort_by(|a, b| a.0.total_cmp(&b.0));
    f
}

/// The whole decades around the positive finite values of `v` (log axes label the
/// powers of ten, and the steps between them when there are few decades).
fn span(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(l, h), x| (l.min(x), h.max(x)));
    let lo = 10f64.powf(lo.log10().floor());
    let hi = 10f64.powf(hi.log10().ceil()).max(lo * 10.0);
    lo.is_finite().then_some((lo, hi))
}

fn tick(v: f64) -> String {
    match v.abs() {
        a if a >= 100.0 => format!("{v:.0}"),
        a if a >= 1.0 => format!("{v:.1}"),
        a if a >= 0.01 => format!("{v:.2}"),
        _ => format!("{v:.1e}"),
    }
}

/// Draws `g` into `path`; false when it has no finite point.
pub fn pareto(path: &Path, g: &Group) -> Result<bool, Error> {
    let err = |e: String| Error::Plot {
        path: path.display().to_string(),
        message: e,
    };
    let medians: Vec<(f64, f64)> = g.schemes.iter().map(|s| (s.int[0], s.rmset[0])).collect();
    let all = || {
        g.schemes
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(medians.iter().copied())
    };
    let (Some(xr), Some(yr)) = (span(all().map(|p| p.0)), span(all().map(|p| p.1))) else {
        return Ok(false);
    };
    let root = SVGBackend::new(path, (960, 680)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(format!("{e:?}")))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("RMSET against INT, {} ({} cases)", g.label, g.cases),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
        .map_err(|e| err(format!("{e:?}")))?;
    chart
        .configure_mesh()
        .x_labels(12)
        .y_labels(12)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .x_desc("INT, eq (39) (N s)")
        .y_desc("RMSET, eq (40) (m s^1/2)")
        .draw()
        .map_err(|e| err(format!("{e:?}")))?;
    let ok = |p: &(f64, f64)| p.0 > 0.0 && p.1 > 0.0;
    for (j, s) in g.schemes.iter().enumerate() {
        let c = PALETTE[j % PALETTE.len()];
        chart
            .draw_series(
                s.points
                    .iter()
                    .filter(|p| ok(p))
                    .map(|&p| Circle::new(p, 2, c.mix(0.25).filled())),
            )
            .map_err(|e| err(format!("{e:?}")))?;
    }
    let f = front(&medians);
    chart
        .draw_series(LineSeries::new(f, BLACK.stroke_width(1)))
        .map_err(|e| err(format!("{e:?}")))?;
    for (j, s) in g.schemes.iter().enumerate() {
        let c = PALETTE[j % PALETTE.len()];
        let m = medians[j];
        if !ok(&m) || !m.0.is_finite() || !m.1.is_finite() {
            continue;
        }
        chart
            .draw_series(std::iter::once(Circle::new(m, 7, c.filled())))
            .map_err(|e| err(format!("{e:?}")))?
            .label(format!("{} (median)", s.scheme))
            .legend(move |(x, y)| Circle::new((x + 8, y), 6, c.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(format!("{e:?}")))?;
    root.present().map_err(|e| err(format!("{e:?}")))?;
    Ok(true)
}

/// The file name of group `label`: `pareto_campaign.svg`, `pareto_s2.svg`.
pub fn file_name(label: &str) -> Option<String> {
    match label {
        "campaign" => Some("pareto_campaign.svg".to_string()),
        l => l
            .strip_prefix("scenario ")
            .map(|n| format!("pareto_s{n}.svg")),
    }
}

/// Draws the campaign's and each scenario's figure into `dir`; the files written.
pub fn write_all(dir: &Path, groups: &[Group]) -> Result<Vec<PathBuf>, Error> {
    let mut out = Vec::new();
    for g in groups {
        if let Some(name) = file_name(&g.label) {
            let p = dir.join(name);
            if pareto(&p, g)? {
                out.push(p);
            }
        }
    }
    Ok(out)
}
