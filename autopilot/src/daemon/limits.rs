//! What the vehicle can do: depth limits, top speeds and wrench limits.
//!
//! * Depth: every depth target (setpoints in GUIDED and ALT_HOLD, checked by
//!   `setpoint_check.rs`; mission uploads) lies within [`VehicleLimits::min_depth`,
//!   `VehicleLimits::max_depth`] (m, positive down; `[limits]` in the configuration,
//!   `DEPTH_MAX` as a parameter). Missions are checked against min(MIS_MAX_DEPTH,
//!   DEPTH_MAX).
//! * Top speeds: per axis the speed at which the damping `|lin| v + |quad| v^2` takes
//!   the whole achievable thrust of the frame (heave with the weight in water, P - B, on
//!   the side it helps), in the faster direction. The horizontal limit is the faster of
//!   surge and sway: a leg flown heading along track can reach it, a sideways one lags.
//!   A speed above it (REF_VEL_XY, REF_VEL_Z, WP_SPEED, REF_YAW_RATE, DO_CHANGE_SPEED) is
//!   refused. At the top speed no thrust is left for disturbances.
//! * Wrench limits ([`axis_limits`]): the body wrench the allocation achieves per axis,
//!   one axis at a time; the sticks scale to them and the top speeds follow from them.

use model::{Frame, Problems, Vector4, Vehicle};

use control::alloc::Allocator;
use mission::executor::Reach;

use super::config::{MissionSection, PilotSection, ReferenceSection};

/// Achievable body wrench per axis x, y, z, psi (most negative, most positive; N, N m),
/// one axis at a time, with the effectiveness `allocator` assumes.
pub fn axis_limits(allocator: &Allocator) -> [(f64, f64); 4] {
    std::array::from_fn(|i| {
        let mut w = Vector4::zeros();
        w[i] = 1e9;
        let hi = allocator.allocate(&w).achieved[i];
        w[i] = -1e9;
        (allocator.allocate(&w).achieved[i], hi)
    })
}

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

/// Share of an axis's achievable thrust the reach keeps out of the steady motion and
/// the acceleration, for the feedback: disturbances and model error.
pub const RESERVE: f64 = 0.2;

/// How fast legs can be flown (m/s) by `vehicle` with the achievable body wrench
/// `wrench` (most negative, most positive; N, N m; the fault detector's effectiveness
/// included) at the acceleration limits `accel_xy`, `accel_z` (m/s^2): per direction
/// the speed at which the damping takes `(1 - RESERVE)` of the thrust that way, less
/// what the acceleration needs (`m a`, added mass included). Horizontally it is surge
/// forward (legs are flown heading along the track); vertically climbing and
/// descending apart, with the weight in water (P - B) for or against. Zero when even
/// the acceleration takes more than that thrust.
pub fn reach(vehicle: &Vehicle, wrench: &[(f64, f64); 4], accel_xy: f64, accel_z: f64) -> Reach {
    let w = vehicle.weight_minus_buoyancy;
    let speed = |i: usize, thrust: f64, accel: f64| {
        let force = (1.0 - RESERVE) * thrust - vehicle.inertia[i] * accel;
        terminal_speed(vehicle.linear[i], vehicle.quadratic[i], force)
    };
    Reach {
        xy: speed(0, wrench[0].1, accel_xy),
        // Up is negative z: the most negative heave force, less the weight.
        up: speed(2, -wrench[2].0 - w, accel_z),
        down: speed(2, wrench[2].1 + w, accel_z),
    }
}

/// Checks the configured speeds (the reference's, the mission's, the pilot's) against the
/// top speeds of `vehicle` on `frame`.
pub fn check_speeds(
    p: &mut Problems,
    vehicle: &Vehicle,
    frame: &Frame,
    r: &ReferenceSection,
    m: &MissionSection,
    pilot: &PilotSection,
) {
    let top = top_speeds(vehicle, &axis_limits(&Allocator::new(frame)));
    let xy = top[0].max(top[1]);
    let cm = PilotSection::METRE_PER_CM;
    let yaw = PilotSection::YAW_RATE_PER_P;
    for (f, v, max) in [
        ("reference.max_speed_xy", r.max_speed_xy, xy),
        ("mission.speed", m.speed, xy),
        ("reference.max_speed_z", r.max_speed_z, top[2]),
        ("reference.max_yaw_rate", r.max_yaw_rate, top[3]),
        ("pilot.speed_up_cms", pilot.speed_up_cms * cm, top[2]),
        ("pilot.speed_dn_cms", pilot.speed_dn_cms * cm, top[2]),
        ("pilot.speed_cms", pilot.speed_cms * cm, xy),
        ("pilot.acro_yaw_p", pilot.acro_yaw_p * yaw, top[3]),
    ] {
        p.check(
            v <= max,
            f,
            format!("{v} is above the vehicle's top speed {max} (frame thrust against damping)"),
        );
    }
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
    fn the_reach_leaves_the_reserve_and_the_acceleration() {
        let vehicle = Vehicle {
            inertia: Vector4::new(58.0, 60.0, 94.0, 11.6),
            linear: Vector4::new(15.2, 0.0, 128.1, 0.0),
            quadratic: Vector4::new(156.4, 858.1, 737.5, 88.4),
            weight_minus_buoyancy: 2.87,
        };
        let wrench = [
            (-90.0, 114.0),
            (-114.0, 114.0),
            (-80.4, 103.0),
            (-20.0, 20.0),
        ];
        let r = reach(&vehicle, &wrench, 0.3, 0.2);
        let drag = |i: usize, v: f64| vehicle.linear[i] * v + vehicle.quadratic[i] * v * v;
        assert!((drag(0, r.xy) - (0.8 * 114.0 - 58.0 * 0.3)).abs() < 1e-9);
        assert!((drag(2, r.up) - (0.8 * (80.4 - 2.87) - 94.0 * 0.2)).abs() < 1e-9);
        assert!((drag(2, r.down) - (0.8 * (103.0 + 2.87) - 94.0 * 0.2)).abs() < 1e-9);
        assert!(r.up < r.down, "{r:?}: the weight is against a climb");
        // Half the upward thrust lost: a slower climb; none left: no climb.
        let weak = [wrench[0], wrench[1], (-40.2, 103.0), wrench[3]];
        assert!(reach(&vehicle, &weak, 0.3, 0.2).up < r.up);
        let dead = [wrench[0], wrench[1], (0.0, 103.0), wrench[3]];
        assert_eq!(reach(&vehicle, &dead, 0.3, 0.2).up, 0.0);
    }
}
