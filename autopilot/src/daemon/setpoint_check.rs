//! The check of a SET_POSITION_TARGET_LOCAL_NED against the vehicle's limits, before
//! anything is applied: every field the mask enables is finite and within its bound
//! (MIS_MAX_DIST horizontally, the depth range, the reference's speed, acceleration and
//! yaw-rate limits), and each translational target stays within the position bounds
//! over the time its feed-forward runs (SP_TIMEOUT in GUIDED; in ALT_HOLD, which has no
//! setpoint timeout, a depth target that would keep moving is refused).

use super::io::Setpoint;
use guidance::shaper::Target;

/// What a setpoint is checked against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointBounds {
    /// Depth range (m).
    pub depth: (f64, f64),
    /// Largest |x| and |y| (m): MIS_MAX_DIST.
    pub max_distance: f64,
    /// Speed limits x, y, z (m/s): REF_VEL_XY, REF_VEL_Z.
    pub speed: [f64; 3],
    /// Acceleration limits x, y, z (m/s^2): REF_ACC_XY, REF_ACC_Z.
    pub accel: [f64; 3],
    /// Yaw rate limit (rad/s): REF_YAW_RATE.
    pub yaw_rate: f64,
    /// How long a target's feed-forward can run before the target is replaced (s):
    /// SP_TIMEOUT in GUIDED, `None` when no timeout ends it (ALT_HOLD).
    pub horizon: Option<f64>,
}

/// Largest |yaw| a setpoint may give (rad): both -pi..pi and 0..2 pi conventions pass.
pub const MAX_YAW: f64 = 2.0 * std::f64::consts::PI;

/// The extreme positions of `target` over [t0, t0 + horizon].
fn reach(target: &Target, horizon: f64) -> (f64, f64) {
    let (p, v, a) = (target.pos, target.vel, target.acc);
    let at = |d: f64| p + v * d + 0.5 * a * d * d;
    let mut ends = [at(0.0), at(horizon), at(0.0)];
    if a != 0.0 {
        let d = -v / a;
        if d > 0.0 && d < horizon {
            ends[2] = at(d);
        }
    }
    (
        ends.iter().copied().fold(f64::INFINITY, f64::min),
        ends.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
}

/// Checks every field the setpoint's mask enables, whatever the mode flies of it,
/// before anything is applied: finite, within the bounds, and, for the translational
/// `targets` it would set (x, y, z), within the position bounds over the time its
/// feed-forward runs.
pub fn check_setpoint(
    sp: &Setpoint,
    b: &SetpointBounds,
    targets: &[Option<Target>; 3],
) -> Result<(), String> {
    const AXIS: [&str; 3] = ["x", "y", "z"];
    let u = &sp.used;
    if sp.has_non_finite() {
        return Err("a field its mask enables is NaN or infinite".into());
    }
    for (i, axis) in AXIS.iter().enumerate().take(2) {
        if u.pos[i] && sp.pos[i].abs() > b.max_distance {
            return Err(format!(
                "{axis} = {} m is beyond MIS_MAX_DIST {} m",
                sp.pos[i], b.max_distance
            ));
        }
    }
    let (shallow, deep) = b.depth;
    if u.pos[2] && !(shallow..=deep).contains(&sp.pos[2]) {
        return Err(format!(
            "depth {} m is outside {shallow}..{deep} m (DEPTH_MAX)",
            sp.pos[2]
        ));
    }
    for (i, axis) in AXIS.iter().enumerate() {
        if u.vel[i] && sp.vel[i].abs() > b.speed[i] {
            return Err(format!(
                "v{axis} = {} m/s is above the speed limit {} m/s",
                sp.vel[i], b.speed[i]
            ));
        }
        if u.acc[i] && sp.acc[i].abs() > b.accel[i] {
            return Err(format!(
                "a{axis} = {} m/s^2 is above the acceleration limit {} m/s^2",
                sp.acc[i], b.accel[i]
            ));
        }
    }
    if u.yaw && sp.yaw.abs() > MAX_YAW {
        return Err(format!("yaw {} rad is not within -2 pi..2 pi", sp.yaw));
    }
    if u.yaw_rate && sp.yaw_rate.abs() > b.yaw_rate {
        return Err(format!(
            "yaw rate {} rad/s is above REF_YAW_RATE {} rad/s",
            sp.yaw_rate, b.yaw_rate
        ));
    }
    for (i, t) in targets.iter().enumerate() {
        let Some(t) = t else { continue };
        let (lo, hi) = match b.horizon {
            Some(h) => reach(t, h),
            None if t.vel != 0.0 || t.acc != 0.0 => {
                return Err(format!(
                    "a {} velocity or acceleration would run without end (no setpoint timeout in this mode)",
                    AXIS[i]
                ));
            }
            None => (t.pos, t.pos),
        };
        let (min, max) = if i == 2 {
            b.depth
        } else {
            (-b.max_distance, b.max_distance)
        };
        if lo < min || hi > max {
            return Err(format!(
                "the {} target would reach {} m within {} s, outside {min}..{max} m",
                AXIS[i],
                if lo < min { lo } else { hi },
                b.horizon.unwrap_or(0.0)
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_covers_the_vertex() {
        let t = Target {
            pos: 1.0,
            vel: 1.0,
            acc: -1.0,
            t0: 0.0,
        };
        let (lo, hi) = reach(&t, 4.0);
        assert_eq!(hi, 1.5);
        assert_eq!(lo, 1.0 + 4.0 - 8.0);
    }
}
