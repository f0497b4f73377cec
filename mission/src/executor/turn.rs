//! The turn in place before a leg whose heading changes more than
//! [`PathLimits::turn_first`](super::PathLimits::turn_first).

use super::{Executor, Phase, Then};

/// Time (s) given a turn in place beyond what the yaw limits need, for the heading to
/// settle (the reference filter's lag and the vehicle's).
pub const TURN_SETTLE: f64 = 1.0;

/// How long (s) a turn of `angle` (rad) takes at rate `rate` (rad/s) and acceleration
/// `accel` (rad/s^2): a trapezoidal profile, or a triangular one when the rate is
/// never reached.
pub fn turn_time(angle: f64, rate: f64, accel: f64) -> f64 {
    let a = angle.abs();
    if a * accel >= rate * rate {
        a / rate + rate / accel
    } else {
        2.0 * (a / accel).sqrt()
    }
}

impl Executor {
    /// The leg from `from` to `to` with the heading turned from `before` (rad) to the
    /// executor's: first a turn in place when it is larger than `turn_first`.
    pub(super) fn turn_then_travel(
        &mut self,
        t: f64,
        before: Option<f64>,
        from: [f64; 3],
        to: [f64; 3],
        then: Then,
    ) {
        self.travel(from, to, then);
        let (Some(before), Some(after)) = (before, self.yaw) else {
            return;
        };
        let turn = wrap(after - before).abs();
        let l = &self.limits;
        if turn > l.turn_first && turn > 0.0 {
            let Phase::Travel(leg, then) = self.phase else {
                return;
            };
            let until = t + turn_time(turn, l.yaw_rate, l.yaw_accel) + TURN_SETTLE;
            self.phase = Phase::Turn {
                pos: from,
                until,
                leg,
                then,
            };
        }
    }

    /// The heading the vehicle holds now (rad), from which the next leg's turn is
    /// measured; a heading set by CONDITION_YAW is kept.
    pub fn set_heading(&mut self, yaw: f64) {
        if !self.yaw_locked && yaw.is_finite() {
            self.yaw = Some(yaw);
        }
    }
}

/// `a` wrapped to (-pi, pi] (rad).
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}
