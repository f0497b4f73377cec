//! The measurement's noise level per channel, estimated online from the measurements
//! alone, and the observer bandwidth it schedules ([`crate::eso::Bandwidth::Noise`]).
//!
//! # The estimate
//! The third difference `d3 = y_k - 3 y_{k-1} + 3 y_{k-2} - y_{k-3}` of white noise of
//! standard deviation `sigma` has variance `20 sigma^2`, and of a motion only its jerk
//! times `h^3` (1e-9 m at 1 m/s^3 and 1 kHz), so `d3` is the noise. Its mean absolute
//! value, `sqrt(20) sqrt(2/pi) sigma` for Gaussian noise, is averaged with the time
//! constant `time` (s), each sample clipped at four times the average: an absolute
//! mean, robust to a jump of the pose. The yaw's differences are wrapped. The fault
//! detector's noise floor (`fdi::noise`) takes the same estimate.
//!
//! # The schedule
//! Measurement noise of standard deviation `sigma` at the step `h` reaches the
//! disturbance estimate `x3_hat`, the observer's second derivative of the measurement,
//! with the variance `c sigma^2 h w^5`: the gain from `y` to `x3_hat` is `s^2 G(s/w)`,
//! so its noise integral scales as `w^5`, and `c` is that integral at `w = 1`, from the
//! observer's Lyapunov equation: 3/16 for the third-order observer, 81/32 with the rate
//! state. The law cancels `x3_hat`, so this noise goes straight to the thrusters. The
//! bandwidth is the highest that keeps it within a share `kappa` of the frame's
//! capability `a_cap` on that axis (its largest thrust alone on the axis over the
//! inertia, m/s^2 or rad/s^2):
//!
//! ```text
//! c sigma^2 h w^5 = (kappa a_cap)^2   =>   w = ((kappa a_cap / sigma)^2 / (c h))^(1/5)
//! ```
//!
//! clamped to `[w_min, w_max]`. One rule for the paper's 10 kN frame and a T200 frame,
//! at 1e-5 m and at 0.2 m. On the 10 kN frame, with the rate state and `kappa` = 0.1,
//! the bandwidth stays at 25 rad/s up to about 0.1 m (21 rad/s at 0.2 m): the tracking
//! error falls with bandwidth, and the noise costs thrust the frame has. On the T200
//! frame it falls as the noise's 2/5 power once the noise would take more than `kappa`
//! of the thrust.

use model::{Vector4, wrap_angle};

/// `E|d3| / sigma` for Gaussian white noise: `sqrt(2 / pi) sqrt(20)`.
fn abs_per_sigma() -> f64 {
    (2.0 / std::f64::consts::PI).sqrt() * 20f64.sqrt()
}

/// The noise estimate of four channels (x, y, z in m; yaw in rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoiseLevel {
    /// The last three measurements, newest first (m, m, m, rad).
    last_poses: [Vector4; 3],
    /// Measurements taken in so far, counted up to 4.
    samples_seen: usize,
    /// Per channel, the exponential average of `|d3|` (m, m, m, rad).
    mean_abs_third_difference: Vector4,
}

impl NoiseLevel {
    /// Forgets every measurement.
    pub fn reset(&mut self) {
        *self = NoiseLevel::default();
    }

    /// Takes in the measurement `y` (m, rad), `dt` (s) after the previous one, with
    /// averaging time `time` (s): weight `dt / time` per sample, each `|d3|` clipped at
    /// four times the average (a jump of the pose is not noise).
    #[inline]
    pub fn push(&mut self, y: &Vector4, dt: f64, time: f64) {
        if self.samples_seen >= 3 {
            let [a, b, c] = self.last_poses;
            let mut d3 = y - a * 3.0 + b * 3.0 - c;
            // Yaw: from the wrapped first differences.
            let (d1, d2, d0) = (
                wrap_angle(y[3] - a[3]),
                wrap_angle(a[3] - b[3]),
                wrap_angle(b[3] - c[3]),
            );
            d3[3] = d1 - 2.0 * d2 + d0;
            let k = (dt / time.max(dt)).min(1.0);
            for i in 0..4 {
                let v = d3[i].abs();
                let m = self.mean_abs_third_difference[i];
                self.mean_abs_third_difference[i] = if self.samples_seen == 3 {
                    v
                } else {
                    clipped_average(m, v, k)
                };
            }
        }
        self.last_poses = [*y, self.last_poses[0], self.last_poses[1]];
        self.samples_seen = (self.samples_seen + 1).min(4);
    }

    /// Whether four measurements have been taken in (before, [`NoiseLevel::sigma`]
    /// is zero).
    pub fn ready(&self) -> bool {
        self.samples_seen >= 4
    }

