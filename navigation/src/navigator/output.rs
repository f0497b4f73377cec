//! The estimate at any `now`: each filter's state extrapolated from its last input
//! (by at most `limits.max_extrapolation`), with 1-sigma values, and the health flags.

use model::Vector4;

use super::Navigator;
use crate::quality::{Health, Verdict};

/// Variance reported for a quantity nothing has measured yet (m^2): 1 km 1-sigma.
const UNKNOWN_VAR: f64 = 1e6;

/// The pose estimate at one instant, in the model's frames (NED, body
/// forward-starboard-down) and order (x = north, y = east, z = depth, psi).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The instant (s): the `now` asked for, clamped to [last IMU sample, last IMU
    /// sample + `max_extrapolation`].
    pub t: f64,
    /// `[north (m), east (m), depth (m), psi (rad, (-pi, pi])]`.
    pub eta: Vector4,
    /// 1-sigma of `eta` (m, m, m, rad).
    pub eta_sigma: Vector4,
    /// Earth-frame rates `[n_dot, e_dot, z_dot (m/s), psi_dot (rad/s)]`.
    pub eta_dot: Vector4,
    /// 1-sigma of `eta_dot`.
    pub eta_dot_sigma: Vector4,
    /// Body velocity `[u, v (m/s, heading frame), w (m/s, the depth rate of the level
    /// vehicle), r (rad/s, bias-corrected gyro)]`.
    pub nu: Vector4,
    /// Roll and pitch (rad), for information: the model is 4-DOF.
    pub roll: f64,
    /// Pitch (rad).
    pub pitch: f64,
    /// The last IMU sample's acceleration in the earth frame `[north, east, down]`
    /// (m/s^2): its specific force turned by the attitude, gravity added. `None`
    /// before the attitude is aligned and for a sample that clipped. The fault
    /// detector's residual is built from it (`control::fdi::Inertial`): unlike the
    /// fused pose it does not step at a fusion.
    pub accel: Option<[f64; 3]>,
    /// Health flags at `t`.
    pub health: Health,
}

/// How fusions moved the estimate at one instant: a fix, a DVL velocity or a pressure
/// fused corrects the estimate's past, so its step now is a correction, not motion.
/// Earth frame, north, east and depth; the heading is left out (the attitude filter
/// corrects it through its rates, never by a step at a fusion). The shape
/// `control::ControlLoop::correct` takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correction {
    /// Position change `[dn, de, dz, 0]` (m).
    pub d_pos: Vector4,
    /// Rate change `[dn_dot, de_dot, dz_dot, 0]` (m/s).
    pub d_vel: Vector4,
}

impl Estimate {
    /// How the estimate moved from `self` to `later`, the same instant before and
    /// after a fusion.
    pub fn change(&self, later: &Estimate) -> Correction {
        let d = |a: &Vector4, b: &Vector4| Vector4::new(b[0] - a[0], b[1] - a[1], b[2] - a[2], 0.0);
        Correction {
            d_pos: d(&self.eta, &later.eta),
            d_vel: d(&self.eta_dot, &later.eta_dot),
        }
    }
}

impl Navigator {
    /// The sum of the corrections fused since the last call (fixes, DVL velocities,
    /// pressures), for the loop's observer before its next step.
    pub fn take_correction(&mut self) -> Option<Correction> {
        self.correction.take()
    }

    /// The correction of the last sample fused, whether taken or not.
    pub fn last_correction(&self) -> Option<Correction> {
        self.last_correction
    }

    /// After a sample's verdict `v` at `now`: fused, its change of the estimate since
    /// `before` is added to the corrections not taken yet. Returns `v`.
    pub(super) fn fused(&mut self, before: &Estimate, now: f64, v: Verdict) -> Verdict {
        if matches!(v, Verdict::Accepted | Verdict::Reacquired) {
            let c = before.change(&self.estimate(now));
            self.last_correction = Some(c);
            self.correction = Some(match self.correction {
                Some(p) => Correction {
                    d_pos: p.d_pos + c.d_pos,
                    d_vel: p.d_vel + c.d_vel,
                },
                None => c,
            });
        }
        v
    }

