//! What a fused fix changed in the estimate, for the observer.

use model::Vector4;

/// How a fused fix changed the estimate now: horizontal position (m) and its rate
/// (m/s), earth frame; depth and heading entries are 0 (a fix measures neither).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correction {
    /// Position change `[n, e, 0, 0]` (m).
    pub d_pos: Vector4,
    /// Velocity change `[n_dot, e_dot, 0, 0]` (m/s).
    pub d_vel: Vector4,
}

impl Correction {
    pub(super) fn between(before: &navigation::Estimate, after: &navigation::Estimate) -> Self {
        let (d_pos, d_vel) = before.horizontal_change(after);
        Correction { d_pos, d_vel }
    }
}
