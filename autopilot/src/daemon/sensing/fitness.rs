//! Whether the navigator is fit to fly on, and what it lacks (the arming refusal's
//! reason).

use navigation::Kind;

use super::{Flying, Sensing};

/// A magnetometer not fused for this long is not healthy (s).
pub(super) const MAG_TIMEOUT: f64 = 1.0;

impl Sensing {
    /// Whether arming may proceed as far as the sensors go: not flying on the fused
    /// estimate, or the navigator healthy (attitude, depth, position) now.
    pub fn prearm_ok(&self) -> bool {
        self.prearm_failure().is_none()
    }

    /// Why the navigator is not fit to fly, for the arming refusal (`None`: fit, or
    /// the loop does not fly on it).
    pub fn prearm_failure(&self) -> Option<&'static str> {
        if self.flying != Flying::Fused {
            return None;
        }
        self.lacking(&self.navigator.health(self.t))
    }

    /// Fit to fly on: attitude, depth and position healthy, and every sensor heard
    /// from being fused: a field within [`MAG_TIMEOUT`] if there is a magnetometer, a
    /// DVL velocity within the DVL timeout if there is a DVL. The filter's own flags
    /// alone pass too early: aligned while the vehicle accelerates (a current taking
    /// it at start), the heading is off and the magnetometer refused until its
    /// re-acquisition, seconds later (`navigation` aligns on one sample).
    pub(super) fn healthy(&self, h: &navigation::Health) -> bool {
        self.lacking(h).is_none()
    }

    /// The first thing [`Sensing::healthy`] finds missing.
    fn lacking(&self, h: &navigation::Health) -> Option<&'static str> {
        let mag = !self.seen[Kind::Mag as usize] || self.t - self.mag_fused_at <= MAG_TIMEOUT;
        let dvl = !self.seen[Kind::Dvl as usize] || h.velocity_ok;
        [
            (h.attitude_ok, "attitude not aligned"),
            (mag, "magnetometer not fused"),
            (h.depth_ok, "no depth (pressure)"),
            (h.position_ok, "no position fix"),
            (dvl, "no DVL velocity"),
        ]
        .into_iter()
        .find_map(|(ok, why)| (!ok).then_some(why))
    }
}
