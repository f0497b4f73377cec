//! References for the controllers: what the vehicle should do, as position, velocity
//! and acceleration per axis (x, y, z, psi).
//!
//! * [`trajectory`]: the [`Reference`] type, the [`ReferenceSource`] interface and the
//!   paper's trajectory (eq 34);
//! * [`profile`]: a one-dimensional jerk-limited approach, the building block of the
//!   shaper and of legs;
//! * [`leg`]: a straight leg flown with a profile from rest to rest (mission legs,
//!   GUIDED position targets);
//! * [`shaper`]: setpoints (steps or streamed trajectories) become a continuous
//!   reference, as the dynamic surface controller needs `x1d`, `x1d'`, `x1d''`.
//!
//! All pure: time comes in as arguments.

pub mod leg;
pub mod profile;
pub mod shaper;
pub mod trajectory;

pub use trajectory::{PaperTrajectory, Reference, ReferenceSource};

/// Errors of the guidance crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A reference value is not finite.
    #[error("reference {field} is not finite")]
    NotFinite {
        /// The offending field.
        field: &'static str,
    },
}
