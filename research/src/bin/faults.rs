//! `faults`: the thruster fault-detection campaign (see `research::campaign`).
//!
//! `cargo run --release --bin faults -- --out out/faults` runs the Monte Carlo grid,
//! the fault-free runs and Scenario 3 with and without reallocation, and writes
//! `faults.md` (tables) and `faults.json` (every run). `--noise-sigma S` sets the
//! position noise to S m and the yaw noise to S rad (the paper's: 1e-5). Station
//! keeping in a current (`--station-scenario`, the vectored frame) is run too: fault
//! free, and with a 75 % loss of thruster 2. Every run flies FADSC+FAESO, or the
//! scheme `--scheme NAME` names.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;

use control::fdi::FdiConfig;
use research::campaign::{self, Outcome, quantile};
use research::paper::Inputs;
use research::sim::{RunOptions, run};

#[path = "faults/station.rs"]
mod station;
use guidance::PaperTrajectory;
use station::{STATION_DURATION, StationRun, station_table};

/// Monte Carlo campaign of the thruster fault detector.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Output directory (faults.md, faults.json); none: print the tables only.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Detector settings.
    #[arg(long, default_value = "config/fdi.toml")]
    fdi: PathBuf,
    /// Noise seeds of the fault grid (1..=N).
    #[arg(long, default_value_t = 3)]
    seeds: u64,
    /// Noise seeds of the fault-free runs (101..): 6 runs of 100 s each.
    #[arg(long, default_value_t = 17)]
    healthy_seeds: u64,
    /// Worker threads (default: available cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Peak thrust of the null-space probe (N), overriding the settings file; 0 = off.
    #[arg(long)]
    probe: Option<f64>,
    /// Position noise (m) of every run, yaw noise alike (rad); default: the
    /// scenarios' own (Scenario 1: 1e-5).
    #[arg(long)]
    noise_sigma: Option<f64>,
    /// Station-keeping scenario (vectored frame in a current).
    #[arg(long, default_value = "config/scenarios/noisy_current.toml")]
    station_scenario: PathBuf,
    /// Noise seeds of the station-keeping runs (1..=N), each fault free for
    /// `STATION_DURATION` s and with thruster 2 losing 75 % at a time drawn in
    /// [15, 40] s; 0 = none.
    #[arg(long, default_value_t = 10)]
    station_seeds: u64,
    /// The control scheme every run flies (a name of `config/controllers.toml`); the
    /// campaign's documented figures are FADSC+FAESO's, the paper's scheme.
    #[arg(long, default_value = "FADSC+FAESO")]
    scheme: String,
    /// Another controllers file whose schemes `--scheme` may name (candidates, e.g.
    /// research/candidates/nreso-tuned.toml; repeatable).
    #[arg(long)]
    also: Vec<PathBuf>,
    /// Trace one case: THRUSTER(1-6, 0 = none),LOSS,SCALE,DELTA,SEED,FAULT_TIME (the
    /// middle of the trace), optionally DISTURBANCE_START (s).
    #[arg(long)]
    trace: Option<String>,
}

