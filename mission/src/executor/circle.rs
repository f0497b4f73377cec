//! The circles of a NAV_LOITER_TURNS: `turns` times around a centre at one depth,
//! clockwise (seen from above, north up) for a positive radius and counter-clockwise
//! for a negative one, ArduPilot's convention for param3. The arc length flown follows
//! a jerk-limited profile from rest to rest, as a straight leg's distance does, so the
//! reference is continuous and never leaves the circle.
//!
//! The speed along the circle is the horizontal one, lowered so that the centripetal
//! acceleration `v^2 / r` stays within half the horizontal acceleration limit; the
//! acceleration along it gets the other half.

use std::f64::consts::TAU;

use guidance::leg::LegLimits;
use guidance::profile::{AxisLimits, Profile};

/// A circle being flown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// North, east (m) and depth (m) of the centre.
    center: [f64; 3],
    /// Radius (m), positive.
    radius: f64,
    /// Angle (rad, from north toward east) of the start point about the centre.
    start: f64,
    /// 1 clockwise, -1 counter-clockwise.
    sense: f64,
    /// Arc length (m) of all the turns.
    len: f64,
    /// The arc length still to go, as the profile's offset (`-len` at the start).
    s: Profile,
    limits: AxisLimits,
}

impl Circle {
    /// `turns` (> 0) circles of `radius` (m; negative: counter-clockwise) about
    /// `center` (m, NED), starting at rest at the point at `start` (rad from north).
    pub fn new(center: [f64; 3], radius: f64, start: f64, turns: f64, l: &LegLimits) -> Self {
        let r = radius.abs();
        let len = turns * TAU * r;
        let mut c = Circle {
            center,
            radius: r,
            start,
            sense: if radius < 0.0 { -1.0 } else { 1.0 },
            len,
            s: Profile {
                p: -len,
                ..Default::default()
            },
            limits: AxisLimits {
                bandwidth: 0.0,
                speed: 0.0,
                accel: 0.0,
                jerk: 0.0,
            },
        };
        c.set_limits(l);
        c
    }

    /// The point of the circle at `angle` (rad from north), at the centre's depth.
    pub fn point(center: [f64; 3], radius: f64, angle: f64) -> [f64; 3] {
        let r = radius.abs();
        [
            center[0] + r * angle.cos(),
            center[1] + r * angle.sin(),
            center[2],
        ]
    }

    /// New limits, from now on.
    pub fn set_limits(&mut self, l: &LegLimits) {
        let centripetal = (0.5 * l.accel_xy * self.radius).sqrt();
        self.limits = AxisLimits {
            bandwidth: l.bandwidth,
            speed: l.speed_xy.min(centripetal),
            accel: 0.5 * l.accel_xy,
            jerk: l.jerk,
        };
    }

    /// Advances by `dt` (s).
    pub fn advance(&mut self, dt: f64) {
        if self.len > 0.0 {
            self.s.advance(dt, &self.limits);
        }
    }

    /// Whether every turn is flown (the reference at the end, at rest).
    pub fn flown(&self) -> bool {
        self.s.settled(1e-4)
    }

    /// The reference now: position (m), velocity (m/s), acceleration (m/s^2), NED.
    pub fn target(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let (r, k) = (self.radius, self.sense);
        let th = self.start + k * (self.len + self.s.p) / r;
        let (sin, cos) = th.sin_cos();
        let (v, a) = (self.s.v, self.s.a);
        // d/dt of (r cos th, r sin th) with th' = k v / r.
        let tangent = [-k * sin, k * cos];
        let inward = [-cos, -sin];
        let c = v * v / r;
        (
            Self::point(self.center, r, th),
            [v * tangent[0], v * tangent[1], 0.0],
            [
                a * tangent[0] + c * inward[0],
                a * tangent[1] + c * inward[1],
                0.0,
            ],
        )
    }

    /// Where the turns end (m, NED).
    pub fn end(&self) -> [f64; 3] {
        let th = self.start + self.sense * self.len / self.radius;
        Self::point(self.center, self.radius, th)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: LegLimits = LegLimits {
        speed_xy: 0.5,
        speed_z: 0.25,
        accel_xy: 0.3,
        accel_z: 0.2,
        jerk: 0.5,
        bandwidth: 1.0,
    };

    #[test]
    fn two_turns_on_the_circle_within_the_limits() {
        let center = [2.0, -1.0, 3.0];
        let mut c = Circle::new(center, -2.0, 0.0, 2.0, &LIMITS);
        let (mut angle, mut last) = (0.0, 0.0f64);
        let mut top = (0.0f64, 0.0f64);
        for _ in 0..20_000 {
            c.advance(0.01);
            let (p, v, a) = c.target();
            let r = (p[0] - center[0]).hypot(p[1] - center[1]);
            assert!((r - 2.0).abs() < 1e-9 && p[2] == 3.0, "{p:?}");
            let th = (p[1] - center[1]).atan2(p[0] - center[0]);
            let d = (th - last + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
            assert!(d <= 1e-9, "counter-clockwise: {d}");
            angle += d;
            last = th;
            top.0 = top.0.max(v[0].hypot(v[1]));
            top.1 = top.1.max(a[0].hypot(a[1]));
        }
        assert!(c.flown());
        assert!((angle + 2.0 * TAU).abs() < 1e-3, "{angle}");
        let (p, ..) = c.target();
        let end = c.end();
        assert!(
            (0..3).all(|i| (p[i] - end[i]).abs() < 1e-3),
            "{p:?} {end:?}"
        );
        // sqrt(0.15 * 2) < 0.5 m/s; accelerations within 0.3 m/s^2.
        assert!(top.0 <= 0.3f64.sqrt() + 1e-6, "{top:?}");
        assert!(top.1 <= 0.3 + 1e-6, "{top:?}");
    }
}
