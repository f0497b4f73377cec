//! `sensing`: issue 12's in-process campaign under realistic sensing (see
//! `research::sensing` and docs/sensing-campaign.md).
//!
//! `cargo run --release -p research --bin sensing -- --out out/sensing [--quick]` runs
//! the rule's calibration on the tuning seeds, then station keeping in a current,
//! Section 5.1's observers over a sweep of fix noise, the schemes of Scenarios 1-3 and
//! the fault detector, each under ideal and realistic sensing, and writes `sensing.md`
//! (tables) and `sensing.json` (every run).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;

use control::fdi::FdiConfig;
use research::sensing::report;
use research::sensing::studies::{self, Inputs, Plan};

/// The campaign under realistic sensing.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Output directory (sensing.md, sensing.json); none: print the tables only.
    #[arg(long)]
    out: Option<PathBuf>,
    /// A small campaign: 1 evaluation seed, 1 tuning seed, 30 s paper runs, no fault
    /// study.
    #[arg(long)]
    quick: bool,
    /// Evaluation seeds 1..=N.
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// Tuning seeds 1001..=1000+N (the rule's constant).
    #[arg(long, default_value_t = 3)]
    tuning_seeds: u64,
    /// Worker threads (default: available cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Station-keeping scenario; its `[sensors]` is the realistic suite of every study.
    #[arg(long, default_value = "config/scenarios/realistic_current.toml")]
    scenario: PathBuf,
    /// Fault detector settings.
    #[arg(long, default_value = "config/fdi.toml")]
    fdi: PathBuf,
    /// The ablation: a fused fix's correction reaches the observer as a step of its
    /// measurement instead of as a correction of its state.
    #[arg(long)]
    no_observer_correction: bool,
}

fn main() -> std::process::ExitCode {
    match real_main(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sensing: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn real_main(cli: Cli) -> Result<()> {
    let started = std::time::Instant::now();
    let text = std::fs::read_to_string(&cli.fdi).with_context(|| cli.fdi.display().to_string())?;
    let fdi: FdiConfig = toml::from_str(&text).with_context(|| cli.fdi.display().to_string())?;
    fdi.check().map_err(anyhow::Error::msg)?;
    let station = plant_sim::Scenario::load(&cli.scenario)
        .with_context(|| cli.scenario.display().to_string())?;
    let suite = station
        .sensors
        .clone()
        .context("the station scenario has no [sensors] table")?;
    let mut inputs = Inputs {
        paper: research::paper::Inputs::embedded()?,
        station,
        suite,
        fdi,
        nav: navigation::NavConfig::default(),
        nav_paper: navigation::NavConfig::default(),
        correct_observer: !cli.no_observer_correction,
    };
    let (seeds, tuning) = if cli.quick {
        (1, 1)
    } else {
        (cli.seeds, cli.tuning_seeds)
    };
    let threads = cli
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let plan = Plan {
        seeds: (1..=seeds).collect(),
        tuning: (1001..=1000 + tuning).collect(),
        sigmas: vec![0.05, 0.2, 0.5],
        duration: if cli.quick { 30.0 } else { 100.0 },
        threads,
    };
    let cal = research::sensing::calibrate::calibrate(&mut inputs, &plan)?;
    let mut md = format!(
        "# Issue 12 under realistic sensing\n\nEvaluation seeds {:?}, tuning seeds {:?}; \
         paper-trajectory runs {} s; realistic suite of `{}` (fix noise swept), \
         navigator defaults (accelerometer-aided horizontal model) but its velocity \
         random walk, calibrated below; the constant-velocity model as an ablation; \
         control at the IMU tick (250 Hz) on the fused estimate; ideal: the scenario's \
         own pose at its own rate.\n\n",
        plan.seeds,
        plan.tuning,
        plan.duration,
        cli.scenario.display()
    );
    report::calibration(&mut md, &cal, &plan);
    let mut json = Vec::new();

    let jobs = studies::station_jobs(&inputs, &plan)?;
    let figs = studies::run_jobs(&jobs, threads, "station keeping");
    report::station(&mut md, &jobs, &figs);
    json.extend(report::json("station", &jobs, &figs));

    let jobs = studies::observer_jobs(&inputs, &plan, &cal)?;
    let figs = studies::run_jobs(&jobs, threads, "Section 5.1 observers");
    report::observers(&mut md, &jobs, &figs, &plan);
    json.extend(report::json("observers", &jobs, &figs));

    let jobs = studies::scheme_jobs(&inputs, &plan, &cal)?;
    let figs = studies::run_jobs(&jobs, threads, "Scenarios 1-3");
    report::schemes(&mut md, &jobs, &figs);
    json.extend(report::json("schemes", &jobs, &figs));

    if !cli.quick {
        let jobs = studies::fault_jobs(&inputs, &plan)?;
        let figs = studies::run_jobs(&jobs, threads, "fault detector");
        report::faults(&mut md, &jobs, &figs);
        json.extend(report::json("faults", &jobs, &figs));
    }
    let _ = std::fmt::Write::write_fmt(
        &mut md,
        format_args!(
            "{} wall-clock s on {threads} threads.\n",
            format_args!("{:.1}", started.elapsed().as_secs_f64())
        ),
    );
    print!("{md}");
    if let Some(dir) = &cli.out {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join("sensing.md"), &md)?;
        std::fs::write(
            dir.join("sensing.json"),
            serde_json::to_string_pretty(&json)? + "\n",
        )?;
    }
    Ok(())
}
