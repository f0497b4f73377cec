//! The AUV autopilot: the control core of Sensors 2020, 20(24), 7084 (FAESO + FADSC)
//! and its baselines, thruster allocation, and the in-process reproduction of the
//! paper's Section 5.
//!
//! * [`control`]: observers, laws, the [`control::Controller`] interface (pure, no I/O,
//!   no clock, no allocation per step);
//! * [`alloc`]: thruster allocation over a frame's effectiveness matrix;
//! * [`sim`]: the in-process closed loop against `plant_sim::Plant`;
//! * [`paper`]: Section 5, tables, JSON, CSV and figures;
//! * [`daemon`]: the MAVLink autopilot daemon.

pub mod alloc;
pub mod campaign;
pub mod control;
pub mod daemon;
pub mod fdi;
pub mod gate;
pub mod paper;
pub mod pool;
pub mod sim;

/// Errors of the autopilot library.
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
    /// Drawing a figure failed.
    #[error("figure {path}: {message}")]
    Plot {
        /// File.
        path: String,
        /// Cause.
        message: String,
    },
}
