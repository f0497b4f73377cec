//! The sticks where the mode holds the axis, as ArduSub pilots fly them: a deflected
//! stick moves that axis's target at a bounded rate, and once the stick is centred (or
//! stale) the hold resumes where the reference comes to rest.
//!
//! Which axes: STABILIZE's heading, ALT_HOLD's depth and heading, every axis of POSHOLD
//! (`FlightMode::piloted`). The axes a mode does not hold stay a direct body wrench
//! (`Guidance::manual_wrench`), as in ArduSub's STABILIZE and ALT_HOLD.
//!
//! * A stick's deflection past its dead zone, rescaled so that full stick is the full
//!   rate (ArduSub's `get_pilot_desired_climb_rate` and `get_pilot_horizontal_norm`), is
//!   a commanded rate: depth PILOT_SPEED_DN down (PILOT_SPEED_UP's when 0) and
//!   PILOT_SPEED_UP up; heading 45 deg/s times ACRO_YAW_P (ArduSub: the 4500 cdeg yaw
//!   stick times ACRO_YAW_P, in cdeg/s); horizontally PILOT_SPEED in the body frame
//!   (surge, sway, the two together at most PILOT_SPEED), turned to north and east by
//!   the measured heading (ArduSub's `body_to_earth2D` in POSHOLD). Dead zones: THR_DZ
//!   for the throttle (microseconds of ArduSub's 0..1000 throttle, which MANUAL_CONTROL's
//!   z is) and, scaled to a 1100-1900 us channel, for surge and sway (ArduSub reuses
//!   THR_DZ there); the yaw stick's is ArduSub's default RC4_DZ, 40 us ([`YAW_DEADZONE`]).
//! * The axis's target (position, velocity, acceleration) follows that rate through a
//!   jerk-limited ramp (acceleration PILOT_ACCEL_Z, vertical and horizontal as ArduSub's
//!   POSHOLD takes it, jerk REF_JERK; heading REF_YAW_ACC and twice that, the shaper's
//!   yaw limits), never faster than the rate, and is given to the shaper each control
//!   period as a moving target (`Shaper::set_target` with its velocity and
//!   acceleration), as the mission's legs are. The ramp starts from the reference
//!   itself, so the reference does not jump, and the shaper runs that axis at a high
//!   bandwidth meanwhile (`targets::PILOT_BANDWIDTH`), so the reference is the ramp
//!   (its jerk briefly up to 1.4 times the ramp's where that switches).
//! * Released, the ramp brings the rate to zero within the same limits (a symmetric
//!   profile: a stick held for `T` s moves the target by the rate times `T` once the
//!   ramp fits in `T`), then the target is a hold where it stopped, and the axis is the
//!   mode's again (an ALT_HOLD setpoint moves it; while a stick is deflected the stick
//!   has the axis).
//! * Depth: the motion brakes in time to stop at `limits.max_depth` (DEPTH_MAX) or
//!   `limits.min_depth` (the surface), the target never goes past them, and the step
//!   reports the limit once per push against it (the caller says it by STATUSTEXT).
//!
//! Pure: time, sticks and heading come as arguments; no allocation.

use guidance::Reference;
use guidance::shaper::Target;

use crate::daemon::config::{PilotSection, ReferenceSection};
use crate::daemon::limits::VehicleLimits;

/// The yaw stick's dead zone (share of half travel): ArduSub's default RC4_DZ, 40 us of
/// the 400 us half travel of its 1100-1900 us yaw channel (THR_DZ does not cover yaw).
pub const YAW_DEADZONE: f64 = 0.1;

/// The longest ramp sub-step (s): a longer control period (a measurement gap) is taken
/// in pieces.
const MAX_STEP: f64 = 0.01;

/// Gain (1/s) of the ramp near its commanded rate, where the square-root approach
/// turns linear (ArduPilot's `sqrt_controller`): the linear band is `jerk / K^2`
/// wide, 0.6 mm/s at a jerk of 0.5 m/s^3, so the stop is within a millimetre of the
/// time-optimal one.
const K: f64 = 30.0;

