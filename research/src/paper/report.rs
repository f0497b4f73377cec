//! `paper.json` and the printed tables.

use std::fmt::Write as _;

use serde::Serialize;

use super::claims::{Claim, evaluate};
pub use super::rows::{ControllerRow, ObserverRow};
use super::{Group, Job, OBSERVER_SCALES, OBSERVERS, Options, SCHEMES};
use crate::sim::RunResult;

/// Everything `paper.json` holds.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Report {
    /// Noise seed.
    pub seed: u64,
    /// Simulated duration of each run (s).
    pub duration_s: f64,
    /// Section 5.1.
    pub observers: Vec<ObserverRow>,
    /// Section 5.2.
    pub controllers: Vec<ControllerRow>,
    /// Each claim of Section 5 and whether this reproduction supports it.
    pub claims: Vec<Claim>,
}

fn arr(v: &model::Vector4) -> [f64; 4] {
    [v[0], v[1], v[2], v[3]]
}

impl Report {
    /// Builds the report from the jobs and their results (same order).
    pub fn new(jobs: &[Job], results: &[RunResult], opts: &Options) -> Report {
        let mut observers = Vec::new();
        let mut controllers = Vec::new();
        for (job, r) in jobs.iter().zip(results) {
            let m = &r.metrics;
            match job.group {
                Group::Observers { scale } => observers.push(ObserverRow {
                    scale,
                    observer: job.label.clone(),
                    rmseo: m.rmseo,
                    rmseo_per_channel: arr(&m.estimation_sq.map(f64::sqrt)),
                    mean_bandwidth: arr(&m.mean_bandwidth),
                    rmset: m.rmset,
                }),
                Group::Controllers { scenario } => controllers.push(ControllerRow {
                    scenario,
                    controller: job.label.clone(),
                    rmset: m.rmset,
                    int: m.int,
                    rms_tracking: m.rms_tracking(),
                    rmset_per_channel: arr(&m.tracking_sq.map(f64::sqrt)),
                    int_per_channel: arr(&m.effort),
                    rmset_after_10s: m.rmset_after_10s(),
                    max_error_after_10s: arr(&m.max_error_after_10s),
                    disturbance_int: m.disturbance_int,
                    saturated_steps: m.saturated_steps,
                    mean_bandwidth: arr(&m.mean_bandwidth),
                    mean_rho: arr(&m.mean_rho),
                }),
            }
        }
        let claims = evaluate(&observers, &controllers);
        Report {
            seed: opts.seed,
            duration_s: opts.duration,
            observers,
            controllers,
            claims,
        }
    }

    /// RMSEO of `observer` at `scale`.
    pub fn rmseo(&self, scale: u32, observer: &str) -> Option<f64> {
        self.observers
            .iter()
            .find(|r| r.scale == scale && r.observer == observer)
            .map(|r| r.rmseo)
    }

    /// The Section 5.2 row of `controller` in `scenario`.
    pub fn row(&self, scenario: u8, controller: &str) -> Option<&ControllerRow> {
        self.controllers
            .iter()
            .find(|r| r.scenario == scenario && r.controller == controller)
    }

    /// The Section 5.2 schemes in report order: the paper's five, then any other scheme
    /// of the controllers file that was run.
    pub fn schemes(&self) -> Vec<&str> {
        let mut out: Vec<&str> = SCHEMES.to_vec();
        for r in &self.controllers {
            if !out.contains(&r.controller.as_str()) {
                out.push(&r.controller);
            }
        }
        out
    }

    /// The tables as Markdown (printed by `paper` and pasted into README).
    pub fn tables(&self) -> String {
        let schemes = self.schemes();
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Section 5.1, RMSEO (eq 33, N s^1/2), seed {}, {} s\n",
            self.seed, self.duration_s
        );
        let _ = writeln!(
            s,
            "| observer | s = 50 | s = 300 | mean w_x at 50 / 300 (rad/s) |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|");
        for (obs, _) in OBSERVERS {
            let cell = |scale| {
                self.rmseo(scale, obs)
                    .map_or("-".into(), |v| format!("{v:.2}"))
            };
            let bw = |scale: u32| {
                self.observers
                    .iter()
                    .find(|r| r.scale == scale && r.observer == obs)
                    .map_or("-".into(), |r| format!("{:.1}", r.mean_bandwidth[0]))
            };
            let [a, b] = OBSERVER_SCALES;
            let _ = writeln!(
                s,
                "| {obs} | {} | {} | {} / {} |",
                cell(a),
                cell(b),
                bw(a),
                bw(b)
            );
        }
        let _ = writeln!(
            s,
            "\nSection 5.2, RMSET (eq 40, m s^1/2) and INT (eq 39, N s)\n"
        );
        let _ = writeln!(
            s,
            "| scheme | RMSET S1 | RMSET S2 | RMSET S3 | INT S1 | INT S2 | INT S3 |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|");
        for &scheme in &schemes {
            let mut line = format!("| {scheme} |");
            for pick in [
                |r: &ControllerRow| (r.rmset, 3),
                |r: &ControllerRow| (r.int, 0),
            ] {
                for n in 1..=3 {
                    match self.row(n, scheme) {
                        Some(r) => {
                            let (v, digits) = pick(r);
                            let sat = if r.saturated_steps > 0 { " (sat)" } else { "" };
                            let _ = write!(line, " {v:.digits$}{sat} |");
                        }
                        None => line.push_str(" - |"),
                    }
                }
            }
            let _ = writeln!(s, "{line}");
        }
        let _ = writeln!(s, "\n(sat): a thruster reached its limit during the run.\n");
        if schemes.len() > SCHEMES.len() {
            let _ = writeln!(
                s,
                "Below PD: other schemes of the controllers file, not the paper's; the \
                 claims are about the paper's five.\n"
            );
        }
        let _ = writeln!(
            s,
            "Beyond the paper's metrics: RMSET over t >= 10 s (m s^1/2), largest |e| over \
             t >= 10 s in x, y, z (m) and psi (rad), INT of the disturbance itself (N s)\n"
        );
        let _ = writeln!(
            s,
            "| scheme | scenario | RMSET t>=10 s | max abs e x, y, z, psi | INT of tau_d |"
        );
        let _ = writeln!(s, "|---|---:|---:|---|---:|");
        for n in 1..=3 {
            for &scheme in &schemes {
                if let Some(r) = self.row(n, scheme) {
                    let e = r.max_error_after_10s;
                    let _ = writeln!(
                        s,
                        "| {scheme} | {n} | {:.3} | {:.3}, {:.3}, {:.3}, {:.3} | {:.0} |",
                        r.rmset_after_10s, e[0], e[1], e[2], e[3], r.disturbance_int
                    );
                }
            }
        }
        let _ = writeln!(s);
        let _ = writeln!(s, "Claims of Section 5:\n");
        for c in &self.claims {
            let verdict = if c.holds {
                "supported"
            } else {
                "NOT reproduced"
            };
            let _ = writeln!(
                s,
                "- [{}] {} **{verdict}**: {}",
                c.id, c.statement, c.evidence
            );
        }
        s
    }
}
