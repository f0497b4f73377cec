//! What a mission is flown with: the configured speeds and limits ([`PathLimits`]),
//! capped by what the vehicle can hold with the thrust it has now ([`Reach`]).
//!
//! A leg's speed along its line is the largest whose horizontal and vertical
//! components stay within both: the configured speed (WP_SPEED, REF_VEL_Z, or a
//! DO_CHANGE_SPEED) and the reach in the leg's direction, climbing or descending. A
//! climb at the configured vertical speed can need more thrust than the frame has
//! upward (on T200s reverse thrust is weaker, and the weight in water is against it),
//! and a reference the vehicle cannot follow leaves the line; within the reach it does
//! not.

use guidance::leg::LegLimits;

pub use crate::items::Reach;

/// Limits and defaults of mission flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathLimits {
    /// What legs are flown with before the reach: WP_SPEED horizontally until a
    /// DO_CHANGE_SPEED, REF_VEL_Z, the accelerations, the jerk, the bandwidth.
    pub leg: LegLimits,
    /// Acceptance radius when an item gives none (m).
    pub radius: f64,
    /// A leg turning the heading more than this (rad) starts with a turn in place
    /// (pi or more: never).
    pub turn_first: f64,
    /// Yaw rate limit (rad/s): the pace of a turn in place.
    pub yaw_rate: f64,
    /// Yaw acceleration limit (rad/s^2).
    pub yaw_accel: f64,
    /// The fastest speeds the vehicle holds with the thrust it has.
    pub reach: Reach,
}

impl PathLimits {
    /// What a leg is flown with at horizontal speed `speed_xy` and vertical speed
    /// `speed_z` (m/s; `None`: the configured one), `climbing` or not: each within the
    /// reach in that direction.
    pub fn leg(&self, speed_xy: f64, speed_z: Option<f64>, climbing: bool) -> LegLimits {
        let reach_z = if climbing {
            self.reach.up
        } else {
            self.reach.down
        };
        LegLimits {
            speed_xy: speed_xy.min(self.reach.xy),
            speed_z: speed_z.unwrap_or(self.leg.speed_z).min(reach_z),
            ..self.leg
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leg_takes_the_reach_of_its_direction() {
        let l = PathLimits {
            leg: LegLimits {
                speed_xy: 0.5,
                speed_z: 0.3,
                accel_xy: 0.3,
                accel_z: 0.2,
                jerk: 0.5,
                bandwidth: 1.0,
            },
            radius: 0.3,
            turn_first: 0.5,
            yaw_rate: 0.5,
            yaw_accel: 0.5,
            reach: Reach {
                xy: 0.4,
                up: 0.17,
                down: 0.22,
            },
        };
        let up = l.leg(0.5, None, true);
        assert_eq!((up.speed_xy, up.speed_z), (0.4, 0.17));
        let down = l.leg(0.3, Some(0.1), false);
        assert_eq!((down.speed_xy, down.speed_z), (0.3, 0.1));
        assert_eq!(l.leg(0.5, None, false).speed_z, 0.22);
        let free = PathLimits {
            reach: Reach::UNLIMITED,
            ..l
        };
        assert_eq!(free.leg(0.5, None, true).speed_z, 0.3);
    }
}