/// A ramp at rest: speed and acceleration below this (m/s, m/s^2 or rad/s, rad/s^2).
const REST: f64 = 1e-6;

/// The pilot's limits in SI, from the parameters (converted here, once per step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PilotLimits {
    /// Ascent rate at full throttle up (m/s): PILOT_SPEED_UP.
    pub up: f64,
    /// Descent rate at full throttle down (m/s): PILOT_SPEED_DN, PILOT_SPEED_UP's when 0.
    pub down: f64,
    /// Horizontal speed at full stick (m/s): PILOT_SPEED.
    pub horizontal: f64,
    /// Yaw rate at full stick (rad/s): 45 deg/s times ACRO_YAW_P.
    pub yaw_rate: f64,
    /// Acceleration of x, y, z (m/s^2): PILOT_ACCEL_Z.
    pub accel: f64,
    /// Jerk of x, y, z (m/s^3): REF_JERK.
    pub jerk: f64,
    /// Yaw acceleration (rad/s^2): REF_YAW_ACC.
    pub yaw_accel: f64,
    /// Yaw jerk (rad/s^3): twice REF_YAW_ACC, as the shaper's.
    pub yaw_jerk: f64,
    /// Dead zones (share of half travel) of the throttle, the surge and sway sticks, the
    /// yaw stick.
    pub deadzone: [f64; 3],
    /// Shallowest and deepest target (m, positive down): `limits.min_depth`, DEPTH_MAX.
    pub depth: (f64, f64),
}

impl PilotLimits {
    /// From the `[pilot]` settings (ArduSub's units), the reference limits and the
    /// vehicle's; each rate at most the vehicle's top speed on its axis (PARAM_SET
    /// refuses more; this holds a file's value there too).
    pub fn new(p: &PilotSection, r: &ReferenceSection, l: &VehicleLimits) -> Self {
        let cm = PilotSection::METRE_PER_CM;
        let up = (p.speed_up_cms * cm).min(l.top_speed_z);
        let down = if p.speed_dn_cms == 0.0 {
            up
        } else {
            (p.speed_dn_cms * cm).min(l.top_speed_z)
        };
        PilotLimits {
            up,
            down,
            horizontal: (p.speed_cms * cm).min(l.top_speed_xy),
            yaw_rate: (p.acro_yaw_p * PilotSection::YAW_RATE_PER_P).min(l.top_yaw_rate),
            accel: p.accel_z_cmss * cm,
            jerk: r.max_jerk,
            yaw_accel: r.max_yaw_accel,
            yaw_jerk: 2.0 * r.max_yaw_accel,
            // THR_DZ in ArduSub's throttle units (0..1000, 500 at the centre), and over
            // the 800 us of a 1100-1900 us channel for surge and sway (gain-free: its
            // joystick gain scales the stick and the dead zone alike).
            deadzone: [p.deadzone_us / 500.0, p.deadzone_us / 400.0, YAW_DEADZONE],
            depth: (l.min_depth, l.max_depth),
        }
    }

    /// Acceleration and jerk limits of axis `i` (x, y, z, psi).
    fn shape(&self, i: usize) -> (f64, f64) {
        if i == 3 {
            (self.yaw_accel, self.yaw_jerk)
        } else {
            (self.accel, self.jerk)
        }
    }
}

/// The depth limit a stick was stopped at (m, positive down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DepthLimit {
    /// DEPTH_MAX.
    Deepest(f64),
    /// `limits.min_depth` (0: the surface).
    Shallowest(f64),
}

impl std::fmt::Display for DepthLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DepthLimit::Deepest(z) => write!(f, "Depth limit: stick stopped at DEPTH_MAX {z:.2} m"),
            DepthLimit::Shallowest(z) => {
                write!(
                    f,
                    "Depth limit: stick stopped at the shallowest depth {z:.2} m"
                )
            }
        }
    }
}

