//! `paper`: reproduces Section 5 of Sensors 2020, 20(24), 7084 in-process.
//!
//! `cargo run --release --bin paper -- --out DIR [--seed N] [--duration S] [--plots]`

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Parser;

use research::paper::{self, Inputs, Options, Report};

/// Reproduce the paper's simulations (Section 5): observers, controllers, claims.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Output directory: paper.json, tables.md, runs/*.csv, figures/*.svg.
    #[arg(long)]
    out: PathBuf,
    /// Noise seed used by every run.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Simulated duration of every run (s); the paper does not state its own.
    #[arg(long, default_value_t = 100.0)]
    duration: f64,
    /// Also draw the figures (SVG) like the paper's Figures 6-18.
    #[arg(long)]
    plots: bool,
    /// Sample rate of the CSV time series (Hz); 0 writes no CSV.
    #[arg(long, default_value_t = 10.0)]
    csv_rate: f64,
    /// Worker threads (default: available cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Read configuration from this directory (laid out like config/) instead of the
    /// copy embedded at build time.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Use this controllers file instead of controllers.toml (e.g. for an ablation).
    #[arg(long)]
    controllers: Option<PathBuf>,
    /// Also run the schemes of this controllers file in Scenarios 1-3, tabulated below
    /// the paper's five (candidates for the default; repeatable).
    #[arg(long)]
    also: Vec<PathBuf>,
    /// Sensitivity study: replace the paper's noise sigma (1e-5 m and rad) by this
    /// value in every scenario (0 = no noise).
    #[arg(long)]
    noise_sigma: Option<f64>,
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("paper: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    anyhow::ensure!(
        cli.duration.is_finite() && cli.duration > 0.0,
        "--duration must be a positive number of seconds"
    );
    anyhow::ensure!(
        cli.csv_rate.is_finite() && cli.csv_rate >= 0.0,
        "--csv-rate must be >= 0"
    );
    let started = Instant::now();
    let mut inputs = match (&cli.config, &cli.controllers) {
        (None, None) => Inputs::embedded()?,
        (dir, ctl) => Inputs::new(dir.clone(), ctl.clone())?,
    };
    for path in &cli.also {
        inputs.add_controllers(path)?;
    }
    let mut jobs = paper::jobs(&inputs)?;
    if let Some(sigma) = cli.noise_sigma {
        anyhow::ensure!(
            sigma.is_finite() && (0.0..=1.0).contains(&sigma),
            "--noise-sigma must be in [0, 1]"
        );
        paper::override_noise(&mut jobs, sigma);
    }
    let period = jobs.first().map_or(1e-3, |j| j.scenario.sensor_period);
    let want_samples = cli.plots || cli.csv_rate > 0.0;
    let rate = if cli.csv_rate > 0.0 {
        cli.csv_rate
    } else {
        10.0
    };
    let record_every = if want_samples {
        ((1.0 / rate) / period).round().max(1.0) as usize
    } else {
        0
    };
    let opts = Options {
        seed: cli.seed,
        duration: cli.duration,
        record_every,
        threads: cli
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    let bar = research::progress::bar(jobs.len() as u64, "simulations");
    let results = paper::run_all(&jobs, &opts, &|_| bar.inc(1))?;
    bar.finish_and_clear();
    let simulated = started.elapsed();
    let report = Report::new(&jobs, &results, &opts);

    std::fs::create_dir_all(&cli.out).with_context(|| format!("creating {}", cli.out.display()))?;
    let json = serde_json::to_string_pretty(&report)? + "\n";
    write_atomic(&cli.out.join("paper.json"), json.as_bytes())?;
    let tables = report.tables();
    write_atomic(&cli.out.join("tables.md"), tables.as_bytes())?;
    if cli.csv_rate > 0.0 {
        let dir = cli.out.join("runs");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        for (job, r) in jobs.iter().zip(&results) {
            paper::csv::write(&dir.join(format!("{}.csv", job.slug())), &r.samples)?;
        }
    }
    if cli.plots {
        let files = paper::plots::write_all(&cli.out.join("figures"), &jobs, &results)?;
        eprintln!(
            "wrote {} figures to {}",
            files.len(),
            cli.out.join("figures").display()
        );
    }
    print!("{tables}");
    eprintln!(
        "{} simulations of {} s in {:.2} s ({:.2} s with output) -> {}",
        jobs.len(),
        cli.duration,
        simulated.as_secs_f64(),
        started.elapsed().as_secs_f64(),
        cli.out.join("paper.json").display()
    );
    Ok(())
}

/// Writes `bytes` to a temporary file next to `path`, then renames it over `path`.
fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}
