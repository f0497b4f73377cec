//! The measurement noise, estimated online, and the residual scale it implies.
//!
//! # The noise of the measurement
//! At the sensor rates used (1 kHz; 200 Hz at least) the third difference of the
//! sampled pose, `d3_k = y_k - 3 y_(k-1) + 3 y_(k-2) - y_(k-3)`, is white noise: for
//! noise of standard deviation `sigma` it has variance `20 sigma^2`, while the motion
//! adds `jerk h^3` (1e-9 m at 1 m/s^3 and 1 ms). Per channel, `sigma` is taken from an
//! exponential average of `|d3|` (`E|d3| = sqrt(2/pi) sqrt(20) sigma` for Gaussian
//! noise), time constant `noise_time`, each sample clipped at four times the average
//! (a jump of the pose is not noise).
//!
//! # What it puts in the residual
//! The diagnostic observer turns a measurement into its disturbance estimate as
//! `x3_hat = w^3 s^2 / (s + w)^3 y` (continuous form): white position noise of
//! variance `sigma^2` at period `h` (density `sigma^2 h`) gives `x3_hat` the variance
//! `sigma^2 h / (2 pi) int w^6 W^4 / (W^2 + w^2)^3 dW = (3/16) sigma^2 h w^5`, about
//! `(67 sigma)^2` (m/s^2)^2 at w = 30 rad/s, h = 1 ms, band-limited around `sqrt(2) w`.
//! Over the test samples (5 ms apart) it is therefore correlated, and correlated in
//! the band where a fault's time course `F_w[f H(t - t0)]` lives: the fitted change's
//! product with the residual, `u' r`, has variance `sigma^2 u' R u` (`R` the
//! residual's autocovariance per unit `sigma^2`), not `sigma^2 R(0) u' u` as white
//! noise would have. The GLR statistic stays calibrated (its per-channel weight is
//! `1 / variance of u'r per unit u'u`) when the residual scale is at least
//! `gain sigma^2`, with
//!
//! ```text
//! gain = max over onsets t0 of  (P u)' R (P u) / (P u)' (P u),   u = F_w[H(t - t0)]
//! ```
//!
//! (`P` removes the polynomial background) computed exactly for the discrete
//! observer (its impulse response from `y` to `x3_hat`, `eso::gains`), the test's
//! samples and filter, and scaled per channel by the inertia that makes the residual a
//! body force. A constant thrust's step is the time course used (thrusts change
//! little over a window). The scale floor of channel `c` in use is then
//! `max(sigma_c^2 (configured), gain_c sigma_y^2)`.

// Index loops over samples mirror the equations.
#![allow(clippy::needless_range_loop)]

use model::{DOF, Vector4, Vehicle, earth_to_body};

use super::MAX_SAMPLES;
use super::glr::Filter3;
use crate::eso::gains;
use crate::noise_level::NoiseLevel;
pub(super) use crate::noise_level::clipped_average;

/// Longest impulse response computed (observer steps).
pub(super) const MAX_IMPULSE: usize = 4096;

/// The online estimate of the measurement noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Noise {
    /// The measurement's noise level ([`crate::noise_level`]).
    level: NoiseLevel,
    /// The observer step `gain` was computed for (s); 0 = not yet.
    gain_step: f64,
    /// Variance of the residual's noise as the test sees it, per unit measurement
    /// variance ((m/s^2)^2 per m^2), see the module header.
    gain: f64,
}

impl Noise {
    pub(super) fn new() -> Self {
        Noise {
            level: NoiseLevel::default(),
            gain_step: 0.0,
            gain: 0.0,
        }
    }

    /// Takes in the measurement `y` (m, rad), `dt` (s) after the previous one, with
    /// averaging time `time` (s).
    pub(super) fn push(&mut self, y: &Vector4, dt: f64, time: f64) {
        self.level.push(y, dt, time);
    }

    /// The noise standard deviation per channel (m, rad).
    pub(super) fn sigma(&self) -> Vector4 {
        self.level.sigma()
    }

    /// The variance factor `gain` at step `dt` (s) for the test's `shape`:
    /// recomputed when the step changes by more than 1 %.
    pub(super) fn update_gain(&mut self, dt: f64, shape: &Shape) {
        if gain_due(self.gain_step, dt) {
            self.gain_step = dt;
            self.gain = gain(dt, shape);
        }
    }

    /// The residual's noise variance per channel (body frame, N^2 and (N m)^2) at
    /// heading `psi` (rad) for `vehicle`: `gain sigma_y^2` through the inertia.
    pub(super) fn residual_variance(&self, vehicle: &Vehicle, psi: f64) -> Vector4 {
        let s = self.sigma();
        body_variance(vehicle, psi, &s.component_mul(&s)) * self.gain
    }
}

/// Independent earth-frame noises of variance `earth` per channel ((m/s^2)^2,
/// (rad/s^2)^2) as body-frame force variances (N^2, (N m)^2) at heading `psi` (rad),
/// through the inertia of `vehicle`.
pub(super) fn body_variance(vehicle: &Vehicle, psi: f64, earth: &Vector4) -> Vector4 {
    let mut v = Vector4::zeros();
    for e in 0..DOF {
        let mut unit = Vector4::zeros();
        unit[e] = 1.0;
        let col = earth_to_body(psi, &vehicle.earth_force_of_accel(psi, &unit));
        for c in 0..DOF {
            v[c] += col[c] * col[c] * earth[e];
        }
    }
    v
}