/// The deflection `d` (-1..1) past a dead zone `dz` (share of half travel, 0..1),
/// rescaled so that full stick is 1.
pub fn past_deadzone(d: f64, dz: f64) -> f64 {
    let m = d.abs();
    if m <= dz || dz >= 1.0 {
        0.0
    } else {
        d.signum() * ((m - dz) / (1.0 - dz)).min(1.0)
    }
}

/// The commanded rate of each axis (north, east, down m/s; yaw rad/s) of the sticks
/// `s` (surge, sway, heave down, yaw in -1..1) at heading `heading` (rad).
pub fn rates(s: [f64; 4], heading: f64, l: &PilotLimits) -> [f64; 4] {
    let (mut fx, mut fy) = (
        past_deadzone(s[0], l.deadzone[1]),
        past_deadzone(s[1], l.deadzone[1]),
    );
    let n = fx.hypot(fy);
    if n > 1.0 {
        fx /= n;
        fy /= n;
    }
    let (bx, by) = (fx * l.horizontal, fy * l.horizontal);
    let (sn, cs) = heading.sin_cos();
    let z = past_deadzone(s[2], l.deadzone[0]);
    [
        cs * bx - sn * by,
        sn * bx + cs * by,
        z * if z > 0.0 { l.down } else { l.up },
        past_deadzone(s[3], l.deadzone[2]) * l.yaw_rate,
    ]
}

/// ArduPilot's `sqrt_controller` for a rate error `e`: the acceleration from which a
/// jerk `jerk` brings the acceleration to zero just as the error is gone (linear within
/// `jerk / K^2`), never more than removes the error within `h` (s).
fn sqrt_controller(e: f64, jerk: f64, h: f64) -> f64 {
    let linear = jerk / (K * K);
    let a = if e.abs() > linear {
        e.signum() * (2.0 * jerk * (e.abs() - 0.5 * linear)).sqrt()
    } else {
        K * e
    };
    a.clamp(-e.abs() / h, e.abs() / h)
}

/// How far (m or rad, >= 0, along the motion) a ramp moving at `v` with acceleration
/// `a` goes before it stops within `accel` and `jerk`: the acceleration brought to zero
/// first (the speed still grows), then the time-optimal stop, whose mean speed is half
/// its initial one. An acceleration against the motion is counted as none (longer).
pub fn stopping_distance(v: f64, a: f64, accel: f64, jerk: f64) -> f64 {
    let dir = if v != 0.0 { v.signum() } else { a.signum() };
    let (u, b) = (v * dir, (a * dir).max(0.0));
    let t1 = b / jerk;
    let u1 = u + b * b / (2.0 * jerk);
    let d1 = u * t1 + 0.5 * b * t1 * t1 - jerk * t1.powi(3) / 6.0;
    let t2 = if u1 <= accel * accel / jerk {
        2.0 * (u1 / jerk).sqrt()
    } else {
        accel / jerk + u1 / accel
    };
    d1 + 0.5 * u1 * t2
}

/// One axis's stick-driven target.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Axis {
    /// The stick has the axis.
    active: bool,
    /// Position (m, rad), velocity, acceleration.
    p: f64,
    v: f64,
    a: f64,
}

impl Axis {
    /// Advances by `dt` (s) toward the rate `rate` within `accel` and `jerk`, never past
    /// it (trapezoidal integration, sub-steps of at most [`MAX_STEP`]).
    fn ramp(&mut self, rate: f64, accel: f64, jerk: f64, dt: f64) {
        if dt <= 0.0 {
            return;
        }
        let n = (dt / MAX_STEP).ceil().max(1.0);
        let h = dt / n;
        for _ in 0..n as usize {
            // The error one sub-step on at today's acceleration: the jerk limit lets the
            // acceleration follow one sub-step late, which would otherwise overshoot.
            let e = rate - (self.v + self.a * h);
            let want = sqrt_controller(e, jerk, h).clamp(-accel, accel);
            let a = self.a + (want - self.a).clamp(-jerk * h, jerk * h);
            let v = self.v + 0.5 * (self.a + a) * h;
            self.p += 0.5 * (self.v + v) * h;
            (self.v, self.a) = (v, a);
        }
    }

