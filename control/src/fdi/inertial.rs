//! The residual from the IMU: what the accelerometer and the gyro say the vehicle's
//! acceleration was, less what the nominal model and the healthy thrusters explain.
//!
//! # Why not the pose
//! Flying on a navigator's fused estimate, the pose steps at every fusion (a fix, a
//! DVL velocity, a pressure): corrections of its past, not motion. A diagnostic
//! observer on that pose sees each step as a force, and the steps set its noise
//! floor above the few newtons a thruster loses (docs/fault-detection.md, "On the
//! sensor suite"). The accelerometer measures the force directly, between fusions
//! and across them: its noise is white and small (0.02 m/s^2 on the realistic suite,
//! about 1 N on the paper's vehicle, 0.2 N through the filter below).
//!
//! # The residual
//! With `a` the earth-frame acceleration of the IMU sample (specific force turned by
//! the attitude, gravity added; `psi_ddot` from the difference of two yaw rates), `u`
//! the acceleration of the healthy thrusters' wrench and `n(psi, v)` the nominal
//! model's drift (damping, Coriolis, restoring forces) at the velocity `v` of
//! [`VELOCITY_TIME`], the
//! lumped disturbance is `d = a - n - u`, the quantity the diagnostic observer
//! estimates from the pose. It is taken through the same filter, `F_w = w^3 / (s +
//! w)^3`, so the GLR test's model of a fault (`de B_k F_w[f_k H(t - t0)]`, `glr`) is
//! the same whichever residual feeds it. A clipped sample (no acceleration) repeats
//! the last `d`.
//!
//! # The disturbance's own slope
//! In a current the lumped disturbance is mostly drag on the water-relative velocity,
//! which the nominal drift (at the velocity over ground) does not see: 0.3 m/s across
//! the paper's hull makes the sway drag change by about 500 N per m/s of the vehicle's
//! own velocity, 5 N for the 0.01 m/s a thrust manoeuvre of a few tenths of a second
//! gives it. That change follows the thrust within the test's window. So the test's
//! background takes, on the inertial residual, the velocity through the same filter
//! as a regressor of each channel beside the told wrench (`glr`): a slope of the
//! disturbance against the velocity, fitted per window. The velocity is the one the
//! drift is evaluated at (body frame).

use model::{Vector4, Vehicle};

use super::glr::Filter3;
use super::inertial_noise::InertialNoise;

/// What the IMU says at a step, for the detector's inertial residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Earth-frame acceleration `[north, east, down]` (m/s^2); `None` when the sample
    /// clipped or the attitude is not aligned.
    pub accel: Option<[f64; 3]>,
    /// Earth-frame rates `[n_dot, e_dot, z_dot (m/s), psi_dot (rad/s)]`, the
    /// navigator's (the heading rate from the bias-corrected gyro).
    pub rates: Vector4,
}

/// Time constant (s) with which the residual's velocity follows the navigator's.
///
/// The drift `n` is evaluated at a velocity integrated from the same accelerometer
/// and pulled toward the navigator's rates with this time constant. The navigator's
/// velocity steps at each fusion (a pressure at 50 Hz moves the depth rate by a few
/// mm/s, and the heave drag of the paper's vehicle changes by 570 N per m/s at 0.3
/// m/s); the integrated one is smooth, so what the pull leaves is absorbed by the
/// test's polynomial background, and after a fault it follows the true velocity at
/// once.
pub const VELOCITY_TIME: f64 = 1.0;

/// The inertial residual's state: `F_w[d]` per channel, earth frame.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Residual {
    /// `F_w[d]` per channel (m/s^2, rad/s^2).
    filters: [Filter3; 4],
    /// The last yaw rate (rad/s) and the last raw `d`; `None` before the first sample.
    last: Option<(f64, Vector4)>,
    /// The velocity the drift is evaluated at: the accelerometer's integral pulled
    /// toward the navigator's rates (m/s; the heading rate is the gyro's, rad/s).
    velocity: Vector4,
    /// The raw `d`'s noise (`inertial_noise`).
    pub(super) noise: InertialNoise,
}

impl Residual {
    /// The velocity the drift is evaluated at (earth frame, m/s and rad/s).
    pub(super) fn velocity(&self) -> Vector4 {
        self.velocity
    }

    /// Forgets everything: the next sample starts the filter at rest.
    pub(super) fn reset(&mut self) {
        *self = Residual::default();
    }

