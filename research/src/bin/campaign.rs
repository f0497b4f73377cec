//! `campaign`: the Monte Carlo campaign of every scheme (see `research::montecarlo`
//! and docs/campaign.md).
//!
//! `campaign run --cases 1000 --seed 1 --out out/mc` runs every case for every scheme
//! of the controllers file; `--shard K/N` only the cases `i` with `i mod N = K - 1`;
//! `campaign merge --out out/mc out/mc-1 out/mc-2 ...` combines shard directories
//! into the directory one unsharded run writes, byte for byte; `campaign select`
//! rewrites a directory without some schemes and with another default; `campaign
//! tune --space FILE` chooses a scheme's factors by Nelder-Mead on training cases.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use research::montecarlo::{self, Options, merge, run, shard::Shard};
use research::tune;

/// Monte Carlo campaign: every scheme on the same randomized cases.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Runs the campaign's cases (or one shard of them) and writes an output
    /// directory.
    Run {
        /// Cases of the whole campaign.
        #[arg(long, default_value_t = 1000)]
        cases: u64,
        /// Master seed: case i is drawn from (seed, i) alone.
        #[arg(long, default_value_t = montecarlo::HELD_OUT_SEED)]
        seed: u64,
        /// Output directory (campaign.json, cases.jsonl, runs.jsonl, summary.md, SVGs).
        #[arg(long)]
        out: PathBuf,
        /// Run only shard K of N (1-based): the cases i with i mod N = K - 1.
        #[arg(long, default_value = "1/1")]
        shard: Shard,
        /// Worker threads (default: available cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Controllers file (default: the embedded config/controllers.toml); every
        /// scheme in it runs.
        #[arg(long)]
        controllers: Option<PathBuf>,
        /// Another controllers file whose schemes run too, after those (repeatable;
        /// e.g. research/candidates/rate-observer.toml); a name twice is refused.
        #[arg(long)]
        also: Vec<PathBuf>,
        /// The scheme whose wins are counted (default: the daemon's, the
        /// `[vehicle] controller` of config/autopilot.toml).
        #[arg(long)]
        default: Option<String>,
        /// Simulated seconds per run.
        #[arg(long, default_value_t = montecarlo::DURATION)]
        duration: f64,
    },
    /// Tunes the factors of a space file's scheme by Nelder-Mead on training cases,
    /// against the other schemes of the controllers file (docs/campaign.md).
    Tune {
        /// The space file (e.g. research/candidates/nreso-tune.toml).
        #[arg(long)]
        space: PathBuf,
        /// Training cases.
        #[arg(long, default_value_t = 150)]
        cases: u64,
        /// Training master seed (the held-out seed is refused).
        #[arg(long, default_value_t = 1001)]
        seed: u64,
        /// Nelder-Mead iterations.
        #[arg(long, default_value_t = 30)]
        iterations: u64,
        /// What is minimised: the soft counts of RMSET losses (`counts`), or those and
        /// INT against the base's (`counts-int`).
        #[arg(long, value_enum, default_value_t = tune::objective::Objective::Counts)]
        objective: tune::objective::Objective,
        /// Output directory (evaluations.jsonl, best.toml, summary.md).
        #[arg(long)]
        out: PathBuf,
        /// Worker threads (default: available cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Controllers file (default: the embedded config/controllers.toml).
        #[arg(long)]
        controllers: Option<PathBuf>,
        /// Simulated seconds per run.
        #[arg(long, default_value_t = montecarlo::DURATION)]
        duration: f64,
    },
    /// Rewrites a campaign directory without some schemes and with another default,
    /// as a run of only the schemes kept would write it.
    Select {
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// The scheme whose wins are counted.
        #[arg(long)]
        default: String,
        /// Schemes left out (repeatable).
        #[arg(long)]
        drop: Vec<String>,
        /// The campaign directory read.
        input: PathBuf,
    },
    /// Merges shard directories into one (the same bytes as an unsharded run).
    Merge {
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Shard directories (written by `campaign run --shard K/N`).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
}

fn main() -> std::process::ExitCode {
    match real_main(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("campaign: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn headline(out: &std::path::Path) -> Result<()> {
    let p = out.join(montecarlo::output::SUMMARY);
    let md = std::fs::read_to_string(&p).with_context(|| p.display().to_string())?;
    if let Some(l) = md.lines().find(|l| l.starts_with("**")) {
        println!("{l}");
    }
    println!("summary: {}", p.display());
    Ok(())
}

fn real_main(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            cases,
            seed,
            out,
            shard,
            threads,
            controllers,
            also,
            default,
            duration,
        } => {
            let mut schemes = run::schemes(controllers.as_deref())?;
            for path in &also {
                research::paper::inputs::extend_controllers(&mut schemes, path)?;
            }
            let opts = Options {
                cases,
                seed,
                duration,
                shard,
                threads: threads
                    .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
                schemes,
                default: default.unwrap_or_else(run::daemon_default),
            };
            opts.check()?;
            let inputs = run::Inputs::embedded()?;
            let started = std::time::Instant::now();
            let figs = montecarlo::run_campaign(&inputs, &opts, &out)?;
            let runs = shard.cases(cases).count() * opts.schemes.len();
            let secs = started.elapsed().as_secs_f64();
            eprintln!(
                "campaign: {runs} runs of {duration} s on {} threads in {secs:.1} s \
                 ({:.3} s per run and thread), {} figures",
                opts.threads,
                secs * opts.threads as f64 / runs.max(1) as f64,
                figs.len()
            );
            headline(&out)
        }
        Command::Tune {
            space,
            cases,
            seed,
            iterations,
            objective,
            out,
            threads,
            controllers,
            duration,
        } => {
            let (path, text) = run::controllers_text(controllers.as_deref())?;
            let space = tune::space::Space::load(&space, (&path, &text))?;
            let schemes = run::parse_schemes(&path, &text)?;
            let opts = tune::Options {
                cases,
                seed,
                duration,
                iterations,
                objective,
                threads: threads
                    .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
            };
            let inputs = run::Inputs::embedded()?;
            let started = std::time::Instant::now();
            let tuned = tune::tune(&space, &schemes, &inputs, &opts)?;
            tune::output::write(&out, &space, &opts, &tuned)?;
            let best = &tuned.evaluations[tuned.best];
            eprintln!(
                "campaign: tuned in {:.1} s: {} evaluations, the best is evaluation {} \
                 (objective {:.5}, the base's {:.5})",
                started.elapsed().as_secs_f64(),
                tuned.evaluations.len(),
                tuned.best,
                best.score.objective,
                tuned.evaluations[0].score.objective
            );
            println!("best: {}", out.join(tune::output::BEST).display());
            Ok(())
        }
        Command::Select {
            out,
            default,
            drop,
            input,
        } => {
            let (meta, figs) = montecarlo::select::select(&out, &input, &drop, &default)?;
            eprintln!(
                "campaign: selected {} of the schemes of {}, {} figures",
                meta.schemes.len(),
                input.display(),
                figs.len()
            );
            headline(&out)
        }
        Command::Merge { out, shards } => {
            let (meta, figs) = merge::merge(&out, &shards)?;
            eprintln!(
                "campaign: merged {} directories: {} cases x {} schemes, {} figures",
                shards.len(),
                meta.cases,
                meta.schemes.len(),
                figs.len()
            );
            headline(&out)
        }
    }
}
