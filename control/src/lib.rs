//! The control core of Sensors 2020, 20(24), 7084 and its baselines: observers, control
//! laws, the control loop, thruster allocation, fault detection and the measurement
//! gate.
//!
//! Pure code: no I/O, no clock, no heap allocation in a control step. Time steps come
//! in as arguments; outputs are returned or polled.
//!
//! * [`controller`]: one [`Controller`] type runs any of the paper's schemes
//!   (FADSC+FAESO, DSC+ESO, STSMC, ASTSMC, PD, and FADSC with FxLESO/FxHESO), chosen by
//!   a validated [`ControllerSpec`]; [`eso`], [`dsc`], [`smc`], [`pd`], [`fuzzy`] are
//!   its parts;
//! * [`alloc`]: thruster allocation over a frame's effectiveness matrix;
//! * [`fdi`]: thruster fault detection and isolation;
//! * [`control_loop`]: the [`ControlLoop`], observer, law, fault detector, probe and
//!   allocation in one step, the one loop every caller flies;
//! * [`gate`]: the measurement gate in front of the loop.
//!
//! One step of the [`Controller`], at the instant of a measurement `y`:
//! 1. the observer takes in `y` and the force applied since the previous step;
//! 2. the law computes an earth-frame acceleration command `u` (eq 24, 36-37) or, for
//!    PD, a force; `tau = M_eta(psi_hat) u` (eq 9: `u = M_eta^-1 tau`);
//! 3. the caller allocates the body wrench `J(psi_y)^T tau` to the thrusters and hands
//!    back the wrench actually achieved with [`Controller::applied`], which the
//!    observer uses as its input over the next interval.

pub mod alloc;
pub mod config;
pub mod control_loop;
pub mod controller;
pub mod dsc;
pub mod eso;
pub mod fdi;
pub mod fuzzy;
pub mod gate;
pub mod lag;
pub mod noise_level;
pub mod pd;
pub mod smc;

pub use config::{ControllerConfig, ControllerSpec, ControllersFile, LawSpec};
pub use control_loop::ControlLoop;
pub use controller::{Controller, Output, StepError};
pub use eso::{Bandwidth, Estimate, Observer};