    /// Takes the sample `s` of a step `dt` (s) long at heading `psi` (rad), with `u`
    /// the healthy thrusters' earth-frame acceleration (m/s^2, rad/s^2) and filter pole
    /// `a = exp(-w dt)`; returns `F_w[d]` (m/s^2, rad/s^2). The noise is averaged
    /// over `noise_time` (s).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn push(
        &mut self,
        vehicle: &Vehicle,
        s: &Inertial,
        psi: f64,
        u: &Vector4,
        dt: f64,
        a: f64,
        noise_time: f64,
    ) -> Vector4 {
        let r = s.rates[3];
        let d = match (s.accel, self.last) {
            (Some(acc), Some((r0, _))) if dt > 0.0 => {
                let measured = Vector4::new(acc[0], acc[1], acc[2], (r - r0) / dt);
                let pull = (dt / VELOCITY_TIME).min(1.0);
                self.velocity += measured * dt;
                self.velocity += (s.rates - self.velocity) * pull;
                self.velocity[3] = r;
                let d = measured - vehicle.earth_drift(psi, &self.velocity) - u;
                self.noise.push(&d, dt, noise_time);
                d
            }
            // No acceleration (clipped), or no yaw rate to differentiate yet.
            (_, Some((_, d0))) => {
                self.velocity = s.rates;
                self.noise.skip();
                d0
            }
            (_, None) => {
                self.velocity = s.rates;
                self.noise.skip();
                let d = match s.accel {
                    Some(acc) => {
                        let measured = Vector4::new(acc[0], acc[1], acc[2], 0.0);
                        let mut d = measured - vehicle.earth_drift(psi, &s.rates) - u;
                        d[3] = 0.0;
                        d
                    }
                    None => Vector4::zeros(),
                };
                self.filters = std::array::from_fn(|c| Filter3::steady(d[c]));
                d
            }
        };
        self.last = Some((r, d));
        Vector4::from_fn(|c, _| self.filters[c].push(d[c], a))
    }
}

impl super::Detector {
    /// The thrusters at a limit in the allocation just made (bit mask), for the
    /// samples that follow.
    pub fn saturated(&mut self, mask: u8) {
        self.saturated_now = mask;
    }

    /// On the inertial residual, whether a thruster was at a limit before the
    /// earliest onset the test considers: the window is then not tested. While a
    /// thruster is at its limit the vehicle's velocity leaves what the loop holds, and
    /// the drag's reaction over that range of velocity is more than the slope the
    /// background fits (see the module header); on the inertial residual's low noise
    /// floor it shows. A fault that drives other thrusters to their limits is still
    /// tested: its window's part before the onset had none. The pose's residual is
    /// tested as before.
    pub(super) fn baseline_saturated(&self) -> bool {
        let (first, _) = self.onsets();
        self.inertial_in_use && (0..=first).any(|j| self.saturation[self.at(j)] != 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit point mass (no damping, no restoring force).
    fn vehicle() -> Vehicle {
        Vehicle {
            inertia: Vector4::repeat(1.0),
            linear: Vector4::zeros(),
            quadratic: Vector4::zeros(),
            weight_minus_buoyancy: 0.0,
        }
    }

    /// At rest with no thrust and a constant specific force, the residual is that
    /// force's acceleration, and a step of it is followed as `w^3 / (s + w)^3`.
    #[test]
    fn follows_a_step_through_the_observer_filter() {
        let v = vehicle();
        let mut r = Residual::default();
        let (dt, w): (f64, f64) = (0.004, 30.0);
        let a = (-w * dt).exp();
        let still = Inertial {
            accel: Some([0.1, 0.0, 0.0]),
            rates: Vector4::zeros(),
        };
        let mut out = Vector4::zeros();
        for _ in 0..10 {
            out = r.push(&v, &still, 0.0, &Vector4::zeros(), dt, a, 1.0);
        }
        assert!((out[0] - 0.1).abs() < 1e-12 && out[3].abs() < 1e-12);
        let stepped = Inertial {
            accel: Some([0.6, 0.0, 0.0]),
            ..still
        };
        // 0.1 s after a step: 1 - e^-x (1 + x + x^2/2) at x = w t = 3 is 0.577.
        for _ in 0..25 {
            out = r.push(&v, &stepped, 0.0, &Vector4::zeros(), dt, a, 1.0);
        }
        let frac = (out[0] - 0.1) / 0.5;
        assert!((frac - 0.577).abs() < 0.02, "{frac}");
    }

    /// A clipped sample repeats the last disturbance; the yaw channel is the yaw rate's
    /// difference.
    #[test]
    fn clipped_samples_hold_and_yaw_differentiates() {
        let v = vehicle();
        let mut r = Residual::default();
        let s = |acc: Option<[f64; 3]>, yaw_rate| Inertial {
            accel: acc,
            rates: Vector4::new(0.0, 0.0, 0.0, yaw_rate),
        };
        let u = Vector4::zeros();
        r.push(&v, &s(Some([0.2, 0.0, 0.0]), 0.0), 0.0, &u, 0.01, 0.0, 1.0);
        let held = r.push(&v, &s(None, 0.0), 0.0, &u, 0.01, 0.0, 1.0);
        assert!((held[0] - 0.2).abs() < 1e-12);
        r.push(&v, &s(Some([0.2, 0.0, 0.0]), 0.01), 0.0, &u, 0.01, 0.0, 1.0);
        let d = r.last.expect("pushed").1;
        assert!((d[3] - 1.0).abs() < 1e-9, "{}", d[3]);
    }
}
