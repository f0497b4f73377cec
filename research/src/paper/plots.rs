//! Figures like the paper's Figures 6-18, as SVG (plotters' SVG backend writes text as
//! SVG text, so no font library is needed).
//!
//! * `panels`: the drawing primitives (line, bar and 3-D trajectory panels, one SVG
//!   file per figure);
//! * `observers`: Section 5.1 (Figures 6-8);
//! * `scenarios`: Section 5.2, per scenario (Figures 9-18).

use std::path::{Path, PathBuf};

use super::{Group, Job};
use crate::Error;
use crate::sim::{RunResult, Sample};

mod observers;
mod panels;
mod scenarios;

/// The runs of the reproduction, found by group and label.
struct Runs<'a> {
    jobs: &'a [Job],
    results: &'a [RunResult],
}

impl<'a> Runs<'a> {
    /// The result of the run `label` of group `g`, if it ran.
    fn find(&self, g: Group, label: &str) -> Option<&'a RunResult> {
        self.jobs
            .iter()
            .zip(self.results)
            .find(|(j, _)| j.group == g && j.label == label)
            .map(|(_, r)| r)
    }
}

/// Writes every figure into `dir`; returns the files written.
pub fn write_all(dir: &Path, jobs: &[Job], results: &[RunResult]) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let runs = Runs { jobs, results };
    let mut out = Vec::new();
    observers::write(dir, &runs, &mut out)?;
    scenarios::write(dir, &runs, &mut out)?;
    Ok(out)
}