    /// The estimate at `now` (s). Always finite.
    pub fn estimate(&self, now: f64) -> Estimate {
        let lim = self.cfg.limits;
        let t_ref = self.t_imu.unwrap_or(0.0);
        let t = if now.is_finite() {
            now.clamp(t_ref, t_ref + lim.max_extrapolation)
        } else {
            t_ref
        };
        let ext = t - t_ref;

        let (roll, pitch, yaw) = self.ahrs.euler();
        let (psi, psi_var, r, r_sigma) = if self.ahrs.aligned() {
            let r = self.ahrs.yaw_rate();
            let rs = self.ahrs.yaw_rate_sigma();
            let var = self.ahrs.heading_sigma().powi(2) + (rs * ext).powi(2);
            (model::wrap_angle(yaw + r * ext), var, r, rs)
        } else {
            (0.0, UNKNOWN_VAR, 0.0, UNKNOWN_VAR.sqrt())
        };

        let (x, p) = self.horizontal.at(t, psi);
        let (s, c) = psi.sin_cos();
        let (puu, puv, pvv) = (p[(2, 2)], p[(2, 3)], p[(3, 3)]);
        let var_nd = c * c * puu - 2.0 * c * s * puv + s * s * pvv;
        let var_ed = s * s * puu + 2.0 * c * s * puv + c * c * pvv;

        let (z, w, var_z, var_w) = if self.depth.initialized() {
            self.depth
                .at((t - self.depth.time()).max(0.0), &self.cfg.depth)
        } else {
            (0.0, 0.0, UNKNOWN_VAR, UNKNOWN_VAR)
        };

        let sd = |v: f64| v.max(0.0).sqrt();
        let eta_sigma = Vector4::new(sd(p[(0, 0)]), sd(p[(1, 1)]), sd(var_z), sd(psi_var));
        // Ages from the real `now` (the extrapolation stops, time does not).
        let health = self.health_with(if now.is_finite() { now } else { t }, &eta_sigma);
        let body_r = self.ahrs.body_rate().z;
        Estimate {
            t,
            eta: Vector4::new(x[0], x[1], z, psi),
            eta_sigma,
            eta_dot: Vector4::new(c * x[2] - s * x[3], s * x[2] + c * x[3], w, r),
            eta_dot_sigma: Vector4::new(sd(var_nd), sd(var_ed), sd(var_w), r_sigma),
            nu: Vector4::new(x[2], x[3], w, body_r),
            roll,
            pitch,
            accel: self.accel,
            health,
        }
    }

    /// The health flags at `now` (s).
    pub fn health(&self, now: f64) -> Health {
        self.estimate(now).health
    }

    fn health_with(&self, t: f64, sigma: &Vector4) -> Health {
        let h = &self.cfg.health;
        let recent = |last: Option<f64>, timeout: f64| last.is_some_and(|l| t - l <= timeout);
        Health {
            attitude_ok: self.ahrs.aligned()
                && recent(self.t_imu, h.imu_timeout)
                && sigma[3] <= h.heading_sigma,
            depth_ok: self.depth.initialized()
                && !self.depth.stuck
                && recent(self.t_pressure, h.pressure_timeout)
                && sigma[2] <= h.depth_sigma,
            // The position is only propagated while the IMU runs.
            position_ok: self.position_initialized
                && self.horizontal.started()
                && recent(self.t_imu, h.imu_timeout)
                && sigma[0].max(sigma[1]) <= h.position_sigma,
            velocity_ok: recent(self.t_dvl, h.dvl_timeout),
            dead_reckoning: !recent(self.t_fix, h.dead_reckoning_after),
        }
    }
}
