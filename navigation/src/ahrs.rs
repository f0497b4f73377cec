//! Attitude and heading from gyro, accelerometer and magnetometer: a complementary
//! filter of Mahony's kind on the unit quaternion body -> NED, with the heading
//! correction decoupled from tilt (the magnetometer only turns the estimate about the
//! earth's vertical, so a magnetic disturbance cannot tilt it) and gyro bias estimated
//! by the integral terms. A 2x2 covariance of the heading loop's error [heading, yaw
//! bias] is propagated with the loop's own linear error dynamics, so the heading
//! 1-sigma is honest: it grows while the magnetometer is refused or missing.
//! Equations: `docs/navigation.md`, "Attitude".

use nalgebra::{Matrix2, UnitQuaternion, Vector3};

use crate::config::{AhrsConfig, Environment};
use crate::gate::{Streak, cap_covariance};
use crate::quality::{Reason, Verdict};

/// Largest heading variance kept (rad^2): beyond this the heading is simply unknown.
const MAX_HEADING_VAR: f64 = 10.0;

/// Longest interval one magnetometer sample's heading correction stands for (s).
const MAX_MAG_INTERVAL: f64 = 0.1;

/// Smallest horizontal field that gives a heading (gauss).
const MIN_HORIZONTAL_FIELD: f64 = 0.02;

/// Two DVL velocities further apart than this (s) are not differenced for the tilt.
const MAX_AIDING_INTERVAL: f64 = 1.0;

/// A velocity-aided tilt error is applied for at most this long after it was
/// measured (s); then the accelerometer alone corrects the tilt again.
const MAX_AIDING_AGE: f64 = 0.5;

/// The velocity-aided tilt (ArduPilot's DCM drift correction, `AP_AHRS_DCM::
/// drift_correction`, with the DVL for the GPS): between two DVL velocities the mean
/// earth-frame specific force must equal the velocity's change per second minus
/// gravity, whatever the vehicle did in between; what it misses is a tilt error.
#[derive(Debug, Clone, Copy, Default)]
struct Aiding {
    /// Earth-frame specific force integrated since the last velocity (m/s).
    f_sum: Vector3<f64>,
    /// ... over this long (s).
    f_dt: f64,
    /// The last velocity (its time, s; earth frame, m/s).
    last: Option<(f64, Vector3<f64>)>,
    /// The last tilt error measured (earth frame, the axis-angle of the measured down
    /// onto the estimated one, rad), and the time since it was (s).
    held: Option<(Vector3<f64>, f64)>,
}

/// The attitude filter.
#[derive(Debug, Clone)]
pub(crate) struct Ahrs {
    cfg: AhrsConfig,
    env: Environment,
    q: UnitQuaternion<f64>,
    bias: Vector3<f64>,
    aligned: bool,
    /// Covariance of [heading error (rad), yaw gyro bias error (rad/s)].
    p: Matrix2<f64>,
    /// Bias-corrected body rate (rad/s).
    rate: Vector3<f64>,
    /// Last integration step (s).
    dt: f64,
    /// Time since the last magnetometer sample (s), at most `MAX_MAG_INTERVAL`.
    since_mag: f64,
    /// Tilt variance per axis (rad^2): the alignment's, decaying with the tilt loop.
    tilt_var: f64,
    streak: Streak,
    aiding: Aiding,
    /// Last normalized heading innovation squared.
    pub(crate) last_nis: Option<f64>,
    /// Last heading innovation, magnetometer minus estimate (rad).
    pub(crate) last_innovation: f64,
}

/// Earth-frame down axis.
fn down() -> Vector3<f64> {
    Vector3::z()
}

impl Ahrs {
    pub(crate) fn new(cfg: &AhrsConfig, env: &Environment) -> Self {
        Ahrs {
            cfg: *cfg,
            env: *env,
            q: UnitQuaternion::identity(),
            bias: Vector3::zeros(),
            aligned: false,
            p: Matrix2::zeros(),
            rate: Vector3::zeros(),
            dt: 0.0,
            since_mag: 0.0,
            tilt_var: 0.0,
            streak: Streak::default(),
            aiding: Aiding::default(),
            last_nis: None,
            last_innovation: 0.0,
        }
    }

    pub(crate) fn aligned(&self) -> bool {
        self.aligned
    }

    /// Body -> NED rotation.
    pub(crate) fn rotation(&self) -> &UnitQuaternion<f64> {
        &self.q
    }

