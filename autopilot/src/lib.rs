//! The AUV autopilot daemon: MAVLink 2 to ground stations and to the plant, modes,
//! arming, setpoints, missions, parameters, telemetry and failsafes around the control
//! core (`control`).
//!
//! * [`daemon`]: the daemon (binary `autopilot`).

pub mod daemon;