fn main() -> std::process::ExitCode {
    match real_main(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("faults: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn pct(n: usize, d: usize) -> String {
    if d == 0 {
        "-".into()
    } else {
        format!("{}/{} ({:.1}%)", n, d, 100.0 * n as f64 / d as f64)
    }
}

fn secs(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.2}"))
}

fn real_main(cli: Cli) -> Result<()> {
    let text = std::fs::read_to_string(&cli.fdi).with_context(|| cli.fdi.display().to_string())?;
    let mut cfg: FdiConfig =
        toml::from_str(&text).with_context(|| cli.fdi.display().to_string())?;
    if let Some(a) = cli.probe {
        cfg.probe_amplitude = a;
    }
    cfg.check().map_err(anyhow::Error::msg)?;
    let mut inputs = Inputs::embedded()?;
    for path in &cli.also {
        inputs.add_controllers(path)?;
    }
    let mut base = inputs.scenario("paper_s1")?;
    let mut station = plant_sim::Scenario::load(&cli.station_scenario)
        .with_context(|| cli.station_scenario.display().to_string())?;
    if let Some(n) = cli.noise_sigma {
        for s in [&mut base, &mut station] {
            s.noise.sigma_position = n;
            s.noise.sigma_yaw = n;
        }
    }
    let spec = inputs.controller(&cli.scheme)?;
    let threads = cli
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if let Some(t) = &cli.trace {
        return trace(&base, &spec, &cfg, t);
    }
    let started = std::time::Instant::now();
    let seeds: Vec<u64> = (1..=cli.seeds).collect();
    let healthy_seeds: Vec<u64> = (101..101 + cli.healthy_seeds).collect();
    let cases = campaign::fault_cases(&seeds);
    let healthy = campaign::healthy_cases(&healthy_seeds);
    let f = campaign::run_all(&base, &spec, &cfg, &cases, true, threads, "fault runs");
    let h = campaign::run_all(
        &base,
        &spec,
        &cfg,
        &healthy,
        true,
        threads,
        "fault-free runs",
    );
    let station_runs: Vec<StationRun> = (1..=cli.station_seeds)
        .flat_map(|seed| {
            let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(
                seed * 1_000_003 + 77,
            );
            let at = rand::RngExt::random_range(&mut rng, 15.0..40.0);
            [(seed, None), (seed, Some((1, 0.75, at)))]
        })
        .collect();
    let station_run = |(seed, fault): &StationRun| {
        let d = fault.map_or(STATION_DURATION, |(_, _, at)| at + campaign::HORIZON);
        campaign::run_station(&station, &spec, &cfg, *seed, *fault, d)
    };
    let st = research::pool::map_with_bar(&station_runs, threads, "station keeping", &station_run);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Thruster fault detection campaign\n\n{} tracking eq (34) on the paper frame, \
         eq (32) disturbance at s in {{50, 200, 300}}, with and without 30 % parameter \
         uncertainty; a fault of each thruster, loss in {{30, 50, 75, 100}} %, at a time drawn \
         in [5, 40] s; noise seeds 1..={}; a fault not declared within {} s is missed. \
         Measurement noise: {}. Detector: `{}`, {}.\n",
        cli.scheme,
        cli.seeds,
        campaign::HORIZON,
        cli.noise_sigma
            .map_or("the scenarios' (1e-5 m, 1e-5 rad)".into(), |n| format!(
                "{n:e} m on x, y, z and {n:e} rad on psi"
            )),
        cli.fdi.display(),
        if cfg.probe_amplitude > 0.0 {
            format!(
                "null-space probe {} N peak at {} Hz",
                cfg.probe_amplitude, cfg.probe_frequency
            )
        } else {
            "passive (no probe)".into()
        }
    );
    detection_table(&mut md, &f);
    step_table(&mut md, &f);
    healthy_table(&mut md, &h, &cfg);
    station_table(&mut md, &st, &station, &cli);
    scenario3_table(&mut md, &inputs, &spec, &cfg)?;
    let _ = writeln!(
        md,
        "{} + {} runs in {:.1} s on {threads} threads.",
        f.len(),
        h.len(),
        started.elapsed().as_secs_f64()
    );
    print!("{md}");
    if let Some(dir) = &cli.out {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join("faults.md"), &md)?;
        let json: Vec<serde_json::Value> = f.iter().chain(&h).map(outcome_json).collect();
        std::fs::write(
            dir.join("faults.json"),
            serde_json::to_string_pretty(&json)? + "\n",
        )?;
    }
    Ok(())
}

