//! The research code around the control core: the in-process closed loop, the
//! reproduction of Section 5 of Sensors 2020, 20(24), 7084, and the fault-detection
//! campaign.
//!
//! * [`sim`]: the in-process closed loop, `control::ControlLoop` against
//!   `plant_sim::Plant`;
//! * [`paper`]: Section 5, tables, JSON, CSV and figures (binary `paper`);
//! * [`campaign`]: Monte Carlo runs with thruster faults (binary `faults`);
//! * [`missions`]: random missions through the daemon's core (binary `missions`);
//! * [`montecarlo`]: every scheme on randomized cases, sharded (binary `campaign`);
//! * [`pool`]: the runs spread over threads;
//! * [`sensing`]: the campaign under realistic sensing (binary `sensing`);
//! * [`progress`]: the progress bars of the long phases (stderr, a terminal only);
//! * [`tune`]: the optimiser of a scheme's factors on training cases (`campaign tune`).

pub mod campaign;
pub mod missions;
pub mod montecarlo;
pub mod paper;
pub mod pool;
pub mod progress;
pub mod sensing;
pub mod sim;
pub mod tune;

/// Errors of the research crate.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration file is unreadable or invalid.
    #[error(transparent)]
    Config(#[from] model::Error),
    /// A scenario could not be loaded.
    #[error(transparent)]
    Plant(#[from] plant_sim::Error),
    /// A controller scheme named by the reproduction is not in the controllers file.
    #[error("no controller named {0:?} in the controllers file")]
    MissingController(String),
    /// A control step was refused.
    #[error("control step refused: {0}")]
    Step(#[from] control::StepError),
    /// Writing results failed.
    #[error("{path}: {source}")]
    Io {
        /// File or directory.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A configuration variant is unreadable or invalid.
    #[error("variant {name}: {message}")]
    Variant {
        /// The variant (or the argument naming it).
        name: String,
        /// Why.
        message: String,
    },
    /// Drawing a figure failed.
    #[error("figure {path}: {message}")]
    Plot {
        /// File.
        path: String,
        /// Cause.
        message: String,
    },
}
