//! The station-keeping table of the `faults` campaign.

use std::fmt::Write as _;

use control::fdi::{Diagnosis, Kind};
use research::campaign::{self, StationOutcome, quantile};

use super::{pct, secs};

/// A station-keeping run: noise seed, and thruster, loss and time of its fault.
pub type StationRun = (u64, Option<(usize, f64, f64)>);

/// Duration of a fault-free station-keeping run (s).
pub const STATION_DURATION: f64 = 60.0;

fn fault_time(o: &StationOutcome) -> f64 {
    o.fault.map_or(f64::INFINITY, |(_, _, at)| at)
}

/// Declarations before the fault (all of a fault-free run).
fn before(o: &StationOutcome) -> Vec<Diagnosis> {
    let at = fault_time(o);
    o.diagnoses.iter().filter(|d| d.at < at).copied().collect()
}

/// Declarations from the fault on, the cascade guard's left out.
fn after(o: &StationOutcome) -> Vec<Diagnosis> {
    let at = fault_time(o);
    o.diagnoses
        .iter()
        .filter(|d| d.at >= at && d.kind != Kind::Inconsistent)
        .copied()
        .collect()
}

/// How the first declaration after the fault went, counted: e.g. `Dead 2: 3, none: 7`.
fn first_kinds(runs: &[&StationOutcome]) -> String {
    let mut seen: Vec<(String, usize)> = Vec::new();
    for o in runs.iter().filter(|o| o.fault.is_some()) {
        let at = fault_time(o);
        let key = o
            .diagnoses
            .iter()
            .find(|d| d.at >= at)
            .map_or("none".into(), |d| {
                format!("{:?} {}", d.kind, control::fdi::names(d.thrusters))
            });
        match seen.iter_mut().find(|(k, _)| *k == key) {
            Some((_, n)) => *n += 1,
            None => seen.push((key, 1)),
        }
    }
    if seen.is_empty() {
        return "-".into();
    }
    seen.iter()
        .map(|(k, n)| format!("{k}: {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The station-keeping table: fault free, and with thruster 2 losing 75 %.
pub fn station_table(
    md: &mut String,
    st: &[StationOutcome],
    station: &plant_sim::Scenario,
    cli: &super::Cli,
) {
    let _ = writeln!(
        md,
        "## Station keeping in a current\n\n`{}` ({}), noise {:e} m / {:e} rad: {} \
         holding (0, 0, {} m, 0), reached from the surface in {} s; fault free for {} s, \
         or thruster 2 losing 75 % at a time drawn in [15, 40] s (a loss not declared \
         within {} s is missed); seeds 1..={}. Excursion: largest horizontal distance of \
         the true position from the station once there.\n\n| runs | runs with a \
         declaration | declarations (of which refused by the guard) | thrusters switched \
         off | excursion max (m) | declared | isolated right | delay p95 (s) | refused by the \
         guard after the fault | first declaration after the fault |\n\
         |---|---|---|---|---|---|---|---|---|---|",
        cli.station_scenario.display(),
        station.frame.name,
        station.noise.sigma_position,
        station.noise.sigma_yaw,
        cli.scheme,
        campaign::STATION_DEPTH,
        campaign::STATION_RAMP,
        STATION_DURATION,
        campaign::HORIZON,
        cli.station_seeds,
    );
    for faulty in [false, true] {
        let runs: Vec<&StationOutcome> =
            st.iter().filter(|o| o.fault.is_some() == faulty).collect();
        let delays: Vec<f64> = runs
            .iter()
            .filter_map(|o| after(o).first().map(|d| d.at - fault_time(o)))
            .collect();
        let right = runs
            .iter()
            .filter(|o| {
                after(o)
                    .iter()
                    .find(|d| d.kind != Kind::Ambiguous)
                    .is_some_and(|d| d.thrusters == 1 << o.fault.map_or(0, |f| f.0))
            })
            .count();
        let false_decl: usize = runs.iter().map(|o| before(o).len()).sum();
        let refused: usize = runs
            .iter()
            .map(|o| {
                before(o)
                    .iter()
                    .filter(|d| d.kind == Kind::Inconsistent)
                    .count()
            })
            .sum();
        let off: usize = runs
            .iter()
            .map(|o| {
                let k = o.fault.map(|f| f.0);
                (0..6)
                    .filter(|&j| Some(j) != k && o.effectiveness[j] == 0.0)
                    .count()
            })
            .sum();
        let _ = writeln!(
            md,
            "| {} {} | {} | {} ({}) | {} | {:.3} | {} | {} | {} | {} | {} |",
            runs.len(),
            if faulty {
                "with the fault (before it)"
            } else {
                "fault free"
            },
            runs.iter().filter(|o| !before(o).is_empty()).count(),
            false_decl,
            refused,
            off,
            runs.iter().map(|o| o.excursion).fold(0.0, f64::max),
            if faulty {
                pct(delays.len(), runs.len())
            } else {
                "-".into()
            },
            if faulty {
                pct(right, runs.len())
            } else {
                "-".into()
            },
            if faulty {
                secs(quantile(&delays, 0.95))
            } else {
                "-".into()
            },
            runs.iter()
                .map(|o| {
                    o.diagnoses
                        .iter()
                        .filter(|d| d.at >= fault_time(o) && d.kind == Kind::Inconsistent)
                        .count()
                })
                .sum::<usize>(),
            first_kinds(&runs),
        );
    }
    md.push('\n');
}