    fn at_rest(&self) -> bool {
        self.v.abs() < REST && self.a.abs() < REST
    }

    /// The shaper's target from `t` (s): the ramp's motion, or a hold once at rest.
    fn target(&self, t: f64) -> Target {
        if self.at_rest() {
            Target::hold(self.p, t)
        } else {
            Target {
                pos: self.p,
                vel: self.v,
                acc: self.a,
                t0: t,
            }
        }
    }
}

/// The sticks' targets: one ramp per axis x, y, z, psi, and the depth limit pushed
/// against.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pilot {
    axes: [Axis; 4],
    /// Vehicle time (s) of the previous step.
    t: Option<f64>,
    /// The depth limit the throttle is held at while it pushes toward it.
    held_at: Option<DepthLimit>,
}

impl Pilot {
    /// No axis the stick's: a mode entered, disarmed, or no reference.
    pub fn reset(&mut self) {
        *self = Pilot::default();
    }

    /// The axes (x, y, z, psi) the sticks have now.
    pub fn active(&self) -> [bool; 4] {
        self.axes.map(|a| a.active)
    }

    /// One control period at `t` (s): the sticks `sticks` (surge, sway, heave down,
    /// yaw, -1..1; zero when stale) move the targets of the `piloted` axes, the
    /// horizontal ones turned by `heading` (rad), starting from the reference `r` (at
    /// `t`). Returns the target of each axis the stick has (`None`: the mode's), and a
    /// depth limit the throttle has just been stopped at.
    pub fn step(
        &mut self,
        t: f64,
        piloted: [bool; 4],
        sticks: [f64; 4],
        heading: f64,
        r: &Reference,
        l: &PilotLimits,
    ) -> ([Option<Target>; 4], Option<DepthLimit>) {
        let dt = self.t.map_or(0.0, |t0| (t - t0).max(0.0));
        self.t = Some(t);
        let mut rate = rates(sticks, heading, l);
        let reached = if piloted[2] {
            self.hold_depth(&mut rate[2], dt, r, l)
        } else {
            None
        };
        let mut out = [None; 4];
        for (i, target) in out.iter_mut().enumerate() {
            let axis = &mut self.axes[i];
            if !piloted[i] {
                axis.active = false;
                continue;
            }
            if axis.active {
                let before = axis.p;
                let (accel, jerk) = l.shape(i);
                axis.ramp(rate[i], accel, jerk, dt);
                if i == 2 {
                    clamp_depth(axis, before, l.depth);
                }
            } else if rate[i] != 0.0 {
                *axis = Axis {
                    active: true,
                    p: r.pos[i],
                    v: r.vel[i],
                    a: r.acc[i],
                };
            } else {
                continue;
            }
            *target = Some(axis.target(t));
            if rate[i] == 0.0 && axis.at_rest() {
                axis.active = false;
            }
        }
        (out, reached)
    }

    /// The depth limits on the commanded rate `rate` (m/s, down): a throttle toward a
    /// limit the target would pass before it could stop is zero from then on, as long
    /// as it pushes that way. Returns the limit when it has just been met.
    fn hold_depth(
        &mut self,
        rate: &mut f64,
        dt: f64,
        r: &Reference,
        l: &PilotLimits,
    ) -> Option<DepthLimit> {
        let (shallowest, deepest) = l.depth;
        let held = match self.held_at {
            Some(DepthLimit::Deepest(_)) => *rate > 0.0,
            Some(DepthLimit::Shallowest(_)) => *rate < 0.0,
            None => false,
        };
        if held {
            *rate = 0.0;
            return None;
        }
        self.held_at = None;
        let z = &self.axes[2];
        let (p, v, a) = if z.active {
            (z.p, z.v, z.a)
        } else {
            (r.pos[2], r.vel[2], r.acc[2])
        };
        // Where it stops if it brakes now (one period late, to be safe); not moving
        // toward the limit: where it is.
        let reach = |dir: f64| {
            if v * dir > 0.0 {
                p + dir * (stopping_distance(v, a, l.accel, l.jerk) + v.abs() * dt)
            } else {
                p
            }
        };
        let limit = if *rate > 0.0 && reach(1.0) >= deepest {
            DepthLimit::Deepest(deepest)
        } else if *rate < 0.0 && reach(-1.0) <= shallowest {
            DepthLimit::Shallowest(shallowest)
        } else {
            return None;
        };
        *rate = 0.0;
        self.held_at = Some(limit);
        Some(limit)
    }
}

