//! The inertial residual's noise, estimated online, and the residual scale it implies.
//!
//! The raw disturbance `d` of the inertial residual (`inertial`) is, in the linear
//! channels, the accelerometer's white noise (variance `sigma_a^2` per sample) on a
//! smooth signal; in yaw it is the difference of the gyro's white noise over the step,
//! `(e_k - e_(k-1)) / dt`. Per channel the noise is taken from an exponential average
//! of `|d_k - d_(k-1)|`, each sample clipped at four times the average, as `noise`
//! does with the pose:
//!
//! * linear: `E|dd| = sqrt(2/pi) sqrt(2) sigma_a`;
//! * yaw: `dd = (e_k - 2 e_(k-1) + e_(k-2)) / dt`, `E|dd| = sqrt(2/pi) sqrt(6) sigma_r
//!   / dt`.
//!
//! What it puts along a change's time course is `gain sigma^2`, computed as for the
//! pose (`noise::projected_gain`), the impulse response that of the test's filter
//! `F_w` (one stage set per step) on the accelerometer's sample, and on the rate's
//! difference over the step in yaw. The per-channel scales then go through the
//! inertia into the body frame, and the floor of channel `c` is `noise_margin` times
//! that, as for the pose.

// Index loops over samples mirror the equations.
#![allow(clippy::needless_range_loop)]

use model::{DOF, Vector4, Vehicle};

use super::glr::Filter3;
use super::noise::{
    MAX_IMPULSE, Shape, body_variance, clipped_average, gain_due, impulse_len, projected_gain,
};

/// `E|dd| / sigma` for Gaussian white noise, a linear channel.
fn linear_abs_per_sigma() -> f64 {
    (2.0 / std::f64::consts::PI).sqrt() * 2f64.sqrt()
}

/// `E|dd| / (sigma_r / dt)` for the yaw channel (the rate's second difference).
fn yaw_abs_per_sigma() -> f64 {
    (2.0 / std::f64::consts::PI).sqrt() * 6f64.sqrt()
}

/// The online estimate of the inertial residual's noise.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct InertialNoise {
    /// The last raw disturbance (m/s^2, rad/s^2).
    last: Option<Vector4>,
    /// Per channel, the exponential average of `|dd|` (m/s^2, rad/s^2; zero = none
    /// yet).
    mean_abs_difference: Vector4,
    /// The step the gains were computed for (s; 0 = none).
    gain_step: f64,
    /// Variance along a change's time course per unit variance of the raw `d`'s noise:
    /// linear channels, then yaw per unit `(sigma_r / dt)^2`.
    gain: [f64; 2],
}

impl InertialNoise {
    /// Takes the raw disturbance `d` of a fresh sample, `dt` (s) after the previous,
    /// averaging time `time` (s).
    pub(super) fn push(&mut self, d: &Vector4, dt: f64, time: f64) {
        if let Some(last) = self.last {
            let k = (dt / time.max(dt)).min(1.0);
            for c in 0..DOF {
                let v = (d[c] - last[c]).abs();
                let m = &mut self.mean_abs_difference[c];
                *m = if *m == 0.0 {
                    v
                } else {
                    clipped_average(*m, v, k)
                };
            }
        }
        self.last = Some(*d);
    }

    /// A sample with no fresh value: the next difference starts over.
    pub(super) fn skip(&mut self) {
        self.last = None;
    }

    /// The gains at step `dt` (s) for the test's `shape`: recomputed when the step
    /// changes by more than 1 %.
    pub(super) fn update_gain(&mut self, dt: f64, shape: &Shape) {
        if !gain_due(self.gain_step, dt) {
            return;
        }
        self.gain_step = dt;
        let len = impulse_len(shape.w, dt, shape.period, shape.n);
        let a = (-shape.w * dt).exp();
        for (g, input) in self.gain.iter_mut().zip([[1.0, 0.0], [1.0, -1.0]]) {
            let mut f = Filter3::default();
            let mut h = [0.0; MAX_IMPULSE];
            for k in 0..len {
                h[k] = f.push(if k < 2 { input[k] } else { 0.0 }, a);
            }
            *g = projected_gain(&h[..len], dt, shape);
        }
    }

    /// The earth-frame noise variance along a change's time course per channel
    /// ((m/s^2)^2, (rad/s^2)^2).
    fn earth_variance(&self) -> Vector4 {
        Vector4::from_fn(|c, _| {
            let (per_sigma, gain) = if c < 3 {
                (linear_abs_per_sigma(), self.gain[0])
            } else {
                (yaw_abs_per_sigma(), self.gain[1])
            };
            (self.mean_abs_difference[c] / per_sigma).powi(2) * gain
        })
    }

    /// The residual's noise variance per channel (body frame, N^2 and (N m)^2) at
    /// heading `psi` (rad) for `vehicle`.
    pub(super) fn residual_variance(&self, vehicle: &Vehicle, psi: f64) -> Vector4 {
        body_variance(vehicle, psi, &self.earth_variance())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn gauss(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
        let (u1, u2): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random_range(0.0..1.0));
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// White accelerometer noise and a differenced white yaw rate give their sigmas
    /// back, and the variance along the time course is what the filtered noise puts
    /// there (at least the per-sample variance of the filtered noise, the white case).
    #[test]
    fn the_differences_give_the_noise() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut noise = InertialNoise::default();
        let (dt, sa, sr) = (0.004, 0.02, 0.001);
        let mut r0 = 0.0;
        for k in 0..50_000 {
            let t = k as f64 * dt;
            let r = sr * gauss(&mut rng);
            let d = Vector4::new(
                0.1 * (0.3 * t).sin() + sa * gauss(&mut rng),
                sa * gauss(&mut rng),
                0.05 + sa * gauss(&mut rng),
                (r - r0) / dt,
            );
            r0 = r;
            noise.push(&d, dt, 1.0);
        }
        let m = noise.mean_abs_difference;
        for c in 0..3 {
            let s = m[c] / linear_abs_per_sigma();
            assert!((s / sa - 1.0).abs() < 0.1, "{c}: {s}");
        }
        let s = m[3] * dt / yaw_abs_per_sigma();
        assert!((s / sr - 1.0).abs() < 0.1, "yaw: {s}");
        let q = super::super::glr::basis(60, 3);
        let shape = Shape {
            w: 30.0,
            period: 0.005,
            n: 60,
            q: &q,
            first: 20,
            last: 49,
        };
        noise.update_gain(dt, &shape);
        // Filtered white noise per sample: (3/16) h w per unit variance.
        let white = 3.0 / 16.0 * dt * 30.0;
        assert!(
            noise.gain[0] > 0.5 * white,
            "{:?} against {white}",
            noise.gain
        );
        assert!(noise.gain[1] > 0.0);
    }
}
