//! The paper's Section 5, reproduced in-process: which runs, their results, the claims.
//!
//! 21 closed-loop simulations: Section 5.1 (FADSC with FxLESO, FxHESO and FAESO at
//! disturbance scales 50 and 300) and Section 5.2 (five schemes in Scenarios 1-3), all
//! tracking eq (34) from `x1(0) = 0`, with the same noise seed. Each run is
//! deterministic, so the report depends only on the seed and the duration.

pub mod claims;
pub mod csv;
pub mod inputs;
pub mod plots;
pub mod report;
pub mod rows;

use guidance::PaperTrajectory;
use plant_sim::Scenario;

use crate::sim::{RunOptions, RunResult, run};
use control::{ControllerSpec, StepError};

pub use inputs::Inputs;
pub use report::Report;

/// Which comparison a run belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// Section 5.1 at disturbance scale s.
    Observers {
        /// s.
        scale: u32,
    },
    /// Section 5.2, scenario 1, 2 or 3.
    Controllers {
        /// Scenario number.
        scenario: u8,
    },
}

/// One simulation of the reproduction.
#[derive(Debug, Clone)]
pub struct Job {
    /// Its comparison.
    pub group: Group,
    /// Name in the report: observer name (Section 5.1) or scheme name (Section 5.2).
    pub label: String,
    /// Scenario.
    pub scenario: Scenario,
    /// Controller scheme.
    pub controller: ControllerSpec,
}

impl Job {
    /// A file-name-friendly identifier, e.g. `s1_fadsc_faeso` or `observers_s50_fxleso`.
    pub fn slug(&self) -> String {
        let label: String = self
            .label
            .to_lowercase()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        match self.group {
            Group::Observers { scale } => format!("observers_s{scale}_{label}"),
            Group::Controllers { scenario } => format!("s{scenario}_{label}"),
        }
    }
}

/// The observers of Section 5.1, as (report name, controller scheme name).
pub const OBSERVERS: [(&str, &str); 3] = [
    ("FxLESO", "FADSC+FxLESO"),
    ("FxHESO", "FADSC+FxHESO"),
    ("FAESO", "FADSC+FAESO"),
];
/// The schemes of Section 5.2, in the paper's order.
pub const SCHEMES: [&str; 5] = ["FADSC+FAESO", "DSC+ESO", "STSMC", "ASTSMC", "PD"];
/// Disturbance scales of Section 5.1.
pub const OBSERVER_SCALES: [u32; 2] = [50, 300];

/// Options of the reproduction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Noise seed of every run.
    pub seed: u64,
    /// Simulated duration of every run (s).
    pub duration: f64,
    /// Keep one sample every this many control steps (0 = none).
    pub record_every: usize,
    /// Worker threads.
    pub threads: usize,
}

/// The schemes of the controllers file that are neither the paper's five nor one of
/// Section 5.1's observers: candidates run beside them in Scenarios 1-3 (issue 13).
pub fn extra_schemes(inputs: &Inputs) -> Vec<String> {
    inputs
        .names()
        .filter(|n| !SCHEMES.contains(n) && !OBSERVERS.iter().any(|(_, s)| s == n))
        .map(str::to_string)
        .collect()
}

/// The 21 runs, in report order, then the extra schemes' (see [`extra_schemes`]).
pub fn jobs(inputs: &Inputs) -> Result<Vec<Job>, crate::Error> {
    let mut jobs = Vec::new();
    for scale in OBSERVER_SCALES {
        let scenario = inputs.scenario(&format!("paper_observers_s{scale}"))?;
        for (label, scheme) in OBSERVERS {
            jobs.push(Job {
                group: Group::Observers { scale },
                label: label.to_string(),
                scenario: scenario.clone(),
                controller: inputs.controller(scheme)?,
            });
        }
    }
    for n in 1..=3u8 {
        let scenario = inputs.scenario(&format!("paper_s{n}"))?;
        let extra = extra_schemes(inputs);
        for scheme in SCHEMES
            .iter()
            .copied()
            .chain(extra.iter().map(String::as_str))
        {
            jobs.push(Job {
                group: Group::Controllers { scenario: n },
                label: scheme.to_string(),
                scenario: scenario.clone(),
                controller: inputs.controller(scheme)?,
            });
        }
    }
    Ok(jobs)
}

/// Replaces the sensor noise standard deviation of every job (m on x, y, z and rad on
/// psi; 0 turns noise off), for sensitivity studies.
pub fn override_noise(jobs: &mut [Job], sigma: f64) {
    for j in jobs {
        j.scenario.noise.sigma_position = sigma;
        j.scenario.noise.sigma_yaw = sigma;
        j.scenario.noise.enabled = sigma > 0.0;
    }
}

/// Runs every job on `opts.threads` threads; results come back in job order whatever the
/// scheduling, so the output is deterministic.
pub fn run_all(
    jobs: &[Job],
    opts: &Options,
    progress: &(dyn Fn(&Job) + Sync),
) -> Result<Vec<RunResult>, StepError> {
    let run_opts = RunOptions {
        duration: opts.duration,
        seed: opts.seed,
        record_every: opts.record_every,
        fdi: None,
        reallocate: false,
    };
    crate::pool::map(jobs, opts.threads, &|job: &Job| {
        let r = run(&job.scenario, &job.controller, &PaperTrajectory, &run_opts);
        progress(job);
        r
    })
    .into_iter()
    .collect()
}
