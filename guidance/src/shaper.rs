//! Reference shaping: setpoints (steps, or streamed trajectories with their derivatives)
//! become a reference whose position, velocity and acceleration are continuous, as the
//! dynamic surface controller needs `x1d`, `x1d'` and `x1d''`.
//!
//! Per axis the reference is `target(t) + delta(t)`. The target is what the ground
//! station (or the mission) asked for, extrapolated with its own feed-forward:
//! `p + v (t - t0) + a (t - t0)^2 / 2` (a hold point has `v = a = 0`). When the target jumps,
//! `delta` takes the jump so the reference stays continuous, then decays to zero through
//! the jerk-limited profile of [`crate::profile`] (a critically damped cascade of
//! saturated loops, run at the largest bandwidth every loop can follow). So a step is
//! flown at limited speed, acceleration and jerk, and a trajectory streamed with its
//! derivatives (eq 34) passes through unchanged once the offset has decayed.

use crate::Reference;
use crate::profile::{AxisLimits, Profile};
use model::Vector4;

/// Shaping limits per axis x, y, z, psi.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Filter bandwidth w (rad/s).
    pub bandwidth: f64,
    /// Speed limit of the offset (m/s, rad/s).
    pub speed: [f64; 4],
    /// Acceleration limit (m/s^2, rad/s^2).
    pub accel: [f64; 4],
    /// Jerk limit (m/s^3, rad/s^3).
    pub jerk: [f64; 4],
}

/// A target trajectory on one axis: `pos + vel (t - t0) + acc (t - t0)^2 / 2`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Target {
    /// Position at t0 (m, rad).
    pub pos: f64,
    /// Velocity (m/s, rad/s).
    pub vel: f64,
    /// Acceleration (m/s^2, rad/s^2).
    pub acc: f64,
    /// Time of `pos` (s, vehicle clock).
    pub t0: f64,
}

impl Target {
    /// Holding still at `pos`.
    pub fn hold(pos: f64, t0: f64) -> Self {
        Target {
            pos,
            t0,
            ..Default::default()
        }
    }

    /// Position, velocity and acceleration at time t.
    #[inline]
    pub fn at(&self, t: f64) -> [f64; 3] {
        let d = t - self.t0;
        [
            self.pos + self.vel * d + 0.5 * self.acc * d * d,
            self.vel + self.acc * d,
            self.acc,
        ]
    }
}

/// The shaper of the four axes.
#[derive(Debug, Clone)]
pub struct Shaper {
    limits: Limits,
    targets: [Target; 4],
    delta: [Profile; 4],
    t: f64,
    current: Reference,
}

impl Shaper {
    /// A shaper holding `pos` at time t.
    pub fn new(limits: Limits, t: f64, pos: Vector4) -> Self {
        let mut s = Shaper {
            limits,
            targets: [Target::default(); 4],
            delta: [Profile::default(); 4],
            t,
            current: Reference::hold(pos),
        };
        s.start_from(t, &pos, &Vector4::zeros());
        s
    }

    /// Changes the limits (takes effect on the next step).
    pub fn set_limits(&mut self, limits: Limits) {
        self.limits = limits;
    }

    /// The limits in use.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// Restarts from the vehicle's state: the reference starts at `pos` moving at `vel`
    /// and comes to rest at `pos` (used on entering a holding mode).
    pub fn start_from(&mut self, t: f64, pos: &Vector4, vel: &Vector4) {
        for i in 0..4 {
            self.targets[i] = Target::hold(pos[i], t);
            self.delta[i] = Profile {
                p: 0.0,
                v: vel[i],
                a: 0.0,
            };
        }
        self.t = t;
        self.current = self.compose(t);
    }

    /// Replaces the target of `axis` at time t, keeping the reference continuous.
    pub fn set_target(&mut self, axis: usize, t: f64, target: Target) {
        self.advance(t);
        let old = self.targets[axis].at(t);
        let new = target.at(t);
        let d = &mut self.delta[axis];
        d.p += old[0] - new[0];
        d.v += old[1] - new[1];
        d.a += old[2] - new[2];
        self.targets[axis] = target;
        self.current = self.compose(t);
    }

    /// The target of `axis`.
    pub fn target(&self, axis: usize) -> &Target {
        &self.targets[axis]
    }

    /// Advances to time t (s, vehicle clock) and returns the reference.
    pub fn step(&mut self, t: f64) -> Reference {
        self.advance(t);
        self.current = self.compose(t);
        self.current
    }

    /// The reference at the last step.
    pub fn current(&self) -> &Reference {
        &self.current
    }

    fn compose(&self, t: f64) -> Reference {
        let mut r = Reference::default();
        for i in 0..4 {
            let [p, v, a] = self.targets[i].at(t);
            r.pos[i] = p + self.delta[i].p;
            r.vel[i] = v + self.delta[i].v;
            r.acc[i] = a + self.delta[i].a;
        }
        r
    }

    fn axis(&self, i: usize) -> AxisLimits {
        let l = &self.limits;
        AxisLimits {
            bandwidth: l.bandwidth,
            speed: l.speed[i],
            accel: l.accel[i],
            jerk: l.jerk[i],
        }
    }

