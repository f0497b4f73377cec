//! The guidance campaign (issue 11): random 3-D missions flown in process through the
//! daemon's own core against plant-sim's plant, in calm water and in a current, under
//! each configuration variant, all on the same missions and seeds. Prints the table and
//! writes `missions.json` (every flight), `summary.json` and `summary.md` to `--out`.
//!
//! ```sh
//! cargo run --release -p research --bin missions -- --missions 200 --seed 1 --out out/missions \
//!     --variant prioritized=prioritized.toml
//! ```

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;

use research::missions::fly::{Condition, Outcome};
use research::missions::generate::{Frames, Generator, RandomMission};
use research::missions::variants::{self, Base, Variant};
use research::missions::{self, Job, Summary, end_text};

/// Random missions through the daemon's core, per water condition and variant.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Number of random missions.
    #[arg(long, default_value_t = 200)]
    missions: usize,
    /// Campaign seed: mission i is drawn (and its noise seeded) from seed x 1000003 + i.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (missions.json, summary.json, summary.md); none: print only.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The daemon's configuration; default: the one embedded in the autopilot.
    #[arg(long)]
    config: Option<PathBuf>,
    /// A variant NAME=FILE.toml: overrides merged over the configuration (repeatable);
    /// `baseline`, the configuration as it is, is always flown first.
    #[arg(long = "variant")]
    variants: Vec<String>,
    /// Overrides of the baseline itself (FILE.toml): once the defaults of the
    /// configuration change, the file that restores today's behaviour keeps the
    /// baseline today's; default none (the configuration as it is).
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// The calm-water scenario; default: the embedded config/scenarios/dive.toml.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// The current of the second condition (m/s, north,east,down), applied to the calm
    /// scenario: default config/scenarios/noisy_current.toml's 0.3 m/s from the side
    /// (east), at the calm scenario's noise (fault_dive.toml's 0.43 m/s exceeds the
    /// frame's sway thrust beam-on: docs/guidance.md).
    #[arg(
        long,
        default_value = "0,0.3,0",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    current: Vec<f64>,
    /// Largest cross-track error aimed at in calm water (m).
    #[arg(long, default_value_t = 0.1)]
    target_calm: f64,
    /// Largest cross-track error aimed at in the current (m).
    #[arg(long, default_value_t = 0.3)]
    target_current: f64,
    /// Item positions: global (MAV_FRAME_GLOBAL_RELATIVE_ALT about the configured origin,
    /// as the shipped mission files) or local (MAV_FRAME_LOCAL_NED).
    #[arg(long, default_value = "global")]
    frame: String,
    /// Worker threads (default: available cores).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> std::process::ExitCode {
    match real_main(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("missions: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn real_main(cli: Cli) -> Result<()> {
    let started = std::time::Instant::now();
    let base = match &cli.config {
        Some(p) => Base::file(p)?,
        None => Base::embedded()?,
    };
    let mut variants = vec![match &cli.baseline {
        Some(f) => Variant::parse(&format!("{}={}", variants::BASELINE, f.display()))?,
        None => Variant::baseline(),
    }];
    for v in &cli.variants {
        let v = Variant::parse(v)?;
        anyhow::ensure!(
            variants.iter().all(|w| w.name != v.name),
            "variant {} named twice",
            v.name
        );
        variants.push(v);
    }
    let configs = variants
        .iter()
        .map(|v| base.config(v))
        .collect::<Result<Vec<_>, _>>()?;
    let calm = match &cli.scenario {
        Some(p) => plant_sim::Scenario::load(p).with_context(|| p.display().to_string())?,
        None => autopilot::daemon::embedded::scenario()?,
    };
    anyhow::ensure!(
        configs.iter().all(|c| c.frame == calm.frame),
        "the scenario's frame is not the configuration's: the daemon flies the scenario's"
    );
    let mut current = calm.clone();
    let v = &cli.current;
    anyhow::ensure!(v.len() == 3, "--current N,E,D: three numbers (m/s)");
    current.disturbance = plant_sim::Disturbance::Current {
        velocity: model::Vector4::new(v[0], v[1], v[2], 0.0),
    };
    let conditions = [
        Condition {
            name: "calm".into(),
            scenario: calm,
            target: cli.target_calm,
        },
        Condition {
            name: "current".into(),
            scenario: current,
            target: cli.target_current,
        },
    ];
    let cfg = &configs[0];
    let frames = match cli.frame.as_str() {
        "local" => Frames::Local,
        "global" => {
            let [lat, lon] = cfg
                .file
                .mission
                .origin
                .context("global items need [mission] origin")?;
            Frames::Global(mission::Origin { lat, lon })
        }
        other => anyhow::bail!("--frame {other}: global or local"),
    };
    let eta = conditions[0].scenario.initial.eta;
    let generator = Generator {
        start: [eta[0], eta[1], eta[2]],
        heading: eta[3],
        speed: cfg.file.mission.speed,
        frames,
    };
    let list = generator.missions(cli.seed, cli.missions);
    let jobs = missions::jobs(list.len(), conditions.len(), variants.len());
    let threads = cli
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let outcomes = missions::run_all(&configs, &conditions, &list, &jobs, threads);
    let mut summaries = Vec::new();
    for (ci, c) in conditions.iter().enumerate() {
        for (vi, v) in variants.iter().enumerate() {
            summaries.push(missions::summarize(
                &jobs,
                &outcomes,
                (vi, &v.name),
                (ci, c),
            ));
        }
    }
    let mut md = table(&summaries);
    legs_table(&mut md, &jobs, &outcomes, &list, &variants, &conditions);
    refusals(&mut md, &jobs, &outcomes, &variants, &conditions);
    let _ = writeln!(
        md,
        "\n{} missions (seed {}) x {} conditions x {} variants = {} flights in {:.1} s on {threads} threads.",
        list.len(),
        cli.seed,
        conditions.len(),
        variants.len(),
        jobs.len(),
        started.elapsed().as_secs_f64()
    );
    print!("{md}");
    if let Some(dir) = &cli.out {
        std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
        let flights: Vec<serde_json::Value> = jobs
            .iter()
            .zip(&outcomes)
            .map(|(j, o)| flight_json(j, o, &list[j.mission], &variants, &conditions))
            .collect();
        let write = |name: &str, text: String| {
            let p = dir.join(name);
            std::fs::write(&p, text).with_context(|| p.display().to_string())
        };
        write(
            "missions.json",
            serde_json::to_string_pretty(&flights)? + "\n",
        )?;
        let summary = serde_json::json!({
            "seed": cli.seed,
            "missions": list.len(),
            "config": base.path().display().to_string(),
            "variants": variants.iter().map(|v| serde_json::json!({
                "name": v.name,
                "file": v.file.as_ref().map(|f| f.display().to_string()),
                "overrides": v.overrides,
            })).collect::<Vec<_>>(),
            "current": cli.current,
            "summaries": summaries,
        });
        write(
            "summary.json",
            serde_json::to_string_pretty(&summary)? + "\n",
        )?;
        write("summary.md", md)?;
    }
    Ok(())
}

fn table(s: &[Summary]) -> String {
    let mut md = String::from(
        "| condition | variant | accepted / refused | completed | largest cross-track: max | p95 | median \
         | over target | median of p95 | turning at a waypoint: max | median time (s) | \
         saturated: missions, median / max (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for x in s {
        let _ = writeln!(
            md,
            "| {} | {} | {} / {} | {} | {:.3} m | {:.3} m | {:.3} m | {} (> {} m) | {:.3} m | {:.3} m | {:.1} | {}, {:.1} / {:.1} |",
            x.condition,
            x.variant,
            x.accepted,
            x.refused,
            x.completed,
            x.max,
            x.p95_of_max,
            x.median_of_max,
            x.over_target,
            x.target,
            x.median_p95,
            x.max_turning,
            x.median_time,
            x.saturated_missions,
            x.saturated_time.0,
            x.saturated_time.1,
        );
    }
    md
}

/// Heading changes into a leg (deg) tabulated apart.
const TURNS: [(f64, f64); 5] = [
    (0.0, 45.0),
    (45.0, 90.0),
    (90.0, 135.0),
    (135.0, 150.0),
    (150.0, 180.5),
];

/// The legs of accepted flights by the heading change into them: each leg's largest
/// cross-track error while it was current.
fn legs_table(
    md: &mut String,
    jobs: &[Job],
    outcomes: &[Outcome],
    list: &[RandomMission],
    variants: &[Variant],
    conditions: &[Condition],
) {
    md.push_str(
        "\nLegs by the heading change into them (each leg's largest cross-track error while \
         current; a leg that begins with the vehicle still off the previous one inherits \
         that):\n\n| condition | variant | heading change | legs | median | p95 | max | over target \
         |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (ci, c) in conditions.iter().enumerate() {
        for (vi, v) in variants.iter().enumerate() {
            for (lo, hi) in TURNS {
                let e: Vec<f64> = jobs
                    .iter()
                    .zip(outcomes)
                    .filter(|(j, o)| j.condition == ci && j.variant == vi && o.accepted())
                    .flat_map(|(j, o)| {
                        list[j.mission]
                            .legs
                            .iter()
                            .zip(&o.legs)
                            .filter(|(l, x)| l.turn >= lo && l.turn < hi && x.time > 0.0)
                            .map(|(_, x)| x.max)
                    })
                    .collect();
                let _ = writeln!(
                    md,
                    "| {} | {} | {lo:.0}-{:.0} deg | {} | {:.3} m | {:.3} m | {:.3} m | {} |",
                    c.name,
                    v.name,
                    hi.min(180.0),
                    e.len(),
                    missions::quantile(&e, 0.5),
                    missions::quantile(&e, 0.95),
                    e.iter().copied().fold(0.0, f64::max),
                    e.iter().filter(|x| **x > c.target).count(),
                );
            }
        }
    }
}

/// The refusals and unfinished flights, grouped by reason.
fn refusals(
    md: &mut String,
    jobs: &[Job],
    outcomes: &[Outcome],
    variants: &[Variant],
    conditions: &[Condition],
) {
    let mut seen = std::collections::BTreeMap::<(String, String, String), usize>::new();
    for (j, o) in jobs.iter().zip(outcomes) {
        if let (kind, Some(why)) = end_text(&o.end) {
            let key = (
                variants[j.variant].name.clone(),
                conditions[j.condition].name.clone(),
                format!("{kind}: {why}"),
            );
            *seen.entry(key).or_default() += 1;
        } else if !o.completed() {
            let key = (
                variants[j.variant].name.clone(),
                conditions[j.condition].name.clone(),
                end_text(&o.end).0.to_string(),
            );
            *seen.entry(key).or_default() += 1;
        }
    }
    if seen.is_empty() {
        return;
    }
    md.push_str("\n| variant | condition | not flown to the end | missions |\n|---|---|---|---|\n");
    for ((v, c, why), n) in seen {
        let _ = writeln!(md, "| {v} | {c} | {why} | {n} |");
    }
}

fn flight_json(
    j: &Job,
    o: &Outcome,
    m: &RandomMission,
    variants: &[Variant],
    conditions: &[Condition],
) -> serde_json::Value {
    let (end, why) = end_text(&o.end);
    serde_json::json!({
        "mission": m.id,
        "seed": m.seed,
        "condition": conditions[j.condition].name,
        "variant": variants[j.variant].name,
        "end": end,
        "reason": why,
        "accepted": o.accepted(),
        "completed": o.completed(),
        "time": o.time,
        "max_cross_track": o.max,
        "p95_cross_track": o.p95,
        "max_cross_track_moving": o.max_moving,
        "max_cross_track_turning": o.max_turning,
        "turning_time": o.turning_time,
        "saturated_time": o.saturated_time,
        "worst_at": o.worst_at.0,
        "worst_leg": o.worst_at.1 + 1,
        "waypoints": m.waypoints.iter().map(|(_, p)| p.to_vec()).collect::<Vec<_>>(),
        "legs": m.legs.iter().enumerate().map(|(k, l)| serde_json::json!({
            "length": l.length,
            "turn_deg": l.turn,
            "depth_change": l.depth_change,
            "speed": l.speed,
            "max_cross_track": o.legs.get(k).map(|x| x.max),
            "time": o.legs.get(k).map(|x| x.time),
        })).collect::<Vec<_>>(),
    })
}
