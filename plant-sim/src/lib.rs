//! The simulated AUV: the model of Section 2 with the *true* parameters, thruster
//! dynamics and faults, the disturbances of Section 5, sensor noise, the battery and a
//! realistic sensor suite (IMU, magnetometer, pressure, DVL, acoustic fixes).
//!
//! The physics ([`Plant`]) and the simulator protocol ([`session::Session`]) are pure:
//! time comes in as arguments, randomness from a seeded RNG. [`server`] is the I/O edge
//! of the `plant-sim` process (sockets, wall clock, files); [`bridge`] converts MAVLink
//! messages. The in-process paper reproduction in `autopilot` drives [`Plant`] directly.

pub mod battery;
pub mod bridge;
pub mod command;
pub mod disturbance;
pub mod fault;
pub mod glitch;
pub mod measurement;
pub mod noise;
pub mod plant;
pub mod report;
pub mod scenario;
pub mod sensors;
pub mod server;
pub mod session;
pub mod stats;

pub use battery::{Battery, BatteryConfig, BatteryState};
pub use disturbance::{Disturbance, DisturbanceConfig};
pub use fault::{Fault, FaultConfig};
pub use noise::{NoiseConfig, Sensor};
pub use plant::{Plant, Truth};
pub use scenario::{Scenario, ScenarioConfig};

/// Errors of the plant crate.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration file (scenario, vehicle, frame) is unreadable or invalid.
    #[error(transparent)]
    Config(#[from] model::Error),
    /// A socket or file operation failed.
    #[error("{0}")]
    Io(String),
}