    /// (roll, pitch, yaw) (rad), yaw in (-pi, pi].
    pub(crate) fn euler(&self) -> (f64, f64, f64) {
        self.q.euler_angles()
    }

    /// Bias-corrected body rate (rad/s).
    pub(crate) fn body_rate(&self) -> Vector3<f64> {
        self.rate
    }

    pub(crate) fn bias(&self) -> Vector3<f64> {
        self.bias
    }

    /// Heading rate psi_dot (rad/s) from the Euler kinematics of the body rate.
    pub(crate) fn yaw_rate(&self) -> f64 {
        let (roll, pitch, _) = self.euler();
        (self.rate.y * roll.sin() + self.rate.z * roll.cos()) / pitch.cos().max(0.1)
    }

    /// Tilt variance per axis (rad^2): `(accel_tolerance / g)^2` at alignment, times
    /// `(1 - kp dt)^2` per corrected step, plus the gyro's white noise. Only its
    /// decay after the alignment matters (the horizontal filter's process noise).
    pub(crate) fn tilt_var(&self) -> f64 {
        self.tilt_var
    }

    /// Heading 1-sigma (rad).
    pub(crate) fn heading_sigma(&self) -> f64 {
        self.p[(0, 0)].max(0.0).sqrt()
    }

    /// Yaw-rate 1-sigma (rad/s): one sample's gyro noise and the bias uncertainty.
    pub(crate) fn yaw_rate_sigma(&self) -> f64 {
        let cfg = &self.cfg;
        let white = if self.dt > 0.0 {
            cfg.gyro_noise * cfg.gyro_noise / self.dt
        } else {
            0.0
        };
        (white + self.p[(1, 1)].max(0.0)).sqrt()
    }

    /// Initializes roll and pitch from the specific force and yaw from the
    /// tilt-compensated field. False when the sample cannot align (not at rest
    /// enough, or no horizontal field).
    fn align(&mut self, f: &Vector3<f64>, m: &Vector3<f64>) -> bool {
        let (cfg, env) = (self.cfg, self.env);
        if (f.norm() - env.gravity).abs() > cfg.accel_tolerance {
            return false;
        }
        let roll = (-f.y).atan2(-f.z);
        let pitch = f.x.atan2(f.y.hypot(f.z));
        let tilt = UnitQuaternion::from_euler_angles(roll, pitch, 0.0);
        let m_e = tilt * m;
        let h = m_e.x.hypot(m_e.y);
        if h < MIN_HORIZONTAL_FIELD {
            return false;
        }
        let yaw = model::wrap_angle(env.magnetic_declination - m_e.y.atan2(m_e.x));
        self.q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let s = cfg.mag_noise / h;
        self.p = Matrix2::new(s * s, 0.0, 0.0, cfg.gyro_bias_sigma * cfg.gyro_bias_sigma);
        // Aligned on a specific force within the tolerance of g: the vehicle may have
        // been accelerating by that much.
        self.tilt_var = (cfg.accel_tolerance / env.gravity).powi(2);
        self.aligned = true;
        true
    }

    /// A DVL velocity `v_body` (m/s, body frame) valid at `t` (s), or `None`: no
    /// bottom lock. With the previous one at most `MAX_AIDING_INTERVAL` before, it
    /// measures the tilt error ([`Aiding`]): `g_e = (v_e - v_e0) / dt - mean(R f)`
    /// should be `g` straight down. A difference whose `|g_e|` is off `g` by more than
    /// `accel_tolerance` is a bad velocity and is not used.
    pub(crate) fn velocity(&mut self, t: f64, v_body: Option<&Vector3<f64>>) {
        let a = &mut self.aiding;
        let Some(v_body) = v_body.filter(|_| self.aligned) else {
            *a = Aiding {
                held: a.held,
                ..Aiding::default()
            };
            return;
        };
        let v_e = self.q * v_body;
        if let Some((t0, v0)) = a.last {
            let dt = t - t0;
            if dt > 0.0 && dt <= MAX_AIDING_INTERVAL && a.f_dt > 0.5 * dt {
                let g_e = (v_e - v0) / dt - a.f_sum / a.f_dt;
                let n = g_e.norm();
                if (n - self.env.gravity).abs() <= self.cfg.accel_tolerance {
                    a.held = Some(((g_e / n).cross(&down()), 0.0));
                }
            }
        }
        a.last = Some((t, v_e));
        a.f_sum = Vector3::zeros();
        a.f_dt = 0.0;
    }

