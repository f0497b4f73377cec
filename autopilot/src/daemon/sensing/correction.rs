//! What the loop takes from the navigator beside the pose.
//!
//! * What a fusion changed in the estimate, for the observer: each fix, DVL velocity
//!   and pressure the navigator fuses moves its estimate now by a step that is a
//!   correction of the estimate's past, not motion of the vehicle.
//! * The IMU's acceleration and rates at a tick, for the fault detector's inertial
//!   residual (`control::fdi::Inertial`): the fused pose's steps are not in them.

use control::fdi::Inertial;
use model::Vector4;
use navigation::{Estimate, Verdict};

use super::Sensing;

/// How fusions changed the estimate now: position (m) and its rate (m/s), earth frame,
/// north, east and depth; the heading entries are 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correction {
    /// Position change `[n, e, z, 0]` (m).
    pub d_pos: Vector4,
    /// Velocity change `[n_dot, e_dot, z_dot, 0]` (m/s).
    pub d_vel: Vector4,
}

impl Correction {
    fn between(before: &Estimate, after: &Estimate) -> Self {
        let (d_pos, d_vel) = before.change(after);
        Correction { d_pos, d_vel }
    }
}

impl Sensing {
    /// After a sample's verdict `v` at `now`: when it was fused, its change of the
    /// estimate since `before`, added to the corrections the loop has not taken.
    pub(super) fn fused(&mut self, before: &Estimate, now: f64, v: Verdict) -> Option<Correction> {
        if !matches!(v, Verdict::Accepted | Verdict::Reacquired) {
            return None;
        }
        let c = Correction::between(before, &self.navigator.estimate(now));
        self.correction = Some(match self.correction {
            Some(p) => Correction {
                d_pos: p.d_pos + c.d_pos,
                d_vel: p.d_vel + c.d_vel,
            },
            None => c,
        });
        Some(c)
    }

    /// The corrections fused since the last call (their sum), for
    /// [`control::ControlLoop::correct`] before the next tick is flown.
    pub fn take_correction(&mut self) -> Option<Correction> {
        self.correction.take()
    }

    /// The latest tick's IMU acceleration (earth frame) and the navigator's rates, for
    /// [`control::ControlLoop::sense`] before the tick is flown.
    pub fn inertial(&self) -> Inertial {
        let e = self.navigator.estimate(self.t);
        Inertial {
            accel: e.accel,
            rates: e.eta_dot,
        }
    }
}