/// A depth target that crossed a limit in this step (from `before`, m) stops on it.
fn clamp_depth(z: &mut Axis, before: f64, (shallowest, deepest): (f64, f64)) {
    for (limit, beyond) in [(deepest, 1.0), (shallowest, -1.0)] {
        if (z.p - limit) * beyond > 0.0 && (before - limit) * beyond <= 0.0 {
            *z = Axis {
                active: true,
                p: limit,
                v: 0.0,
                a: 0.0,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> PilotLimits {
        PilotLimits {
            up: 0.2,
            down: 0.25,
            horizontal: 0.5,
            yaw_rate: std::f64::consts::FRAC_PI_4,
            accel: 1.0,
            jerk: 0.5,
            yaw_accel: 0.5,
            yaw_jerk: 1.0,
            deadzone: [0.2, 0.25, 0.1],
            depth: (0.0, 100.0),
        }
    }

    #[test]
    fn the_dead_zone_is_rescaled_to_full_stick() {
        assert_eq!(past_deadzone(0.2, 0.2), 0.0);
        assert_eq!(past_deadzone(-1.0, 0.2), -1.0);
        assert!((past_deadzone(0.6, 0.2) - 0.5).abs() < 1e-12);
        let r = rates(
            [1.0, 1.0, -1.0, 0.05],
            std::f64::consts::FRAC_PI_2,
            &limits(),
        );
        // Diagonal stick: PILOT_SPEED in all, turned by 90 deg (surge east, sway south).
        assert!((r[0] + 0.5 / 2f64.sqrt()).abs() < 1e-12, "{r:?}");
        assert!((r[1] - 0.5 / 2f64.sqrt()).abs() < 1e-12, "{r:?}");
        assert_eq!(
            (r[2], r[3]),
            (-0.2, 0.0),
            "up at PILOT_SPEED_UP; yaw in its dead zone"
        );
    }

    /// A held stick: within the rate, the acceleration and the jerk; once released the
    /// target has moved by the rate times the time held (the profile is symmetric).
    #[test]
    fn the_ramp_is_bounded_and_moves_the_rate_times_the_time_held() {
        let (rate, accel, jerk, h) = (0.25, 1.0, 0.5, 1e-3);
        let mut z = Axis::default();
        let mut prev = z;
        for k in 0..10_000 {
            z.ramp(if k < 2000 { rate } else { 0.0 }, accel, jerk, h);
            assert!(z.v >= -1e-9 && z.v <= rate + 1e-9, "{k}: {}", z.v);
            assert!(z.a.abs() <= accel + 1e-9);
            assert!((z.a - prev.a).abs() <= jerk * h * (1.0 + 1e-9));
            prev = z;
        }
        assert!(z.at_rest());
        assert!((z.p - rate * 2.0).abs() < 1e-3, "{}", z.p);
    }

    #[test]
    fn the_stopping_distance_is_the_ramps() {
        for (v, a) in [(0.25, 0.0), (0.25, 0.3), (0.9, 0.0), (0.05, 0.2)] {
            let mut z = Axis {
                active: true,
                p: 0.0,
                v,
                a,
            };
            let d = stopping_distance(v, a, 0.6, 0.5);
            for _ in 0..20_000 {
                z.ramp(0.0, 0.6, 0.5, 1e-3);
            }
            assert!(
                z.p >= d - 1e-3 && z.p <= d + 1e-3,
                "v {v} a {a}: {} vs {d}",
                z.p
            );
        }
    }
}
