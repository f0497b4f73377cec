//! A thruster lost on the sensor suite: station keeping in
//! `config/scenarios/realistic_current.toml` (fix noise 0.2 m, reallocation on),
//! thruster 3 losing all its thrust at about 30 s; FADSC+FAESO and FADSC+NRESO, seeds
//! 1-6. Prints the first declarations, with the statistic they rest on
//! (docs/fault-detection.md, "dead"). Run from the repository's root:
//! `cargo run --release -p research --example dead_on_sensors`.

use std::path::Path;

use anyhow::{Context, Result};

mod common;
use research::sensing::studies::{self, Feed, Inputs, Job, Track};

fn main() -> Result<()> {
    let station = plant_sim::Scenario::load(Path::new("config/scenarios/realistic_current.toml"))?;
    let suite = station
        .sensors
        .clone()
        .context("the scenario's sensor suite")?;
    let text = std::fs::read_to_string("config/fdi.toml").context("config/fdi.toml")?;
    let inp = Inputs {
        paper: research::paper::Inputs::embedded()?,
        station,
        suite,
        fdi: toml::from_str(&text)?,
        nav: navigation::NavConfig::default(),
        nav_paper: navigation::NavConfig::default(),
        correct_observer: true,
    };
    let thruster = 2;
    let mut jobs = Vec::new();
    for name in ["FADSC+FAESO", "FADSC+NRESO"] {
        let spec = inp.paper.controller(name)?;
        for seed in 1..=6u64 {
            let mut sc = inp.station.clone();
            let at = 30.0 + seed as f64 * 0.37;
            sc.faults = vec![plant_sim::Fault::loss(thruster, 1.0, at)];
            let feed = Feed::Realistic(studies::SHIPPED_SIGMA);
            let mut setup = inp.setup(&sc, &spec, feed, seed, at + 5.0);
            setup.fdi = Some(inp.fdi);
            jobs.push(Job {
                label: name.into(),
                scenario: sc.name.clone(),
                feed,
                seed,
                setup,
                track: Track::Station,
                fault: Some((thruster, 1.0, at)),
            });
        }
    }
    let figures = studies::run_jobs(&jobs, 2, "runs");
    for (j, f) in jobs.iter().zip(figures) {
        let at = j.fault.map_or(0.0, |x| x.2) - f.plant_start;
        println!("{}, seed {}: thruster 3 lost at {at:.2} s", j.label, j.seed);
        for d in f.diagnoses.iter().take(4) {
            common::print_declaration(d);
        }
    }
    Ok(())
}
