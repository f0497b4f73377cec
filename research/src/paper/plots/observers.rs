//! Section 5.1's figures: the observers' RMSEO (Figure 6) and FAESO's fuzzy input and
//! bandwidth (Figures 7 and 8).

use std::path::{Path, PathBuf};

use super::panels::{Line, bar_panel, color_of, figure, line_panel, series};
use super::{Runs, Sample};
use crate::Error;
use crate::paper::{Group, OBSERVER_SCALES, OBSERVERS};

/// Writes this family of figures into `dir`, appending the files written to `out`.
pub(super) fn write(dir: &Path, runs: &Runs, out: &mut Vec<PathBuf>) -> Result<(), Error> {
    let find = |g: Group, label: &str| runs.find(g, label);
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
    Ok(())
}
