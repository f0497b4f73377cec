//! What the plant's sensor emits.

use model::Vector4;

/// A noisy pose measurement, as ODOMETRY carries it. As emitted, a sensor glitch
/// ([`crate::glitch`]) may have changed `time_usec` and `eta`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Simulation time of the measurement (us), or its glitched stamp.
    pub time_usec: u64,
    /// Measured `[x, y, z, psi]` (m, rad), NED.
    pub eta: Vector4,
    /// Standard deviation of the noise on each component (m, rad).
    pub sigma: Vector4,
}