    /// One IMU step of `dt` seconds. `mag` is the field when the sample's
    /// magnetometer part passed its range checks; `vel` the horizontal velocity in
    /// the level frame (m/s): when no DVL velocity measured the tilt lately, its
    /// centripetal part is removed from the specific force before this sample
    /// corrects the tilt. Returns the
    /// magnetometer verdict (`None`: no magnetometer in the sample) and whether this
    /// step aligned the filter.
    pub(crate) fn step(
        &mut self,
        dt: f64,
        gyro: &Vector3<f64>,
        accel: &Vector3<f64>,
        mag: Option<&Vector3<f64>>,
        vel: [f64; 2],
        clipped: bool,
    ) -> (Option<Verdict>, bool) {
        let (cfg, env) = (self.cfg, self.env);
        if !self.aligned {
            let aligned = match mag {
                Some(m) => self.align(accel, m),
                None => false,
            };
            self.rate = gyro - self.bias;
            return (aligned.then_some(Verdict::Accepted), aligned);
        }
        self.dt = dt;
        self.since_mag = (self.since_mag + dt).min(MAX_MAG_INTERVAL);
        let omega = gyro - self.bias;
        self.rate = omega;
        let down_pred = self.q.inverse() * down();

        // Tilt: the measured down direction against the predicted one; from the DVL's
        // velocity change while one was measured lately, else from this sample.
        let aiding = &mut self.aiding;
        if clipped {
            // The interval's integral is wrong: the next DVL velocity starts a new one.
            aiding.last = None;
        } else if aiding.last.is_some() {
            aiding.f_sum += (self.q * accel) * dt;
            aiding.f_dt += dt;
        }
        let held = match &mut aiding.held {
            Some((e, age)) if *age <= MAX_AIDING_AGE => {
                *age += dt;
                Some(self.q.inverse() * *e)
            }
            _ => None,
        };
        let mut sigma_tilt = Vector3::zeros();
        let decay = if let Some(e) = held.filter(|_| cfg.velocity_aided) {
            sigma_tilt = e;
            (1.0 - cfg.tilt_kp * dt).max(0.0)
        } else {
            let v_body = Vector3::new(vel[0], vel[1], 0.0);
            let gravity_part = accel - omega.cross(&v_body);
            let g_norm = gravity_part.norm();
            if !clipped && (g_norm - env.gravity).abs() <= cfg.accel_tolerance {
                let down_meas = -gravity_part / g_norm;
                sigma_tilt = down_meas.cross(&down_pred);
                (1.0 - cfg.tilt_kp * dt).max(0.0)
            } else {
                1.0
            }
        };
        self.tilt_var = (decay * decay * self.tilt_var + cfg.gyro_noise.powi(2) * dt).min(1.0);

        // Heading: tilt-compensated magnetometer against the estimate.
        let mut verdict = None;
        let mut heading_gain = (0.0, 0.0);
        let mut e_psi = 0.0;
        if let Some(m) = mag {
            let m_e = self.q * m;
            let h = m_e.x.hypot(m_e.y);
            if h < MIN_HORIZONTAL_FIELD {
                verdict = Some(Verdict::Refused(Reason::OutOfRange));
            } else {
                let e = model::wrap_angle(env.magnetic_declination - m_e.y.atan2(m_e.x));
                let r = (cfg.mag_noise / h).powi(2);
                let nis = e * e / (self.p[(0, 0)] + r);
                self.last_nis = Some(nis);
                self.last_innovation = e;
                let chi2 = cfg.mag_gate_sigmas * cfg.mag_gate_sigmas;
                if nis <= chi2 {
                    self.streak.clear();
                    e_psi = e;
                    // The gains are per second of magnetometer data: a sample stands
                    // for the interval since the previous one, so the loop is the same
                    // whatever the magnetometer's rate against the IMU's.
                    let scale = if dt > 0.0 { self.since_mag / dt } else { 1.0 };
                    heading_gain = (cfg.heading_kp * scale, cfg.heading_ki * scale);
                    verdict = Some(Verdict::Accepted);
                } else if self.streak.refuse([e, 0.0], r, chi2, cfg.mag_reacquire) {
                    // Re-acquire: turn about the earth's vertical onto the field.
                    self.q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), e) * self.q;
                    self.p[(0, 0)] = r;
                    self.p[(0, 1)] = 0.0;
                    self.p[(1, 0)] = 0.0;
                    verdict = Some(Verdict::Reacquired);
                } else {
                    verdict = Some(Verdict::Refused(Reason::Innovation));
                }
            }
        }
        if mag.is_some() {
            self.since_mag = 0.0;
        }
        let sigma_heading = down_pred * e_psi;

        let corrected = omega + sigma_tilt * cfg.tilt_kp + sigma_heading * heading_gain.0;
        self.bias -= (sigma_tilt * cfg.tilt_ki + sigma_heading * heading_gain.1) * dt;
        self.q *= UnitQuaternion::from_scaled_axis(corrected * dt);
        self.q.renormalize_fast();

        self.propagate_heading_covariance(dt, heading_gain, mag);
        (verdict, false)
    }

    /// `P <- A P A^T + Q` for the heading loop's error `[e, eps_b]`:
    /// `e' = (1 - kp dt) e - dt eps_b + dt n_g + kp dt n_m`,
    /// `eps_b' = ki dt e + eps_b - ki dt n_m - dt w_b`.
    fn propagate_heading_covariance(
        &mut self,
        dt: f64,
        (kp, ki): (f64, f64),
        mag: Option<&Vector3<f64>>,
    ) {
        let cfg = &self.cfg;
        let a = Matrix2::new(1.0 - kp * dt, -dt, ki * dt, 1.0);
        let r = match mag {
            Some(m) if kp > 0.0 => {
                let m_e = self.q * m;
                (cfg.mag_noise / m_e.x.hypot(m_e.y).max(MIN_HORIZONTAL_FIELD)).powi(2)
            }
            _ => 0.0,
        };
        let g = cfg.gyro_noise * cfg.gyro_noise * dt;
        let w = cfg.gyro_bias_walk * cfg.gyro_bias_walk * dt;
        let q = Matrix2::new(
            g + (kp * dt).powi(2) * r,
            -(kp * dt) * (ki * dt) * r,
            -(kp * dt) * (ki * dt) * r,
            (ki * dt).powi(2) * r + w,
        );
        self.p = a * self.p * a.transpose() + q;
        self.p = (self.p + self.p.transpose()) * 0.5;
        cap_covariance(&mut self.p, MAX_HEADING_VAR);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A static vehicle tilted 5 deg in roll and -3 deg in pitch, heading 40 deg,
    /// gyro biased: the filter aligns, then holds attitude and learns the bias.
    #[test]
    fn static_tilt_converges_and_learns_bias() {
        let cfg = AhrsConfig::default();
        let env = Environment::default();
        let (roll, pitch, yaw) = (5f64.to_radians(), -3f64.to_radians(), 40f64.to_radians());
        let r = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let f = r.inverse() * Vector3::new(0.0, 0.0, -env.gravity);
        let m = r.inverse() * Vector3::new(0.2, 0.0, 0.4);
        let bias = Vector3::new(0.01, -0.008, 0.005);
        let mut a = Ahrs::new(&cfg, &env);
        let dt = 0.004;
        for _ in 0..(250 * 120) {
            a.step(dt, &bias, &f, Some(&m), [0.0, 0.0], false);
        }
        let (er, ep, ey) = a.euler();
        assert!((er - roll).abs() < 1e-3, "roll {er}");
        assert!((ep - pitch).abs() < 1e-3, "pitch {ep}");
        assert!(model::wrap_angle(ey - yaw).abs() < 1e-3, "yaw {ey}");
        assert!((a.bias() - bias).norm() < 1e-4, "bias {:?}", a.bias());
        assert!(a.heading_sigma() < 0.01);
    }

    /// Without the magnetometer the heading covariance grows; with it, it settles.
    #[test]
    fn heading_sigma_grows_without_magnetometer() {
        let cfg = AhrsConfig::default();
        let env = Environment::default();
        let f = Vector3::new(0.0, 0.0, -env.gravity);
        let m = Vector3::new(0.2, 0.0, 0.4);
        let mut a = Ahrs::new(&cfg, &env);
        for _ in 0..2500 {
            a.step(0.004, &Vector3::zeros(), &f, Some(&m), [0.0, 0.0], false);
        }
        let settled = a.heading_sigma();
        for _ in 0..2500 {
            a.step(0.004, &Vector3::zeros(), &f, None, [0.0, 0.0], false);
        }
        assert!(
            a.heading_sigma() > 2.0 * settled,
            "{} vs {settled}",
            a.heading_sigma()
        );
    }
}
