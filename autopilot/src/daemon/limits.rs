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

use super::config::{MissionSection, ReferenceSection};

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
}
