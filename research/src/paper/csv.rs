//! One CSV time series per run.

use std::io::Write;
use std::path::Path;

use crate::Error;
use crate::sim::Sample;

const CH: [&str; 4] = ["x", "y", "z", "psi"];

/// Column names, in order.
pub fn header() -> String {
    let mut cols = vec!["t".to_string()];
    for prefix in [
        "ref",
        "true",
        "true_vel",
        "est",
        "est_vel",
        "d",
        "d_hat",
        "tau_d",
        "bandwidth",
        "innovation",
        "rho",
        "tau",
    ] {
        cols.extend(CH.iter().map(|c| format!("{prefix}_{c}")));
    }
    cols.extend(["X", "Y", "Z", "N"].map(String::from));
    cols.extend((1..=6).map(|k| format!("thrust_cmd_{k}")));
    cols.extend((1..=6).map(|k| format!("thrust_{k}")));
    cols.join(",")
}

/// Writes `samples` to `path`. Units: s, m, rad, m/s, rad/s, N, N m, rad/s (bandwidth),
/// 1/s (rho); `d`, `d_hat` and `tau_d` are earth-frame forces, `X..N` the body wrench.
pub fn write(path: &Path, samples: &[Sample]) -> Result<(), Error> {
    let io = |source| Error::Io {
        path: path.display().to_string(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "{}", header()).map_err(io)?;
    for s in samples {
        write!(w, "{}", s.t).map_err(io)?;
        for v in [
            &s.reference,
            &s.truth,
            &s.truth_vel,
            &s.estimate,
            &s.estimate_vel,
            &s.disturbance,
            &s.disturbance_hat,
            &s.external,
            &s.bandwidth,
            &s.innovation,
            &s.rho,
            &s.force,
            &s.body,
        ] {
            for x in v.iter() {
                write!(w, ",{x}").map_err(io)?;
            }
        }
        for x in s.thrust_cmd.iter().chain(s.thrust.iter()) {
            write!(w, ",{x}").map_err(io)?;
        }
        writeln!(w).map_err(io)?;
    }
    w.flush().map_err(io)
}
