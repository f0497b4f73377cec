//! One case of the held-out Monte Carlo (master seed 1), traced: every scheme's RMSET,
//! RMSET after 10 s and INT, then for each scheme named the tracking error, the
//! observer's bandwidth and the wrench achieved every 0.25 s of the first 12 s, and
//! the detector's declarations (docs/controller-research.md). From the repository's
//! root: `cargo run --release -p research --example mc_case -- 6 FADSC+NRESO,ASTSMC`.

use anyhow::{Context, Result};

mod common;
use research::montecarlo::{DURATION, cases, run};

/// Keep one sample every this many 1 ms steps (0.25 s).
const EVERY: usize = 250;
/// The trace ends here (s).
const UNTIL: f64 = 12.0;

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let index: u64 = args
        .next()
        .context("usage: mc_case CASE [SCHEME,SCHEME...]")?
        .parse()
        .context("CASE: a case index")?;
    let traced = args.next().unwrap_or_default();
    let inputs = run::Inputs::embedded()?;
    let schemes = run::schemes(None)?;
    let c = cases::generate(1, index, DURATION);
    println!("{c:?}");
    for s in &schemes {
        let r = run::run_one(&inputs, &c, s, DURATION);
        println!(
            "{:14} RMSET {:.3}  after 10 s {:.3}  INT {:.0}",
            s.name, r.rmset, r.rmset_10, r.int
        );
    }
    for spec in schemes
        .iter()
        .filter(|s| traced.split(',').any(|t| t == s.name))
    {
        println!(
            "== {}: t, error x y z psi, bandwidth x y z psi, wrench X Y Z N",
            spec.name
        );
        let r = run::fly(&inputs.scenario(&c), &inputs, &c, spec, DURATION, EVERY)?;
        for s in r.samples.iter().filter(|s| s.t <= UNTIL) {
            let e = s.truth - s.reference;
            let (w, f) = (s.bandwidth, s.body);
            println!(
                "{:5.2}  {:7.3} {:7.3} {:7.3} {:7.3}  {:5.1} {:5.1} {:5.1} {:5.1}  {:6.0} {:6.0} {:6.0} {:6.0}",
                s.t, e[0], e[1], e[2], e[3], w[0], w[1], w[2], w[3], f[0], f[1], f[2], f[3]
            );
        }
        for d in r.fdi.iter().flat_map(|f| &f.diagnoses) {
            common::print_declaration(d);
        }
    }
    Ok(())
}
