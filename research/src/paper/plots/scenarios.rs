//! Section 5.2's figures, per scenario: the 3-D trajectories with the RMSET (Figures
//! 9, 12, 16), the INT (11, 13, 17), the per-channel tracking (Figure 10 and its
//! analogues), the lumped disturbance and its FAESO estimate (14, 18), FAESO's and
//! FADSC's adaptation, and the fault of Scenario 3 (Figure 15).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::panels::{
    CHANNELS, Line, PALETTE, bar_panel, color_of, figure, line_panel, series, trajectory_panel,
};
use super::{Runs, Sample};
use crate::Error;
use crate::paper::{Group, SCHEMES};

/// Writes this family of figures into `dir`, appending the files written to `out`.
pub(super) fn write(dir: &Path, runs: &Runs, out: &mut Vec<PathBuf>) -> Result<(), Error> {
    let find = |g: Group, label: &str| runs.find(g, label);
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
    Ok(())
}
