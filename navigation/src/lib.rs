//! The navigation front end of the autopilot: from raw sensor samples to the pose
//! `eta = [x, y, z, psi]` (NED about the mission origin), its rates and their
//! 1-sigma, with health flags and quality figures for pre-arm checks, failsafes and
//! the FAESO.
//!
//! * Attitude and yaw rate: IMU + magnetometer, a complementary filter with gyro bias
//!   estimation ([`ahrs`]).
//! * Depth: pressure `(p - p_atm) / (rho g)` blended with the vertical accelerometer
//!   in a 3-state Kalman filter ([`depth`]).
//! * Horizontal position: DVL velocity rotated by the heading, dead-reckoned between
//!   acoustic fixes, which are fused at their time of validity by replaying a
//!   fixed-capacity history ([`horizontal`], [`kalman`]).
//! * Gates on every input, re-acquisition after a consistent streak of refusals
//!   ([`gate`]), counters per input kind and reason ([`quality`]).
//!
//! Pure, as quinn-proto is: no sockets, no clock (every time comes in with a sample
//! or a query), no MAVLink types (its own [`sample`]s, SI units), no heap allocation
//! after [`Navigator::new`]. Inputs: `Navigator::handle_*(sample, now)`; outputs:
//! [`Navigator::estimate`], [`Navigator::quality`], [`Navigator::poll_event`].
//! The equations, the delayed-fix method and the defaults: `docs/navigation.md`.

pub mod ahrs;
pub mod config;
pub mod depth;
pub mod gate;
pub mod horizontal;
pub mod kalman;
pub mod navigator;
pub mod quality;
pub mod sample;

pub use config::{
    AhrsConfig, DepthConfig, Environment, Error, FixTiming, HealthConfig, HorizontalConfig, Limits,
    NavConfig,
};
pub use navigator::{Correction, Estimate, MAX_TIME, Navigator};
pub use quality::{
    Counters, Event, Health, Innovations, Kind, KindCounters, Quality, Reason, Verdict,
};
pub use sample::{Dvl, Fix, Imu, Pressure};
