//! A straight leg: from one point to another along the line between them, the distance
//! covered following a jerk-limited [`Profile`] from rest to rest. What the mission's
//! legs and GUIDED's position targets fly.
//!
//! The reference never leaves the line, so the cross-track error is the controller's
//! alone; its position, velocity and acceleration are continuous. Speed, acceleration
//! and jerk along the leg are the largest that keep the horizontal and vertical
//! components within their limits.

use crate::profile::{AxisLimits, Profile};

/// The limits of a leg, split as the vehicle's are: horizontal and vertical.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegLimits {
    /// Horizontal speed (m/s).
    pub speed_xy: f64,
    /// Vertical speed (m/s).
    pub speed_z: f64,
    /// Horizontal acceleration (m/s^2).
    pub accel_xy: f64,
    /// Vertical acceleration (m/s^2).
    pub accel_z: f64,
    /// Jerk (m/s^3).
    pub jerk: f64,
    /// Profile bandwidth (rad/s).
    pub bandwidth: f64,
}

/// A straight leg being flown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    from: [f64; 3],
    /// Unit direction (zero for a leg of no length).
    dir: [f64; 3],
    /// Length (m).
    len: f64,
    /// The distance still to go, as the profile's offset (`-len` at the start).
    s: Profile,
    limits: AxisLimits,
}

impl Leg {
    /// A leg from `from` to `to` (m, NED), at rest at `from`.
    pub fn new(from: [f64; 3], to: [f64; 3], limits: &LegLimits) -> Leg {
        let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let dir = if len > 1e-9 {
            d.map(|c| c / len)
        } else {
            [0.0; 3]
        };
        let mut leg = Leg {
            from,
            dir,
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
        leg.set_limits(limits);
        leg
    }

    /// A leg from `from` to `to` (m, NED) starting in motion: the components of `vel`
    /// (m/s) and `acc` (m/s^2) along the line (what the reference had when a new target
    /// replaced the one it was flying to, so that a stream of moving targets does not
    /// restart from rest at each one; the rest of the motion is the shaper's to absorb).
    pub fn moving(
        from: [f64; 3],
        to: [f64; 3],
        vel: [f64; 3],
        acc: [f64; 3],
        limits: &LegLimits,
    ) -> Leg {
        let mut leg = Leg::new(from, to, limits);
        let along = |w: [f64; 3]| (0..3).map(|i| w[i] * leg.dir[i]).sum::<f64>();
        if leg.len > 0.0 {
            leg.s.v = along(vel);
            leg.s.a = along(acc);
        }
        leg
    }

    /// New limits, from now on (the profile goes on from where it is, so the reference
    /// stays continuous: a higher speed is reached, a lower one slowed to, within the
    /// acceleration and jerk limits).
    pub fn set_limits(&mut self, l: &LegLimits) {
        let h = self.dir[0].hypot(self.dir[1]);
        let v = self.dir[2].abs();
        let along = |xy: f64, z: f64| {
            let a = if h > 1e-9 { xy / h } else { f64::INFINITY };
            let b = if v > 1e-9 { z / v } else { f64::INFINITY };
            a.min(b)
        };
        self.limits = AxisLimits {
            bandwidth: l.bandwidth,
            speed: along(l.speed_xy, l.speed_z),
            accel: along(l.accel_xy, l.accel_z),
            jerk: l.jerk,
        };
    }

    /// Advances by `dt` (s).
    pub fn advance(&mut self, dt: f64) {
        if self.len > 0.0 {
            self.s.advance(dt, &self.limits);
        }
    }

    /// Whether the leg is flown: the reference at the end, at rest.
    pub fn flown(&self) -> bool {
        self.s.settled(1e-4)
    }

    /// The reference now: position (m), velocity (m/s), acceleration (m/s^2), NED.
    pub fn target(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let s = self.len + self.s.p;
        let f = |k: f64| self.dir.map(|c| c * k);
        let p = f(s);
        (
            [
                self.from[0] + p[0],
                self.from[1] + p[1],
                self.from[2] + p[2],
            ],
            f(self.s.v),
            f(self.s.a),
        )
    }

    /// Whether the leg goes up (toward the surface).
    pub fn climbs(&self) -> bool {
        self.dir[2] < 0.0
    }

    /// Where the leg ends (m, NED).
    pub fn end(&self) -> [f64; 3] {
        let f = self.dir.map(|c| c * self.len);
        [
            self.from[0] + f[0],
            self.from[1] + f[1],
            self.from[2] + f[2],
        ]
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
    fn stays_on_the_line_within_the_limits_and_arrives() {
        let (from, to) = ([1.0, -2.0, 1.0], [4.0, 2.0, 3.0]);
        let mut leg = Leg::new(from, to, &LIMITS);
        let mut top = [0.0f64; 2];
        for _ in 0..10_000 {
            leg.advance(0.01);
            let (p, v, _) = leg.target();
            // On the line: the offset from `from` is parallel to the direction.
            let d = [p[0] - from[0], p[1] - from[1], p[2] - from[2]];
            let cross = (d[0] * 4.0 - d[1] * 3.0).abs() + (d[1] * 2.0 - d[2] * 4.0).abs();
            assert!(cross < 1e-9, "{p:?}");
            top[0] = top[0].max(v[0].hypot(v[1]));
            top[1] = top[1].max(v[2].abs());
        }
        assert!(leg.flown());
        let (p, ..) = leg.target();
        assert!((0..3).all(|i| (p[i] - to[i]).abs() < 1e-3), "{p:?}");
        // Within the limits, to the cascade's discretisation (0.2 %).
        assert!(top[0] <= 0.5 * 1.01 && top[1] <= 0.25 * 1.01, "{top:?}");
    }

    #[test]
    fn a_leg_started_in_motion_keeps_its_speed_along_the_line() {
        let mut leg = Leg::new([0.0; 3], [10.0, 0.0, 0.0], &LIMITS);
        for _ in 0..1000 {
            leg.advance(0.01);
        }
        let (p, v, a) = leg.target();
        // Retargeted to a point 5 m farther on the same line: no slowing down.
        let mut next = Leg::moving(p, [15.0, 0.0, 0.0], v, a, &LIMITS);
        let (_, v1, _) = next.target();
        assert_eq!(v1, v);
        next.advance(0.01);
        assert!((next.target().1[0] - v[0]).abs() < 1e-3);
    }

    #[test]
    fn a_faster_limit_mid_leg_speeds_it_up_continuously() {
        let mut leg = Leg::new([0.0; 3], [20.0, 0.0, 0.0], &LIMITS);
        for _ in 0..1000 {
            leg.advance(0.01);
        }
        let (_, v0, _) = leg.target();
        assert!((v0[0] - 0.5).abs() < 1e-3, "{v0:?}");
        leg.set_limits(&LegLimits {
            speed_xy: 1.0,
            ..LIMITS
        });
        let mut last = v0[0];
        for _ in 0..1000 {
            leg.advance(0.01);
            let (_, v, _) = leg.target();
            assert!((v[0] - last).abs() < 0.01, "continuous");
            last = v[0];
        }
        assert!((last - 1.0).abs() < 1e-3, "{last}");
    }
}
