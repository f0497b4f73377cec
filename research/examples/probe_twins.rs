//! With the null-space probe on, is a dead vertical thruster told from its twin?
//! Station keeping in `config/scenarios/fault_dive.toml` (its own fault removed), an
//! 8 N probe, thruster 6 lost at 15 s; FADSC+FAESO and FADSC+NRESO, seeds 1-3. Prints
//! every declaration and the effectiveness believed at the end
//! (docs/fault-detection.md, "Active probing"). Run from the repository's root:
//! `cargo run --release -p research --example probe_twins`.

use std::path::Path;

use anyhow::{Context, Result};

mod common;
use research::campaign::run_station_with;

fn main() -> Result<()> {
    let mut scenario = plant_sim::Scenario::load(Path::new("config/scenarios/fault_dive.toml"))?;
    scenario.faults.clear();
    let text = std::fs::read_to_string("config/fdi.toml").context("config/fdi.toml")?;
    let mut fdi: control::fdi::FdiConfig = toml::from_str(&text)?;
    fdi.probe_amplitude = 8.0;
    let schemes = research::montecarlo::run::schemes(None)?;
    for name in ["FADSC+FAESO", "FADSC+NRESO"] {
        let spec = schemes.iter().find(|s| s.name == name).context("scheme")?;
        for seed in 1..=3 {
            let o = run_station_with(&scenario, spec, &fdi, seed, &[(5, 1.0, 15.0)], 25.0);
            println!(
                "{name}, seed {seed}: effectiveness at the end {:.2?}",
                o.effectiveness.as_slice()
            );
            for d in &o.diagnoses {
                common::print_declaration(d);
            }
        }
    }
    Ok(())
}
