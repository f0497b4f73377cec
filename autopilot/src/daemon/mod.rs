//! The autopilot daemon: MAVLink 2 to ground stations and to the plant, modes, arming,
//! setpoints, parameters, telemetry and failsafes around the control core.
//!
//! * [`io`], [`commands`]: the daemon's own vocabulary (measurements, actuations,
//!   ground-station inputs and commands, outputs), without MAVLink;
//! * [`core`], [`step`], [`gcs`], [`setpoints`], [`missions`], [`streams`],
//!   [`integrity`], [`faults`]: the logic (`core` holds the [`Autopilot`], the others
//!   are its `impl` blocks), pure: time as arguments, outputs polled, only the
//!   vocabulary in and out;
//! * [`wire`]: every conversion between MAVLink messages and the vocabulary;
//! * [`telemetry`], [`params`], [`limits`], [`modes`], [`stats`], [`statustext`],
//!   [`config`]: the parts;
//! * [`run`], [`links`], [`plant`], [`persist`]: the I/O edge (tokio, sockets, frames,
//!   files, the loop's timing).

pub mod commands;
pub mod config;
pub mod core;
pub mod faults;
pub mod gcs;
pub mod integrity;
pub mod io;
pub mod limits;
pub mod links;
pub mod missions;
pub mod modes;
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
pub mod validation;
pub mod wire;

pub use config::{AutopilotConfig, DaemonConfig};
pub use core::Autopilot;
