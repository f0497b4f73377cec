//! Figures like the paper's Figures 6-18, as SVG (plotters' SVG backend writes text as
//! SVG text, so no font library is needed).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Group, Job, OBSERVER_SCALES, OBSERVERS, SCHEMES};
use crate::Error;
use crate::sim::{RunResult, Sample};

const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 150, 60),    // FADSC+FAESO: green, as in the paper
    RGBColor(31, 119, 180),  // blue
    RGBColor(255, 127, 14),  // orange
    RGBColor(214, 39, 40),   // red
    RGBColor(148, 103, 189), // purple
    RGBColor(90, 90, 90),    // grey
];
const CHANNELS: [&str; 4] = ["x (m)", "y (m)", "z (m)", "psi (rad)"];
/// At most this many points per drawn line.
const MAX_POINTS: usize = 1000;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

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
struct Line {
    name: String,
    color: RGBColor,
    points: Vec<(f64, f64)>,
}

fn thin(samples: &[Sample]) -> impl Iterator<Item = &Sample> {
    let step = samples.len().div_ceil(MAX_POINTS).max(1);
    samples.iter().step_by(step)
}

fn series(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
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

fn line_panel(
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

fn bar_panel(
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

fn trajectory_panel(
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

fn figure(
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

/// Writes every figure into `dir`; returns the files written.
pub fn write_all(dir: &Path, jobs: &[Job], results: &[RunResult]) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let find = |g: Group, label: &str| {
        jobs.iter()
            .zip(results)
            .find(|(j, _)| j.group == g && j.label == label)
            .map(|(_, r)| r)
    };
    let color_of = |i: usize| PALETTE[i % PALETTE.len()];
    let mut out = Vec::new();

    // Figure 6: RMSEO of the observers.
    out.push(figure(
        dir,
        "fig06_observers_rmseo.svg",
        (1000, 420),
        |root, path| {
            for (area, scale) in root.split_evenly((1, 2)).iter().zip(OBSERVER_SCALES) {
                let bars: Vec<_> = OBSERVERS
                    .iter()
                    .enumerate()
                    .filter_map(|(i, (obs, _))| {
                        find(Group::Observers { scale }, obs)
                            .map(|r| (obs.to_string(), r.metrics.rmseo, color_of(i + 1)))
                    })
                    .collect();
                bar_panel(
                    area,
                    path,
                    &format!("RMSEO, s = {scale}"),
                    "RMSEO (eq 33)",
                    &bars,
                )?;
            }
            Ok(())
        },
    )?);

    // Figures 7 and 8: FAESO's fuzzy input and bandwidth, x channel.
    for (name, title, y_desc, pick) in [
        (
            "fig07_faeso_input_x.svg",
            "FAESO fuzzy input |e_bar_y|, x channel",
            "|e_bar_y| (m)",
            (|s: &Sample| s.innovation[0]) as fn(&Sample) -> f64,
        ),
        (
            "fig08_faeso_bandwidth_x.svg",
            "Observer bandwidth, x channel",
            "w_o (rad/s)",
            |s: &Sample| s.bandwidth[0],
        ),
    ] {
        let mut lines = Vec::new();
        for (i, scale) in OBSERVER_SCALES.into_iter().enumerate() {
            if let Some(r) = find(Group::Observers { scale }, "FAESO") {
                lines.push(Line {
                    name: format!("FAESO, s = {scale}"),
                    color: color_of(i * 3),
                    points: series(&r.samples, pick),
                });
            }
        }
        out.push(figure(dir, name, (900, 420), |root, path| {
            line_panel(root, path, title, y_desc, &lines)
        })?);
    }

    for n in 1..=3u8 {
        let g = Group::Controllers { scenario: n };
        let runs: Vec<(&str, &[Sample], RGBColor)> = SCHEMES
            .iter()
            .enumerate()
            .filter_map(|(i, s)| find(g, s).map(|r| (*s, r.samples.as_slice(), color_of(i))))
            .collect();
        let fig = [9, 12, 16][n as usize - 1];
        // Figures 9, 12, 16: 3-D trajectories and RMSET; 11, 13, 17: INT.
        out.push(figure(
            dir,
            &format!("fig{fig:02}_s{n}_trajectories.svg"),
            (1400, 560),
            |root, path| {
                let (left, right) = root.split_horizontally(760);
                trajectory_panel(&left, path, &format!("Scenario {n}: trajectories"), &runs)?;
                let bars: Vec<_> = SCHEMES
                    .iter()
                    .enumerate()
                    .filter_map(|(i, s)| {
                        find(g, s).map(|r| (s.to_string(), r.metrics.rmset, color_of(i)))
                    })
                    .collect();
                bar_panel(
                    &right,
                    path,
                    &format!("Scenario {n}: RMSET (eq 40)"),
                    "RMSET",
                    &bars,
                )
            },
        )?);
        let int_fig = [11, 13, 17][n as usize - 1];
        out.push(figure(
            dir,
            &format!("fig{int_fig:02}_s{n}_int.svg"),
            (700, 420),
            |root, path| {
                let bars: Vec<_> = SCHEMES
                    .iter()
                    .enumerate()
                    .filter_map(|(i, s)| {
                        find(g, s).map(|r| (s.to_string(), r.metrics.int, color_of(i)))
                    })
                    .collect();
                bar_panel(
                    root,
                    path,
                    &format!("Scenario {n}: INT (eq 39)"),
                    "INT (N s)",
                    &bars,
                )
            },
        )?);
        // Figure 10 (and its analogue for S2, S3): per-channel tracking.
        out.push(figure(
            dir,
            &format!("fig10_s{n}_channels.svg"),
            (1300, 820),
            |root, path| {
                for (c, area) in root.split_evenly((2, 2)).iter().enumerate() {
                    let mut lines = vec![];
                    if let Some((_, s, _)) = runs.first() {
                        lines.push(Line {
                            name: "reference".into(),
                            color: BLACK,
                            points: series(s, |p| p.reference[c]),
                        });
                    }
                    for (name, s, color) in &runs {
                        lines.push(Line {
                            name: name.to_string(),
                            color: *color,
                            points: series(s, |p| p.truth[c]),
                        });
                    }
                    line_panel(
                        area,
                        path,
                        &format!("Scenario {n}: {}", CHANNELS[c]),
                        CHANNELS[c],
                        &lines,
                    )?;
                }
                Ok(())
            },
        )?);
        // Figures 14 and 18: the lumped disturbance and its FAESO estimate.
        if let Some(r) = find(g, "FADSC+FAESO") {
            let fig = [0, 14, 18][n as usize - 1];
            let name = if fig > 0 {
                format!("fig{fig}_s{n}_disturbance.svg")
            } else {
                format!("fig_s{n}_disturbance.svg")
            };
            out.push(figure(dir, &name, (1300, 820), |root, path| {
                for (c, area) in root.split_evenly((2, 2)).iter().enumerate() {
                    let lines = [
                        Line {
                            name: "external tau_d (eq 32)".into(),
                            color: PALETTE[5],
                            points: series(&r.samples, |p| p.external[c]),
                        },
                        Line {
                            name: "lumped d (true)".into(),
                            color: BLACK,
                            points: series(&r.samples, |p| p.disturbance[c]),
                        },
                        Line {
                            name: "FAESO estimate".into(),
                            color: PALETTE[0],
                            points: series(&r.samples, |p| p.disturbance_hat[c]),
                        },
                    ];
                    let unit = if c == 3 { "N m" } else { "N" };
                    line_panel(
                        area,
                        path,
                        &format!("Scenario {n}: disturbance, {}", ["x", "y", "z", "psi"][c]),
                        unit,
                        &lines,
                    )?;
                }
                Ok(())
            })?);
            out.push(figure(
                dir,
                &format!("fig_s{n}_fadsc_adaptation.svg"),
                (1300, 420),
                |root, path| {
                    let (left, right) = root.split_horizontally(650);
                    let ch = ["x", "y", "z", "psi"];
                    let lines: Vec<Line> = (0..4)
                        .map(|c| Line {
                            name: ch[c].into(),
                            color: color_of(c + 1),
                            points: series(&r.samples, |p| p.bandwidth[c]),
                        })
                        .collect();
                    line_panel(&left, path, "FAESO bandwidth", "w_o (rad/s)", &lines)?;
                    let lines: Vec<Line> = (0..4)
                        .map(|c| Line {
                            name: ch[c].into(),
                            color: color_of(c + 1),
                            points: series(&r.samples, |p| p.rho[c]),
                        })
                        .collect();
                    line_panel(&right, path, "FADSC filter bandwidth", "rho (1/s)", &lines)
                },
            )?);
            if n == 3 {
                // Figure 15: the fault.
                out.push(figure(
                    dir,
                    "fig15_s3_fault.svg",
                    (900, 420),
                    |root, path| {
                        let lines = [
                            Line {
                                name: "thruster 1 commanded".into(),
                                color: BLACK,
                                points: series(&r.samples, |p| p.thrust_cmd[0]),
                            },
                            Line {
                                name: "thruster 1 produced".into(),
                                color: PALETTE[3],
                                points: series(&r.samples, |p| p.thrust[0]),
                            },
                        ];
                        line_panel(
                            root,
                            path,
                            "Scenario 3: 50% loss of thruster 1 from t = 10 s",
                            "thrust (N)",
                            &lines,
                        )
                    },
                )?);
            }
        }
    }
    Ok(out)
}