    /// The noise's standard deviation per channel (m, rad).
    pub fn sigma(&self) -> Vector4 {
        self.mean_abs_third_difference / abs_per_sigma()
    }
}

/// The exponential average `mean` of sizes taken in with the next size `v` at weight
/// `k`, `v` clipped at four times the average (a jump is not noise).
pub fn clipped_average(mean: f64, v: f64, k: f64) -> f64 {
    let v = v.min(4.0 * mean.max(1e-15));
    mean + k * (v - mean)
}

/// `c` of the schedule: the disturbance estimate's noise variance per `sigma^2 h w^5`,
/// for the third-order observer (`rate` false) or the rate-extended one.
pub fn noise_gain(rate: bool) -> f64 {
    if rate { 81.0 / 32.0 } else { 3.0 / 16.0 }
}

/// The bandwidth (rad/s) that keeps the disturbance estimate's noise, `c sigma^2 h w^5`
/// for the noise `sigma` (m or rad) at the step `h` (s), within `budget` (m/s^2 or
/// rad/s^2, `kappa a_cap`), clamped to `range`; `w_max` for zero noise.
#[inline]
pub fn scheduled(sigma: f64, budget: f64, c: f64, h: f64, range: [f64; 2]) -> f64 {
    let [w_min, w_max] = range;
    let r = budget / sigma;
    if !(r.is_finite() && h > 0.0) {
        return if r > 0.0 { w_max } else { w_min };
    }
    ((r * r) / (c * h)).powf(0.2).clamp(w_min, w_max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn white_noise_on_a_moving_pose_is_measured() {
        for sigma in [1e-5, 1e-3, 0.2] {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
            let n = Normal::new(0.0, sigma).unwrap();
            let mut level = NoiseLevel::default();
            for k in 0..20_000 {
                let t = k as f64 * 1e-3;
                // A swept motion of 1 m and 3 rad/s of yaw through +-pi.
                let truth = Vector4::new(t.sin(), 0.5 * t * t, -t, wrap_angle(3.0 * t));
                let noise = Vector4::from_fn(|_, _| n.sample(&mut rng));
                let mut y = truth + noise;
                y[3] = wrap_angle(y[3]);
                level.push(&y, 1e-3, 1.0);
            }
            assert!(level.ready());
            let s = level.sigma();
            for i in 0..4 {
                assert!((s[i] / sigma - 1.0).abs() < 0.1, "{sigma}: {s}");
            }
        }
    }

    #[test]
    fn the_schedule_holds_the_estimate_noise_to_its_budget() {
        let (r, h) = ([2.0, 25.0], 1e-3);
        for rate in [false, true] {
            let c = noise_gain(rate);
            // T200 frame's heave, 0.1 of ~1 m/s^2, at 0.02 m: within the range.
            let w = scheduled(0.02, 0.1, c, h, r);
            assert!(w > 2.0 && w < 25.0, "{w}");
            let sd = (c * 0.02f64.powi(2) * h * w.powi(5)).sqrt();
            assert!((sd / 0.1 - 1.0).abs() < 1e-12);
        }
        assert_eq!(scheduled(1e-5, 100.0, 2.5, h, r), 25.0);
        assert_eq!(scheduled(1e3, 0.1, 2.5, h, r), 2.0);
        assert_eq!(scheduled(0.0, 0.1, 2.5, h, r), 25.0);
    }

    /// `c` is the observer's: its disturbance estimate on white noise, simulated.
    #[test]
    fn the_noise_gain_is_the_observers() {
        use crate::eso::{Bandwidth, Observer};
        let vehicle = model::Vehicle {
            inertia: Vector4::repeat(1.0),
            linear: Vector4::zeros(),
            quadratic: Vector4::zeros(),
            weight_minus_buoyancy: 0.0,
        };
        let (w, h) = (10.0, 1e-3);
        for rate in [false, true] {
            let mut obs = Observer::new(vehicle, Bandwidth::Fixed(w));
            obs.set_rate(rate);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
            let n = Normal::new(0.0, 1.0).unwrap();
            let (mut sum, mut count) = (0.0, 0);
            for k in 0..400_000 {
                let y = Vector4::new(n.sample(&mut rng), 0.0, 0.0, 0.0);
                obs.update(&y, &Vector4::zeros(), h);
                if k > 10_000 {
                    sum += obs.estimate().disturbance[0].powi(2);
                    count += 1;
                }
            }
            let c = sum / count as f64 / (h * w.powi(5));
            assert!(
                (c / noise_gain(rate) - 1.0).abs() < 0.05,
                "rate {rate}: c = {c}"
            );
        }
    }
}
