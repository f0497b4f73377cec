//! The guidance campaign of issue 11: random 3-D missions flown in process through the
//! daemon's own core (`autopilot::daemon::Autopilot`: its control loop, executor and
//! allocation) against `plant_sim::Plant`, in each water condition, under each named
//! configuration variant, all on the same missions and noise seeds; what the `missions`
//! binary tabulates (docs/guidance.md).
//!
//! * [`geometry`]: the cross-track error of a point to a leg, the leg being flown;
//! * [`generate`]: the random missions (seeded, deterministic);
//! * [`variants`]: the base configuration and the variants' overrides;
//! * [`station`]: the ground station and I/O layer around the core;
//! * [`fly`]: one flight and its figures;
//! * here: the runs of a campaign and their summary per variant and condition.

pub mod fly;
pub mod generate;
pub mod geometry;
pub mod station;
pub mod variants;

use autopilot::daemon::DaemonConfig;

use fly::{Condition, End, Outcome, fly};
use generate::RandomMission;

/// The `q` quantile (0..1) of `v` (nearest rank; reorders `v`), 0 when empty.
pub fn quantile_f32(v: &mut [f32], q: f64) -> f32 {
    if v.is_empty() {
        return 0.0;
    }
    let i = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    *v.select_nth_unstable_by(i, f32::total_cmp).1
}

/// The `q` quantile (0..1) of `v` (nearest rank), NaN when empty.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    crate::campaign::quantile(v, q).unwrap_or(f64::NAN)
}

/// One flight of a campaign: a mission in a condition under a variant (indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// Mission.
    pub mission: usize,
    /// Condition.
    pub condition: usize,
    /// Variant.
    pub variant: usize,
}

/// Every flight: each mission in each condition under each variant.
pub fn jobs(missions: usize, conditions: usize, variants: usize) -> Vec<Job> {
    let mut out = Vec::with_capacity(missions * conditions * variants);
    for mission in 0..missions {
        for condition in 0..conditions {
            for variant in 0..variants {
                out.push(Job {
                    mission,
                    condition,
                    variant,
                });
            }
        }
    }
    out
}

/// Flies every job on `threads` threads (a progress bar on a terminal), in the jobs'
/// order.
pub fn run_all(
    configs: &[DaemonConfig],
    conditions: &[Condition],
    missions: &[RandomMission],
    jobs: &[Job],
    threads: usize,
) -> Vec<Outcome> {
    crate::pool::map_with_bar(jobs, threads, "missions", &|j: &Job| {
        fly(
            &configs[j.variant],
            &conditions[j.condition],
            &missions[j.mission],
        )
    })
}

/// A variant's figures in a condition.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Variant.
    pub variant: String,
    /// Condition.
    pub condition: String,
    /// Target for the largest cross-track error (m).
    pub target: f64,
    /// Missions flown or refused.
    pub missions: usize,
    /// Accepted at upload.
    pub accepted: usize,
    /// Refused at upload.
    pub refused: usize,
    /// Flown to the end.
    pub completed: usize,
    /// Accepted, not flown to the end (timeout, failsafe, not started).
    pub incomplete: usize,
    /// Accepted missions whose largest cross-track error exceeds the target.
    pub over_target: usize,
    /// Largest over accepted missions of each one's largest cross-track error (m).
    pub max: f64,
    /// The 95th percentile of the same (m).
    pub p95_of_max: f64,
    /// The median of the same (m).
    pub median_of_max: f64,
    /// The median of each mission's 95th percentile (m).
    pub median_p95: f64,
    /// Largest cross-track error while turning at a waypoint (m).
    pub max_turning: f64,
    /// Median time to complete (s), completed missions.
    pub median_time: f64,
    /// Median and largest time with a thruster at its limit (s).
    pub saturated_time: (f64, f64),
    /// Accepted missions with any thruster at its limit.
    pub saturated_missions: usize,
}

/// The summary of `outcomes` (in `jobs`' order) for variant `v` in condition `c`.
pub fn summarize(
    jobs: &[Job],
    outcomes: &[Outcome],
    v: (usize, &str),
    c: (usize, &Condition),
) -> Summary {
    let of: Vec<&Outcome> = jobs
        .iter()
        .zip(outcomes)
        .filter(|(j, _)| j.variant == v.0 && j.condition == c.0)
        .map(|(_, o)| o)
        .collect();
    let acc: Vec<&&Outcome> = of.iter().filter(|o| o.accepted()).collect();
    let maxes: Vec<f64> = acc.iter().map(|o| o.max).collect();
    let p95s: Vec<f64> = acc.iter().map(|o| o.p95).collect();
    let times: Vec<f64> = of
        .iter()
        .filter(|o| o.completed())
        .map(|o| o.time)
        .collect();
    let sat: Vec<f64> = acc.iter().map(|o| o.saturated_time).collect();
    let completed = of.iter().filter(|o| o.completed()).count();
    Summary {
        variant: v.1.into(),
        condition: c.1.name.clone(),
        target: c.1.target,
        missions: of.len(),
        accepted: acc.len(),
        refused: of.len() - acc.len(),
        completed,
        incomplete: acc.len() - completed,
        over_target: maxes.iter().filter(|m| **m > c.1.target).count(),
        max: maxes.iter().copied().fold(0.0, f64::max),
        p95_of_max: quantile(&maxes, 0.95),
        median_of_max: quantile(&maxes, 0.5),
        median_p95: quantile(&p95s, 0.5),
        max_turning: acc.iter().map(|o| o.max_turning).fold(0.0, f64::max),
        median_time: quantile(&times, 0.5),
        saturated_time: (quantile(&sat, 0.5), sat.iter().copied().fold(0.0, f64::max)),
        saturated_missions: sat.iter().filter(|s| **s > 0.0).count(),
    }
}

/// How a flight ended, in a word and the detail.
pub fn end_text(e: &End) -> (&'static str, Option<&str>) {
    match e {
        End::Refused(why) => ("refused", Some(why)),
        End::Complete => ("complete", None),
        End::Left(why) => ("left AUTO", Some(why)),
        End::Timeout => ("timeout", None),
        End::Lost => ("lost the leg (> 10 m off)", None),
        End::NotStarted(why) => ("not started", Some(why)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let mut v: Vec<f32> = (1..=100).rev().map(|i| i as f32).collect();
        assert_eq!(quantile_f32(&mut v, 0.95), 95.0);
        assert_eq!(quantile_f32(&mut v, 1.0), 100.0);
        assert_eq!(quantile_f32(&mut [], 0.5), 0.0);
        assert_eq!(jobs(2, 2, 3).len(), 12);
        assert_eq!(
            jobs(2, 2, 3)[4],
            Job {
                mission: 0,
                condition: 1,
                variant: 1
            }
        );
    }
}
