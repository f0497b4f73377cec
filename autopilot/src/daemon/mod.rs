//! The autopilot daemon: MAVLink 2 to ground stations and to the plant, modes, arming,
//! setpoints, parameters, telemetry and failsafes around the control core.
//!
//! * [`core`], [`gcs`], [`setpoints`], [`missions`]: the logic, pure (time as arguments,
//!   outputs polled);
//! * [`bridge`], [`commands`], [`outbound`], [`mission_wire`]: MAVLink messages to and
//!   from the daemon's own types;
//! * [`telemetry`], [`params`], [`limits`], [`modes`], [`stats`]: the
//!   parts;
//! * [`run`], [`links`], [`plant`], [`persist`], [`stats`]: the I/O edge (tokio,
//!   sockets, files, the loop's timing).

pub mod bridge;
pub mod commands;
pub mod config;
pub mod core;
pub mod faults;
pub mod gcs;
pub mod integrity;
pub mod limits;
pub mod links;
pub mod mission_wire;
pub mod missions;
pub mod modes;
pub mod outbound;
pub mod params;
pub mod persist;
pub mod plant;
pub mod run;
pub mod setpoints;
pub mod stats;
pub mod statustext;
pub mod step;
pub mod streams;
pub mod telemetry;

pub use config::{AutopilotConfig, DaemonConfig};
pub use core::Autopilot;
