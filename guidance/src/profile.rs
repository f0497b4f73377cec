//! A one-dimensional jerk-limited approach: the building block of reference shaping
//! ([`crate::shaper`]) and of mission legs.
//!
//! The state is an offset `(p, v, a)` that decays to zero through a cascade of
//! saturated proportional loops,
//!
//! ```text
//! v* = sat(-w p, v_max)    a* = sat(3w (v* - v), a_max)    j = sat(9w (a* - a), j_max)
//! ```
//!
//! whose linear part is `(s + 3w)^3`: critically damped, no overshoot. A saturated
//! cascade limit-cycles when an inner loop cannot follow its command (`v*` moves at up
//! to `w v_max`, `a*` at up to `3w a_max`), so it runs at
//! `w = min(bandwidth, a_max / v_max, j_max / (3 a_max))`.

/// Limits of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisLimits {
    /// Requested bandwidth (rad/s).
    pub bandwidth: f64,
    /// Speed limit.
    pub speed: f64,
    /// Acceleration limit.
    pub accel: f64,
    /// Jerk limit.
    pub jerk: f64,
}

impl AxisLimits {
    /// The bandwidth the cascade actually runs at.
    pub fn effective_bandwidth(&self) -> f64 {
        self.bandwidth
            .min(self.accel / self.speed)
            .min(self.jerk / (3.0 * self.accel))
    }
}

/// The offset `(p, v, a)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Profile {
    /// Offset position.
    pub p: f64,
    /// Offset velocity.
    pub v: f64,
    /// Offset acceleration.
    pub a: f64,
}

impl Profile {
    /// Advances by `dt` (s) under `limits` (semi-implicit Euler in sub-steps short against
    /// the fastest loop).
    pub fn advance(&mut self, dt: f64, limits: &AxisLimits) {
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let w = limits.effective_bandwidth();
        let n = (dt * 9.0 * w / 0.2).ceil().max(1.0) as usize;
        self.advance_steps(dt / n as f64, n, w, limits);
    }

    /// `n` sub-steps of `h` at bandwidth `w` (for callers stepping several axes together).
    #[inline]
    pub fn advance_steps(&mut self, h: f64, n: usize, w: f64, l: &AxisLimits) {
        for _ in 0..n {
            let v_star = (-w * self.p).clamp(-l.speed, l.speed);
            let a_star = (3.0 * w * (v_star - self.v)).clamp(-l.accel, l.accel);
            let j = (9.0 * w * (a_star - self.a)).clamp(-l.jerk, l.jerk);
            self.a += j * h;
            self.v += self.a * h;
            self.p += self.v * h;
        }
    }

    /// Whether the offset has died out (to `tol` in position and velocity).
    pub fn settled(&self, tol: f64) -> bool {
        self.p.abs() <= tol && self.v.abs() <= tol && self.a.abs() <= tol
    }
}