    fn advance(&mut self, t: f64) {
        let dt = t - self.t;
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        for i in 0..4 {
            let l = self.axis(i);
            self.delta[i].advance(dt, &l);
        }
        self.t = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Limits {
        Limits {
            bandwidth: 1.0,
            speed: [0.5, 0.5, 0.3, 0.5],
            accel: [0.3, 0.3, 0.2, 0.5],
            jerk: [0.5, 0.5, 0.5, 1.0],
        }
    }

    /// A 2 m step in depth: continuous, within the limits, no overshoot, arrives.
    #[test]
    fn a_step_becomes_a_smooth_limited_reference() {
        let mut s = Shaper::new(limits(), 0.0, Vector4::zeros());
        s.set_target(2, 0.0, Target::hold(2.0, 0.0));
        assert_eq!(s.current().pos[2], 0.0, "continuous at the step");
        let h = 0.005;
        let mut prev = *s.current();
        for k in 1..=8000 {
            let r = s.step(k as f64 * h);
            let (p, v, a) = (r.pos[2], r.vel[2], r.acc[2]);
            assert!(
                v.abs() <= 0.3 * 1.01 && a.abs() <= 0.2 * 1.01,
                "t = {}: v {v} a {a}",
                k as f64 * h
            );
            assert!((a - prev.acc[2]).abs() <= 0.5 * h * 1.01, "jerk limited");
            assert!((v - prev.vel[2]).abs() <= 0.2 * h * 1.01);
            assert!(p <= 2.0 + 1e-3, "no overshoot: {p}");
            prev = r;
        }
        assert!((prev.pos[2] - 2.0).abs() < 1e-3 && prev.vel[2].abs() < 1e-3);
        // Other axes untouched.
        assert_eq!(prev.pos[0], 0.0);
    }

    /// A streamed trajectory with its derivatives passes through once the offset is gone,
    /// to within the lag that keeping the acceleration continuous costs: each setpoint's
    /// acceleration differs from the last by the trajectory's jerk times the period, and
    /// the offset absorbs it (here a few tenths of a millimetre).
    #[test]
    fn feed_forward_trajectories_pass_through() {
        let mut s = Shaper::new(
            Limits {
                bandwidth: 2.0,
                speed: [5.0; 4],
                accel: [5.0; 4],
                jerk: [20.0; 4],
            },
            0.0,
            Vector4::zeros(),
        );
        let h = 0.02;
        for k in 0..2000 {
            let t = k as f64 * h;
            let (sn, cs) = (0.2 * t).sin_cos();
            s.set_target(
                0,
                t,
                Target {
                    pos: sn,
                    vel: 0.2 * cs,
                    acc: -0.04 * sn,
                    t0: t,
                },
            );
            let r = s.step(t + 0.01);
            if t > 20.0 {
                let te = t + 0.01;
                assert!(
                    (r.pos[0] - (0.2 * te).sin()).abs() < 1e-3,
                    "{t}: {} vs {}",
                    r.pos[0],
                    (0.2 * te).sin()
                );
                assert!((r.vel[0] - 0.2 * (0.2 * te).cos()).abs() < 1e-3);
            }
        }
    }

    /// Entering a hold while moving: the reference starts at the vehicle's velocity.
    #[test]
    fn start_from_a_moving_vehicle() {
        let mut s = Shaper::new(limits(), 0.0, Vector4::zeros());
        s.start_from(
            1.0,
            &Vector4::new(1.0, 2.0, 3.0, 0.5),
            &Vector4::new(0.2, 0.0, 0.0, 0.0),
        );
        let r = *s.current();
        assert_eq!(r.pos, Vector4::new(1.0, 2.0, 3.0, 0.5));
        assert!((r.vel[0] - 0.2).abs() < 1e-12);
        let later = s.step(30.0);
        assert!((later.pos[0] - 1.0).abs() < 1e-3 && later.vel[0].abs() < 1e-4);
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 300,
            rng_seed: proptest::test_runner::RngSeed::Fixed(7),
            ..Default::default()
        })]

        /// Whatever the limits, a step is reached without oscillation and within them.
        #[test]
        fn any_limits_give_a_monotone_limited_approach(
            bw in 0.1f64..50.0, v in 0.05f64..5.0, a in 0.05f64..10.0, j in 0.05f64..100.0,
            step in -10.0f64..10.0,
        ) {
            let l = Limits { bandwidth: bw, speed: [v; 4], accel: [a; 4], jerk: [j; 4] };
            let w = bw.min(a / v).min(j / (3.0 * a));
            let mut s = Shaper::new(l, 0.0, Vector4::zeros());
            s.set_target(0, 0.0, Target::hold(step, 0.0));
            let h = 0.002;
            let t_end = 3.0 * (step.abs() / v + v / a + a / j) + 25.0 / w;
            let n = (t_end / h) as usize;
            let mut r = *s.current();
            for k in 1..=n {
                r = s.step(k as f64 * h);
                proptest::prop_assert!(r.vel[0].abs() <= v * 1.05 + 1e-9, "speed {}", r.vel[0]);
                proptest::prop_assert!(r.acc[0].abs() <= a * 1.05 + 1e-9, "accel {}", r.acc[0]);
                proptest::prop_assert!(r.pos[0] * step.signum() <= step.abs() * 1.02 + 1e-6, "overshoot {}", r.pos[0]);
            }
            proptest::prop_assert!((r.pos[0] - step).abs() <= 0.01 * step.abs() + 1e-4, "ended at {}", r.pos[0]);
        }
    }
}