/// What a noise's variance along a change's time course depends on besides the step:
/// the test filter's bandwidth `w` (rad/s), test samples `period` (s) apart, `n` of
/// them, the background basis `q`, the onsets `first..=last` (window samples).
#[derive(Debug, Clone, Copy)]
pub(super) struct Shape<'a> {
    pub w: f64,
    pub period: f64,
    pub n: usize,
    pub q: &'a [[f64; 4]; MAX_SAMPLES],
    pub first: usize,
    pub last: usize,
}

/// Whether gains computed for the step `computed_for` (s; 0 = none yet) are to be
/// recomputed at the step `dt` (s): when it changed by more than 1 %.
pub(super) fn gain_due(computed_for: f64, dt: f64) -> bool {
    dt > 0.0 && !(computed_for > 0.0 && (dt / computed_for - 1.0).abs() <= 0.01)
}

/// See [`Noise::update_gain`] and the module header.
fn gain(dt: f64, shape: &Shape) -> f64 {
    let w = shape.w;
    // Impulse response of `x3_hat` to a unit measurement, the observer linearized (its
    // drift model is slow beside `w`): predict with the exact chain of integrators,
    // correct with the current-estimator gains.
    let [l1, l2, l3] = gains(w, dt);
    let len = impulse_len(w, dt, shape.period, shape.n);
    let mut h = [0.0; MAX_IMPULSE];
    let (mut p, mut v, mut d) = (0.0, 0.0, 0.0);
    for k in 0..len {
        let pp = p + v * dt + d * 0.5 * dt * dt;
        let vp = v + d * dt;
        let innov = f64::from(u8::from(k == 0)) - pp;
        p = pp + l1 * innov;
        v = vp + l2 * innov;
        d += l3 * innov;
        h[k] = d;
    }
    projected_gain(&h[..len], dt, shape)
}

/// Steps of an impulse response long enough for the window and the filter's tail.
pub(super) fn impulse_len(w: f64, dt: f64, period: f64, n: usize) -> usize {
    ((40.0 / (w * dt)).ceil() as usize + n * (period / dt).ceil() as usize).clamp(8, MAX_IMPULSE)
}

/// The largest, over the onsets, of `(P u)' R (P u) / (P u)' (P u)` for a step
/// through the test's filter, `R` the autocovariance of white noise of unit variance
/// per step `dt` (s) through the impulse response `h` (see the module header), for the
/// test's `shape`.
pub(super) fn projected_gain(h: &[f64], dt: f64, shape: &Shape) -> f64 {
    let Shape {
        w,
        period,
        n,
        q,
        first,
        last,
    } = *shape;
    let len = h.len();
    // Autocovariance at the test's lags.
    let s = ((period / dt).round() as usize).max(1);
    let mut r = [0.0; MAX_SAMPLES];
    for m in 0..n {
        let lag = m * s;
        if lag < len {
            r[m] = (0..len - lag).map(|k| h[k] * h[k + lag]).sum();
        }
    }
    let a = (-w * period).exp();
    let mut best = r[0];
    for j0 in first..=last.min(n - 1) {
        let mut filter = Filter3::default();
        let mut u = [0.0; MAX_SAMPLES];
        for j in j0..n {
            u[j] = filter.push(1.0, a);
        }
        let mut p = [0.0; 4];
        for j in 0..n {
            for m in 0..4 {
                p[m] += q[j][m] * u[j];
            }
        }
        for j in 0..n {
            u[j] -= (0..4).map(|m| q[j][m] * p[m]).sum::<f64>();
        }
        let uu: f64 = (0..n).map(|j| u[j] * u[j]).sum();
        if uu <= 1e-12 {
            continue;
        }
        let mut uru = 0.0;
        for i in 0..n {
            for j in 0..n {
                uru += u[i] * r[i.abs_diff(j)] * u[j];
            }
        }
        best = best.max(uru / uu);
    }
    best
}

impl super::Detector {
    /// The measurement noise estimated so far (m, m, m, rad).
    pub fn noise_sigma(&self) -> Vector4 {
        self.noise.sigma()
    }

    /// The residual scale of the last test per channel (N, N, N, N m): the larger of
    /// the floor (configured, or from the measured noise) and the learned scale.
    pub fn residual_scale(&self) -> Vector4 {
        self.channel_weight
            .map(|w| if w > 0.0 { w.recip().sqrt() } else { 0.0 })
    }

    /// What the measured noise puts in the residual as the test sees it, per channel
    /// (N, N, N, N m), at the observer's heading: the pose's, or on the inertial
    /// residual the IMU's (`inertial_noise`).
    pub fn noise_scale(&self) -> Vector4 {
        self.noise_variance().map(f64::sqrt)
    }

    /// The square of [`Detector::noise_scale`] (N^2, N^2, N^2, (N m)^2).
    pub(super) fn noise_variance(&self) -> Vector4 {
        let psi = self.observer.estimate().pos[3];
        if self.inertial_in_use {
            self.inertial.noise.residual_variance(&self.vehicle, psi)
        } else {
            self.noise.residual_variance(&self.vehicle, psi)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gain_is_at_least_the_white_noise_variance() {
        // (3/16) h w^5 per sample; the test's correlated view is larger.
        let (w, dt) = (30.0, 1e-3);
        let q = super::super::glr::basis(60, 3);
        let shape = |first, last| Shape {
            w,
            period: 5e-3,
            n: 60,
            q: &q,
            first,
            last,
        };
        let white = gain(dt, &shape(0, 0));
        let g = gain(dt, &shape(19, 49));
        let continuous = 3.0 / 16.0 * dt * w.powi(5);
        println!("gain {g}, first-onset {white}, continuous per-sample {continuous}");
        assert!(g > 0.3 * continuous, "{g} against {continuous}");
    }
}
