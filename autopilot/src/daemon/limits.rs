//! What the vehicle can do, and the check of a setpoint against it.
//!
//! * Depth: every depth target (setpoints in GUIDED and ALT_HOLD, mission uploads) lies
//!   within [`VehicleLimits::min_depth`, `VehicleLimits::max_depth`] (m, positive down;
//!   `[limits]` in the configuration, `DEPTH_MAX` as a parameter). Missions are checked
//!   against min(MIS_MAX_DEPTH, DEPTH_MAX).
//! * Top speeds: per axis the speed at which the damping `|lin| v + |quad| v^2` takes
//!   the whole achievable thrust of the frame (heave with the weight in water, P - B, on
//!   the side it helps), in the faster direction. The horizontal limit is the faster of
//!   surge and sway: a leg flown heading along track can reach it, a sideways one lags.
//!   A speed above it (REF_VEL_XY, REF_VEL_Z, WP_SPEED, REF_YAW_RATE, DO_CHANGE_SPEED) is
//!   refused. At the top speed no thrust is left for disturbances.

use model::{Frame, Problems, Vehicle};

use control::alloc::Allocator;

use super::config::{MissionSection, ReferenceSection};
use super::core::axis_limits;
use super::io::Setpoint;
use guidance::shaper::Target;

/// The vehicle's limits: configured depths, top speeds derived from the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleLimits {
    /// Deepest target any mode may be given (m, positive down).
    pub max_depth: f64,
    /// Shallowest target (m): 0, the surface, unless the configuration says otherwise.
    pub min_depth: f64,
    /// Fastest horizontal speed (m/s): the faster of surge and sway.
    pub top_speed_xy: f64,
    /// Fastest vertical speed (m/s).
    pub top_speed_z: f64,
    /// Fastest yaw rate (rad/s).
    pub top_yaw_rate: f64,
}

/// The speed `v >= 0` at which `lin v + quad v^2 = force` (infinite without damping).
fn terminal_speed(lin: f64, quad: f64, force: f64) -> f64 {
    let force = force.max(0.0);
    if quad > 0.0 {
        (-lin + (lin * lin + 4.0 * quad * force).sqrt()) / (2.0 * quad)
    } else if lin > 0.0 {
        force / lin
    } else {
        f64::INFINITY
    }
}

/// Top speed per axis x, y, z (m/s) and psi (rad/s), in the faster direction, for the
/// achievable body wrench `wrench` (most negative, most positive; N, N m), rounded
/// down to 1 mm/s (1 mrad/s).
pub fn top_speeds(vehicle: &Vehicle, wrench: &[(f64, f64); 4]) -> [f64; 4] {
    std::array::from_fn(|i| {
        let (lo, hi) = wrench[i];
        // P - B pushes down (positive z).
        let (minus, plus) = if i == 2 {
            let w = vehicle.weight_minus_buoyancy;
            (-lo - w, hi + w)
        } else {
            (-lo, hi)
        };
        let v = terminal_speed(vehicle.linear[i], vehicle.quadratic[i], minus.max(plus));
        if v.is_finite() {
            (v * 1000.0).floor() / 1000.0
        } else {
            v
        }
    })
}

/// Checks the configured speeds against the top speeds of `vehicle` on `frame`.
pub fn check_speeds(
    p: &mut Problems,
    vehicle: &Vehicle,
    frame: &Frame,
    r: &ReferenceSection,
    m: &MissionSection,
) {
    let top = top_speeds(vehicle, &axis_limits(&Allocator::new(frame)));
    let xy = top[0].max(top[1]);
    for (f, v, max) in [
        ("reference.max_speed_xy", r.max_speed_xy, xy),
        ("mission.speed", m.speed, xy),
        ("reference.max_speed_z", r.max_speed_z, top[2]),
        ("reference.max_yaw_rate", r.max_yaw_rate, top[3]),
    ] {
        p.check(
            v <= max,
            f,
            format!("{v} is above the vehicle's top speed {max} (frame thrust against damping)"),
        );
    }
}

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
    fn terminal_speed_solves_the_damping() {
        let v = terminal_speed(15.2, 156.4, 113.7);
        assert!((15.2 * v + 156.4 * v * v - 113.7).abs() < 1e-9);
        assert_eq!(terminal_speed(10.0, 0.0, 5.0), 0.5);
        assert_eq!(terminal_speed(0.0, 0.0, 5.0), f64::INFINITY);
        assert_eq!(terminal_speed(10.0, 1.0, -5.0), 0.0);
    }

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
