//! The drawing primitives of the figures: line, bar and 3-D trajectory panels, the
//! legend, and an SVG file per figure.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::Error;
use crate::sim::Sample;

pub(super) const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 150, 60),    // FADSC+FAESO: green, as in the paper
    RGBColor(31, 119, 180),  // blue
    RGBColor(255, 127, 14),  // orange
    RGBColor(214, 39, 40),   // red
    RGBColor(148, 103, 189), // purple
    RGBColor(90, 90, 90),    // grey
];
pub(super) const CHANNELS: [&str; 4] = ["x (m)", "y (m)", "z (m)", "psi (rad)"];
/// At most this many points per drawn line.
const MAX_POINTS: usize = 1000;

/// Colour `i` of the palette (cycling).
pub(super) fn color_of(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

pub(super) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn plot_err(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |message| Error::Plot {
        path: path.display().to_string(),
        message,
    }
}

macro_rules! tri {
    ($e:expr, $path:expr) => {
        $e.map_err(|e| plot_err($path)(format!("{e:?}")))?
    };
}

/// A named line.
pub(super) struct Line {
    pub(super) name: String,
    pub(super) color: RGBColor,
    pub(super) points: Vec<(f64, f64)>,
}

fn thin(samples: &[Sample]) -> impl Iterator<Item = &Sample> {
    let step = samples.len().div_ceil(MAX_POINTS).max(1);
    samples.iter().step_by(step)
}

pub(super) fn series(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
    thin(samples).map(|s| (s.t, f(s))).collect()
}

fn bounds(lines: &[Line]) -> (f64, f64, f64, f64) {
    let mut b = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in lines.iter().flat_map(|l| l.points.iter()) {
        if x.is_finite() && y.is_finite() {
            b = (b.0.min(*x), b.1.max(*x), b.2.min(*y), b.3.max(*y));
        }
    }
    if !b.0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    let pad = ((b.3 - b.2) * 0.05).max(1e-9);
    (b.0, b.1.max(b.0 + 1e-9), b.2 - pad, b.3 + pad)
}

/// Draws the legend box of a chart's labelled series.
fn legend<'a, 'b: 'a, CT>(
    chart: &mut ChartContext<'a, SVGBackend<'b>, CT>,
    path: &Path,
) -> Result<(), Error>
where
    CT: CoordTranslate,
{
    tri!(
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw(),
        path
    );
    Ok(())
}

pub(super) fn line_panel(
    area: &Area,
    path: &Path,
    title: &str,
    y_desc: &str,
    lines: &[Line],
) -> Result<(), Error> {
    let (x0, x1, y0, y1) = bounds(lines);
    let mut chart = tri!(
        ChartBuilder::on(area)
            .caption(title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1),
        path
    );
    tri!(
        chart.configure_mesh().x_desc("t (s)").y_desc(y_desc).draw(),
        path
    );
    for l in lines {
        let color = l.color;
        tri!(
            chart.draw_series(LineSeries::new(
                l.points.iter().copied(),
                color.stroke_width(1)
            )),
            path
        )
        .label(l.name.clone())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2)));
    }
    legend(&mut chart, path)
}

pub(super) fn bar_panel(
    area: &Area,
    path: &Path,
    title: &str,
    y_desc: &str,
    bars: &[(String, f64, RGBColor)],
) -> Result<(), Error> {
    let top = bars
        .iter()
        .map(|b| b.1)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        * 1.15;
    let top = if top > 0.0 { top } else { 1.0 };
    let n = bars.len();
    let mut chart = tri!(
        ChartBuilder::on(area)
            .caption(title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..n as f64, 0f64..top),
        path
    );
    let names: Vec<String> = bars.iter().map(|b| b.0.clone()).collect();
    tri!(
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n * 2 + 1)
            .x_label_formatter(&|x| {
                let k = (*x - 0.5).round();
                if (x - 0.5 - k).abs() < 1e-6 && k >= 0.0 {
                    names.get(k as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(y_desc)
            .draw(),
        path
    );
    for (i, (_, v, color)) in bars.iter().enumerate() {
        let v = if v.is_finite() { v.min(top) } else { 0.0 };
        let x = i as f64;
        tri!(
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x + 0.15, 0.0), (x + 0.85, v)],
                color.filled()
            ))),
            path
        );
        tri!(
            chart.draw_series(std::iter::once(Text::new(
                format!("{v:.3}"),
                (x + 0.2, v + top * 0.02),
                ("sans-serif", 12)
            ))),
            path
        );
    }
    Ok(())
}

pub(super) fn trajectory_panel(
    area: &Area,
    path: &Path,
    title: &str,
    runs: &[(&str, &[Sample], RGBColor)],
) -> Result<(), Error> {
    let mut b = [(f64::INFINITY, f64::NEG_INFINITY); 3];
    for (_, s, _) in runs {
        for p in s.iter() {
            for (i, v) in [p.truth[0], p.truth[1], p.truth[2]].into_iter().enumerate() {
                b[i] = (b[i].0.min(v), b[i].1.max(v));
            }
        }
    }
    let r = |i: usize| b[i].0 - 0.1..b[i].1 + 0.1;
    // plotters' 3-D y axis is vertical: draw (x, -z, y) so that up is up.
    let mut chart = tri!(
        ChartBuilder::on(area)
            .caption(title, ("sans-serif", 16))
            .margin(10)
            .build_cartesian_3d(r(0), -b[2].1 - 0.1..-b[2].0 + 0.1, r(1)),
        path
    );
    chart.with_projection(|mut p| {
        p.pitch = 0.45;
        p.yaw = 0.7;
        p.scale = 0.85;
        p.into_matrix()
    });
    tri!(
        chart
            .configure_axes()
            .x_formatter(&|v| format!("x {v:.1}"))
            .y_formatter(&|v| format!("-z {v:.1}"))
            .z_formatter(&|v| format!("y {v:.1}"))
            .draw(),
        path
    );
    if let Some((_, s, _)) = runs.first() {
        tri!(
            chart.draw_series(LineSeries::new(
                thin(s).map(|p| (p.reference[0], -p.reference[2], p.reference[1])),
                BLACK.stroke_width(2)
            )),
            path
        )
        .label("reference")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2)));
    }
    for (name, s, color) in runs {
        let color = *color;
        tri!(
            chart.draw_series(LineSeries::new(
                thin(s).map(|p| (p.truth[0], -p.truth[2], p.truth[1])),
                color.stroke_width(1)
            )),
            path
        )
        .label(name.to_string())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2)));
    }
    legend(&mut chart, path)
}

pub(super) fn figure(
    dir: &Path,
    name: &str,
    size: (u32, u32),
    draw: impl FnOnce(&Area, &Path) -> Result<(), Error>,
) -> Result<PathBuf, Error> {
    let path = dir.join(name);
    {
        let root = SVGBackend::new(&path, size).into_drawing_area();
        tri!(root.fill(&WHITE), &path);
        draw(&root, &path)?;
        tri!(root.present(), &path);
    }
    Ok(path)
}