fn detection_table(md: &mut String, f: &[Outcome]) {
    md.push_str(
        "## Detection and isolation by loss\n\n| loss | runs | declared | delay p50 (s) | delay p95 (s) \
         | isolable: isolated right | thrusters 5-6: group {5, 6} declared | thrusters 5-6: then \
         named alone, right (p95 s) / wrong | ambiguity reported | wrong thruster \
         |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for loss in campaign::LOSSES {
        let of: Vec<&Outcome> = f.iter().filter(|o| o.case.loss == loss).collect();
        let delays: Vec<f64> = of.iter().filter_map(|o| o.delay).collect();
        let iso: Vec<&&Outcome> = of.iter().filter(|o| o.group.count_ones() == 1).collect();
        let grp: Vec<&&Outcome> = of.iter().filter(|o| o.group.count_ones() > 1).collect();
        let _ = writeln!(
            md,
            "| {:.0} % | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            loss * 100.0,
            of.len(),
            pct(delays.len(), of.len()),
            secs(quantile(&delays, 0.5)),
            secs(quantile(&delays, 0.95)),
            pct(iso.iter().filter(|o| o.correct()).count(), iso.len()),
            pct(grp.iter().filter(|o| o.correct()).count(), grp.len()),
            {
                let r: Vec<f64> = grp.iter().filter_map(|o| o.resolved()).collect();
                format!(
                    "{} ({}) / {}",
                    pct(r.len(), grp.len()),
                    secs(quantile(&r, 0.95)),
                    grp.iter().filter(|o| o.resolved_wrong()).count()
                )
            },
            of.iter().filter(|o| o.ambiguous_reported).count(),
            of.iter().filter(|o| o.wrong()).count(),
        );
    }
    let est: Vec<f64> = f
        .iter()
        .filter(|o| o.exact())
        .map(|o| (o.estimate - (1.0 - o.case.loss)).abs())
        .collect();
    let _ = writeln!(
        md,
        "\nEffectiveness estimate error of the isolated thruster, at the end of the run \
         (thrusters 1-4): median {:.3}, p95 {:.3}. For the group {{5, 6}} the loss is shared \
         between the two (exact for the wrench), so a single thruster's estimate is not \
         defined.\n",
        quantile(&est, 0.5).unwrap_or(f64::NAN),
        quantile(&est, 0.95).unwrap_or(f64::NAN)
    );
}

fn step_table(md: &mut String, f: &[Outcome]) {
    md.push_str(
        "## By the thrust lost at the fault instant (loss x |f_k(t_fault)|)\n\n| step | runs | \
         declared | isolated right | delay p95 (s) |\n|---|---|---|---|---|\n",
    );
    for (lo, hi) in [(0.0, 2.0), (2.0, 5.0), (5.0, 10.0), (10.0, f64::INFINITY)] {
        let of: Vec<&Outcome> = f.iter().filter(|o| o.step >= lo && o.step < hi).collect();
        let delays: Vec<f64> = of.iter().filter_map(|o| o.delay).collect();
        let label = if hi.is_finite() {
            format!("{lo}-{hi} N")
        } else {
            format!(">= {lo} N")
        };
        let _ = writeln!(
            md,
            "| {label} | {} | {} | {} | {} |",
            of.len(),
            pct(delays.len(), of.len()),
            pct(of.iter().filter(|o| o.correct()).count(), of.len()),
            secs(quantile(&delays, 0.95)),
        );
    }
    md.push('\n');
}

fn healthy_table(md: &mut String, h: &[Outcome], cfg: &FdiConfig) {
    let _ = writeln!(
        md,
        "## False alarms\n\nFault-free runs of {} s over the same disturbance and uncertainty \
         grid (seeds 101..), the disturbance there from the start or switched on abruptly at a \
         time drawn in [5, 40] s (a step of s (0.52, 0.52, 0.15, 0) N: no thruster's column); \
         threshold {}.\n\n| disturbance | runs | runs with a declaration | declarations (of which \
         refused by the cascade guard) | largest \
         statistic | p50 |\n|---|---|---|---|---|---|",
        campaign::HEALTHY_DURATION,
        cfg.threshold
    );
    for (label, abrupt) in [("from the start", false), ("switched on abruptly", true)] {
        let runs: Vec<&Outcome> = h
            .iter()
            .filter(|o| (o.case.disturbance_start > 0.0) == abrupt)
            .collect();
        let stats: Vec<f64> = runs.iter().map(|o| o.max_statistic_healthy).collect();
        let _ = writeln!(
            md,
            "| {label} | {} | {} | {} ({}) | {:.2} | {:.2} |",
            runs.len(),
            runs.iter().filter(|o| !o.diagnoses.is_empty()).count(),
            runs.iter().map(|o| o.diagnoses.len()).sum::<usize>(),
            runs.iter()
                .flat_map(|o| &o.diagnoses)
                .filter(|d| d.kind == control::fdi::Kind::Inconsistent)
                .count(),
            quantile(&stats, 1.0).unwrap_or(0.0),
            quantile(&stats, 0.5).unwrap_or(0.0),
        );
    }
    md.push('\n');
}

