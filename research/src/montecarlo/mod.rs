//! The Monte Carlo campaign of issue 13 (binary `campaign`): every scheme of a
//! controllers file on the same randomized cases, RMSET (eq 40) and INT (eq 39) per
//! (case, scheme), how often the default scheme has the lowest RMSET, and the
//! RMSET-INT Pareto figures. docs/campaign.md describes the case space and the
//! outputs.
//!
//! * `cases`: the deterministic case generator (master seed, case index);
//! * `run`: one case for one scheme through [`crate::sim::run`];
//! * `shard`: `--shard K/N`;
//! * `meta`: `campaign.json` and the rows read back;
//! * `output`: an output directory, written from its lines alone;
//! * `merge`: shard directories into one, byte-identical to an unsharded run;
//! * `select`: a directory with schemes left out and another default counted;
//! * `summary`: the tables of `summary.md`;
//! * `margin`: the default's RMSET against the lowest of the others', case by case;
//! * `plot`: the Pareto SVGs.
//!
//! Deterministic: a row depends only on (master seed, case index, scheme, duration),
//! never on the thread count or the shard split.

pub mod cases;
pub mod margin;
pub mod merge;
pub mod meta;
pub mod output;
pub mod plot;
pub mod run;
pub mod select;
pub mod shard;
pub mod summary;

use std::path::{Path, PathBuf};

use control::ControllerSpec;

use crate::Error;
use cases::Case;
use meta::Meta;
use run::{Inputs, Row};
use shard::Shard;

/// The master seed the held-out campaign runs on (`campaign run`'s default): the
/// optimiser (`campaign tune`) refuses it as a training seed.
pub const HELD_OUT_SEED: u64 = 1;

/// Default duration of a run (s): almost the 20 pi s period of eq (32), and 1000
/// cases of every scheme within an hour of one core (the `paper` binary flies 100 s).
pub const DURATION: f64 = 60.0;

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    /// Cases of the whole campaign.
    pub cases: u64,
    /// Master seed.
    pub seed: u64,
    /// Simulated seconds per run.
    pub duration: f64,
    /// This directory's share.
    pub shard: Shard,
    /// Worker threads.
    pub threads: usize,
    /// The schemes, in order.
    pub schemes: Vec<ControllerSpec>,
    /// The scheme whose wins are counted (one of `schemes`).
    pub default: String,
}

impl Options {
    /// The campaign's `campaign.json`.
    pub fn meta(&self) -> Meta {
        Meta {
            format: meta::FORMAT,
            seed: self.seed,
            cases: self.cases,
            duration: self.duration,
            schemes: self.schemes.iter().map(|s| s.name.clone()).collect(),
            default: self.default.clone(),
            shard: self.shard.to_string(),
        }
    }

    /// Checks the options.
    pub fn check(&self) -> Result<(), Error> {
        let bad = |name: &str, message: String| {
            Err(Error::Variant {
                name: name.to_string(),
                message,
            })
        };
        if self.schemes.is_empty() {
            return bad("--controllers", "no scheme".to_string());
        }
        if !self.schemes.iter().any(|s| s.name == self.default) {
            return bad(
                "--default",
                format!("{:?} is not a scheme of the controllers file", self.default),
            );
        }
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= 1e4) {
            return bad(
                "--duration",
                format!("{} s is not in (0, 1e4]", self.duration),
            );
        }
        Ok(())
    }
}

/// The cases of this shard.
pub fn shard_cases(opts: &Options) -> Vec<Case> {
    opts.shard
        .cases(opts.cases)
        .map(|i| cases::generate(opts.seed, i, opts.duration))
        .collect()
}

/// Runs this shard's cases for every scheme on `opts.threads` threads (a progress
/// bar on a terminal) and returns the case lines and the row lines, in order.
pub fn run_shard(inputs: &Inputs, opts: &Options) -> (Vec<String>, Vec<String>) {
    let cases = shard_cases(opts);
    let jobs: Vec<(&Case, &ControllerSpec)> = cases
        .iter()
        .flat_map(|c| opts.schemes.iter().map(move |s| (c, s)))
        .collect();
    let rows: Vec<Row> = crate::pool::map_with_bar(
        &jobs,
        opts.threads,
        &format!("campaign {}", opts.shard),
        &|(c, s): &(&Case, &ControllerSpec)| run::run_one(inputs, c, s, opts.duration),
    );
    let case_lines = cases
        .iter()
        .map(|c| serde_json::to_string(c).expect("plain data"))
        .collect();
    (case_lines, rows.iter().map(Row::line).collect())
}

/// Runs this shard and writes `out`; returns the figures written.
pub fn run_campaign(inputs: &Inputs, opts: &Options, out: &Path) -> Result<Vec<PathBuf>, Error> {
    opts.check()?;
    let (cases, rows) = run_shard(inputs, opts);
    output::write(out, &opts.meta(), &cases, &rows)
}
