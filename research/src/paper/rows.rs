//! The rows of the paper's tables, as `paper.json` holds them and the claims read them.

use serde::Serialize;

/// One row of Section 5.1.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ObserverRow {
    /// Disturbance scale s of eq (32).
    pub scale: u32,
    /// FxLESO, FxHESO or FAESO.
    pub observer: String,
    /// Eq (33), N s^(1/2) (the square root of a time integral, as printed).
    pub rmseo: f64,
    /// `sqrt(int d~_i^2 dt)` per channel x, y, z, psi (unweighted).
    pub rmseo_per_channel: [f64; 4],
    /// Time-averaged bandwidth per channel (rad/s).
    pub mean_bandwidth: [f64; 4],
    /// Eq (40) of the same run.
    pub rmset: f64,
}

/// One row of Section 5.2.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ControllerRow {
    /// Scenario 1, 2 or 3.
    pub scenario: u8,
    /// Scheme name.
    pub controller: String,
    /// Eq (40), m s^(1/2) (the square root of a time integral, as printed).
    pub rmset: f64,
    /// Eq (39), N s.
    pub int: f64,
    /// `sqrt(RMSET^2 / T)`: the time-normalized root mean square (m).
    pub rms_tracking: f64,
    /// `sqrt(int e_i^2 dt)` per channel (unweighted).
    pub rmset_per_channel: [f64; 4],
    /// `int |tau_i| dt` per channel (unweighted).
    pub int_per_channel: [f64; 4],
    /// Eq (40) over t >= 10 s only: tracking once the initial transient is over.
    pub rmset_after_10s: f64,
    /// Largest |e_i| after t = 10 s (m, rad).
    pub max_error_after_10s: [f64; 4],
    /// Eq (39) of the external disturbance itself (N s): what exact cancellation costs.
    pub disturbance_int: f64,
    /// Control steps with a thruster at its limit.
    pub saturated_steps: u64,
    /// Time-averaged observer bandwidth per channel (rad/s).
    pub mean_bandwidth: [f64; 4],
    /// Time-averaged DSC filter bandwidth rho per channel (1/s; 0 without DSC).
    pub mean_rho: [f64; 4],
}