fn scenario3_table(
    md: &mut String,
    inputs: &Inputs,
    spec: &control::ControllerSpec,
    cfg: &FdiConfig,
) -> Result<()> {
    let s3 = inputs.scenario("paper_s3")?;
    md.push_str(
        "## Scenario 3 (thruster 1 loses 50 % at 10 s), 100 s, seed 1\n\n| | RMSET after 10 s | \
         RMSET | INT | declared |\n|---|---|---|---|---|\n",
    );
    let settings = [
        ("no detector (the paper's setting)", None, false),
        ("detector, report only", Some(*cfg), false),
        ("detector and reallocation", Some(*cfg), true),
    ];
    let bar = research::progress::bar(settings.len() as u64, "scenario 3");
    for (label, fdi, reallocate) in settings {
        let opts = RunOptions {
            duration: 100.0,
            seed: 1,
            record_every: 0,
            fdi,
            reallocate,
        };
        let r = run(&s3, spec, &PaperTrajectory, &opts).map_err(anyhow::Error::msg)?;
        bar.inc(1);
        let declared = r.fdi.as_ref().map_or("-".into(), |f| {
            f.diagnoses
                .iter()
                .map(|d| {
                    format!(
                        "{:?} {} at {:.2} s, e = {:.2}",
                        d.kind,
                        control::fdi::names(d.thrusters),
                        d.at,
                        d.effectiveness
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        });
        let m = &r.metrics;
        let _ = writeln!(
            md,
            "| {label} | {:.3} | {:.3} | {:.0} | {declared} |",
            m.rmset_after_10s(),
            m.rmset,
            m.int
        );
    }
    bar.finish_and_clear();
    md.push('\n');
    Ok(())
}

fn outcome_json(o: &Outcome) -> serde_json::Value {
    serde_json::json!({
        "thruster": o.case.thruster.map(|k| k + 1),
        "loss": o.case.loss,
        "fault_time": o.case.fault_time,
        "scale": o.case.scale,
        "uncertainty": o.case.uncertainty,
        "seed": o.case.seed,
        "disturbance_start": o.case.disturbance_start,
        "delay": o.delay,
        "isolated": o.isolated.map(control::fdi::names),
        "correct": o.correct(),
        "estimate": o.estimate,
        "step": o.step,
        "false_alarms": o.false_alarms,
        "max_statistic_healthy": o.max_statistic_healthy,
        "rmset": o.metrics.rmset,
        "diagnoses": o.diagnoses.iter().map(|d| serde_json::json!({
            "kind": format!("{:?}", d.kind),
            "thrusters": control::fdi::names(d.thrusters),
            "effectiveness": d.effectiveness,
            "onset": d.onset,
            "at": d.at,
            "statistic": d.statistic,
        })).collect::<Vec<_>>(),
    })
}

fn trace(
    base: &plant_sim::Scenario,
    spec: &control::ControllerSpec,
    cfg: &FdiConfig,
    t: &str,
) -> Result<()> {
    let v: Vec<f64> = t
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()
        .context("--trace THRUSTER,LOSS,SCALE,DELTA,SEED,FAULT_TIME[,DISTURBANCE_START]")?;
    anyhow::ensure!(v.len() == 6 || v.len() == 7, "--trace needs 6 or 7 numbers");
    let case = campaign::Case {
        thruster: (v[0] > 0.0).then(|| v[0] as usize - 1),
        loss: v[1],
        scale: v[2],
        uncertainty: v[3],
        seed: v[4] as u64,
        fault_time: v[5],
        disturbance_start: v.get(6).copied().unwrap_or(0.0),
    };
    let (o, tr) = campaign::run_case_traced(base, spec, cfg, &case, true, true);
    let k = case.thruster.unwrap_or(0);
    for (t, s, f) in tr
        .iter()
        .filter(|(t, ..)| (*t - case.fault_time).abs() < 1.5)
    {
        println!(
            "{t:7.3} S {:9.2} thruster {} change {:6.2} onset {:7.3} runner-up {:9.2} f_k {:7.1}",
            s.statistic,
            s.thruster + 1,
            s.change,
            s.onset,
            s.runner_up,
            f[k]
        );
    }
    println!("{:?}", o.diagnoses);
    Ok(())
}
