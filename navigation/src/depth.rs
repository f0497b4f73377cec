//! Depth: a 3-state Kalman filter on [z (m, down), w = z_dot (m/s), b (m/s^2)]
//! driven at the IMU rate by the earth-frame vertical specific force (gravity
//! removed) and corrected by the pressure depth `(p - p_atm) / (rho g)`:
//!
//! ```text
//! z' = z + w dt + (a - b) dt^2 / 2     w' = w + (a - b) dt     b' = b
//! Q  = q_a [[dt^3/3, dt^2/2, 0], [dt^2/2, dt, 0], [0, 0, 0]] + diag(0, 0, q_b dt)
//! ```
//!
//! The accelerometer carries the fast part (so the output does not lag a dive), the
//! pressure sensor the slow part and the accelerometer's bias `b`.

use nalgebra::{Matrix3, Vector3};

use crate::config::DepthConfig;
use crate::gate::{Streak, cap_covariance};
use crate::quality::{Reason, Verdict};

/// Largest variance kept per state.
const MAX_VAR: f64 = 1e8;

/// The depth filter.
#[derive(Debug, Clone)]
pub(crate) struct Depth {
    x: Vector3<f64>,
    p: Matrix3<f64>,
    /// Time of the state (s).
    t: f64,
    initialized: bool,
    /// Last vertical acceleration input (m/s^2, down).
    accel: f64,
    /// Extra acceleration noise density of the coming interval (m^2/s^3).
    extra_q: f64,
    streak: Streak,
    /// Last normalized innovation squared.
    pub(crate) last_nis: Option<f64>,
    /// Stuck detection: the last raw value, since when it repeats, and the flag.
    same_value: f64,
    same_since: f64,
    pub(crate) stuck: bool,
}

impl Depth {
    pub(crate) fn new() -> Self {
        Depth {
            x: Vector3::zeros(),
            p: Matrix3::zeros(),
            t: f64::NEG_INFINITY,
            initialized: false,
            accel: 0.0,
            extra_q: 0.0,
            streak: Streak::default(),
            last_nis: None,
            same_value: f64::NAN,
            same_since: 0.0,
            stuck: false,
        }
    }

    pub(crate) fn initialized(&self) -> bool {
        self.initialized
    }

    /// Time of the state (s).
    pub(crate) fn time(&self) -> f64 {
        self.t
    }

    /// (z, w) and their variances, extrapolated by `dt` seconds.
    pub(crate) fn at(&self, dt: f64, cfg: &DepthConfig) -> (f64, f64, f64, f64) {
        let (x, p) = self.predicted(dt, cfg);
        (x[0], x[1], p[(0, 0)], p[(1, 1)])
    }

    fn predicted(&self, dt: f64, cfg: &DepthConfig) -> (Vector3<f64>, Matrix3<f64>) {
        let a = self.accel;
        let x = Vector3::new(
            self.x[0] + self.x[1] * dt + (a - self.x[2]) * dt * dt / 2.0,
            self.x[1] + (a - self.x[2]) * dt,
            self.x[2],
        );
        let f = Matrix3::new(1.0, dt, -dt * dt / 2.0, 0.0, 1.0, -dt, 0.0, 0.0, 1.0);
        let qa = cfg.accel_noise * cfg.accel_noise + self.extra_q;
        let qb = cfg.accel_bias_walk * cfg.accel_bias_walk;
        let q = Matrix3::new(
            qa * dt.powi(3) / 3.0,
            qa * dt * dt / 2.0,
            0.0,
            qa * dt * dt / 2.0,
            qa * dt,
            0.0,
            0.0,
            0.0,
            qb * dt,
        );
        let mut p = f * self.p * f.transpose() + q;
        p = (p + p.transpose()) * 0.5;
        cap_covariance(&mut p, MAX_VAR);
        (x, p)
    }

    /// Propagates to `t` (s) with the vertical acceleration `accel` (m/s^2, down,
    /// gravity removed) from now on; `max_dt` bounds one step.
    pub(crate) fn predict(
        &mut self,
        t: f64,
        accel: f64,
        extra_q: f64,
        max_dt: f64,
        cfg: &DepthConfig,
    ) {
        if self.initialized && t > self.t {
            let dt = (t - self.t).min(max_dt);
            (self.x, self.p) = self.predicted(dt, cfg);
        }
        if t > self.t {
            self.t = t;
        }
        self.accel = accel;
        self.extra_q = extra_q;
    }

    /// Stuck detection on the raw value at `t`: true while the sensor repeats the
    /// very same value for `stuck_time` or longer. The second value is true when
    /// it has just become stuck.
    pub(crate) fn check_stuck(&mut self, pascal: f64, t: f64, stuck_time: f64) -> (bool, bool) {
        if pascal != self.same_value {
            self.same_value = pascal;
            self.same_since = t;
            self.stuck = false;
            return (false, false);
        }
        let was = self.stuck;
        self.stuck = stuck_time > 0.0 && t - self.same_since >= stuck_time;
        (self.stuck, self.stuck && !was)
    }

    /// The extra acceleration noise density in use (m^2/s^3).
    pub(crate) fn extra_q(&self) -> f64 {
        self.extra_q
    }

    /// The vertical acceleration input in use (m/s^2, down).
    pub(crate) fn accel(&self) -> f64 {
        self.accel
    }

    /// Fuses one pressure depth `z` (m) at the filter's time; returns the verdict and
    /// the innovation (m).
    pub(crate) fn update(&mut self, z: f64, cfg: &DepthConfig) -> (Verdict, f64) {
        let r = cfg.depth_noise * cfg.depth_noise;
        if !self.initialized {
            self.x = Vector3::new(z, 0.0, 0.0);
            self.p = Matrix3::from_diagonal(&Vector3::new(r, 0.25, 0.01));
            self.initialized = true;
            return (Verdict::Accepted, 0.0);
        }
        let nu = z - self.x[0];
        let s = self.p[(0, 0)] + r;
        let nis = nu * nu / s;
        self.last_nis = Some(nis);
        let chi2 = cfg.gate_sigmas * cfg.gate_sigmas;
        if nis > chi2 {
            if self.streak.refuse([nu, 0.0], r, chi2, cfg.reacquire) {
                self.x[0] = z;
                self.p[(0, 0)] = r;
                for i in 1..3 {
                    self.p[(0, i)] = 0.0;
                    self.p[(i, 0)] = 0.0;
                }
                return (Verdict::Reacquired, nu);
            }
            return (Verdict::Refused(Reason::Innovation), nu);
        }
        self.streak.clear();
        let k = self.p.column(0) / s;
        self.x += k * nu;
        // Joseph-free form, symmetrized: P - K H P with H = [1 0 0].
        let row = self.p.row(0).into_owned();
        self.p -= k * row;
        self.p = (self.p + self.p.transpose()) * 0.5;
        (Verdict::Accepted, nu)
    }
}
