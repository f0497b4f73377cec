//! The `handle_*` entry points: each checks its sample (finite, in range, in time
//! order for its kind, not in the future, not too old), then fuses it or says why
//! not. A refused sample changes nothing but the counters (and, for a gated one, the
//! re-acquisition streak).

use nalgebra::Vector3;

use super::{CLIPPED_ACCEL_NOISE, Navigator};
use crate::config::FixTiming;
use crate::gate::finite;
use crate::horizontal::FixGate;
use crate::quality::{Event, Kind, Reason, Verdict};
use crate::sample::{Dvl, Fix, Imu, Pressure};

impl Navigator {
    /// One IMU sample: attitude, then the depth and horizontal propagation.
    pub fn handle_imu(&mut self, s: &Imu, now: f64) -> Verdict {
        let l = self.cfg.limits;
        // A refused sample leaves no acceleration behind.
        self.accel = None;
        let values = [
            s.gyro[0], s.gyro[1], s.gyro[2], s.accel[0], s.accel[1], s.accel[2],
        ];
        if let Err(r) = self.check_time_and_values(Kind::Imu, s.t, now, &values, l.imu_max_age) {
            return self.record(Kind::Imu, Verdict::Refused(r));
        }
        if s.gyro.iter().any(|g| g.abs() > l.max_rate)
            || s.accel.iter().any(|a| a.abs() > l.max_accel)
        {
            return self.record(Kind::Imu, Verdict::Refused(Reason::OutOfRange));
        }
        let mag = match s.mag {
            None => None,
            Some(m) if !finite(&m) => {
                self.record(Kind::Mag, Verdict::Refused(Reason::NotFinite));
                None
            }
            Some(m) => {
                let m = Vector3::from(m);
                let [lo, hi] = self.cfg.ahrs.mag_norm;
                if (lo..=hi).contains(&m.norm()) {
                    Some(m)
                } else {
                    self.record(Kind::Mag, Verdict::Refused(Reason::OutOfRange));
                    None
                }
            }
        };
        let dt = self.t_imu.map_or(0.0, |t0| (s.t - t0).min(l.imu_max_gap));
        let gyro = Vector3::from(s.gyro);
        let accel = Vector3::from(s.accel);
        let vel = self.horizontal.velocity();
        let clipped = s.accel.iter().any(|a| a.abs() >= l.accel_clip);
        if clipped {
            self.counters.clipped += 1;
        }
        // Per-sample variance (sigma dt)^2 as a density over the interval.
        let clip_q = if clipped {
            CLIPPED_ACCEL_NOISE * CLIPPED_ACCEL_NOISE * dt
        } else {
            0.0
        };
        let (mag_verdict, aligned_now) =
            self.ahrs
                .step(dt, &gyro, &accel, mag.as_ref(), vel, clipped);
        if let Some(v) = mag_verdict {
            self.record(Kind::Mag, v);
            if v == Verdict::Reacquired {
                let jump = [self.ahrs.last_innovation, 0.0];
                self.push_event(Event::Reacquired {
                    kind: Kind::Mag,
                    jump,
                });
            }
        }
        let (_, _, psi) = self.ahrs.euler();
        if aligned_now {
            self.push_event(Event::Aligned);
            self.horizontal.start(s.t, psi);
            self.psi_prev = psi;
        }
        let (a_down, a_ne) = if self.ahrs.aligned() {
            let f = self.ahrs.rotation() * accel;
            (f.z + self.cfg.environment.gravity, [f.x, f.y])
        } else {
            (0.0, [0.0; 2])
        };
        self.accel = (self.ahrs.aligned() && !clipped).then_some([a_ne[0], a_ne[1], a_down]);
        self.depth
            .predict(s.t, a_down, clip_q, l.imu_max_gap, &self.cfg.depth);
        if self.horizontal.started() {
            let mid = self.psi_prev + model::wrap_angle(psi - self.psi_prev) / 2.0;
            // The tilt's uncertainty as acceleration noise: g e, correlated over the
            // tilt loop's time constant (white-equivalent density 2 g^2 var tau).
            let g = self.cfg.environment.gravity;
            let tau = 1.0 / self.cfg.ahrs.tilt_kp.max(1.0);
            let mut qa = 2.0 * g * g * self.ahrs.tilt_var() * tau + clip_q;
            // The DVL silent: the accelerometer's bias integrates into the velocity,
            // b (t - t_dvl), whose variance grows at 2 b^2 (t - t_dvl).
            if let Some(t_dvl) = self.t_dvl {
                let since = s.t - t_dvl;
                if since > self.cfg.health.dvl_timeout {
                    let b = self.cfg.horizontal.accel_bias;
                    qa += 2.0 * b * b * since;
                }
            }
            self.horizontal
                .advance(s.t, [mid, psi], a_ne, qa, self.cfg.horizontal.period);
            self.psi_prev = psi;
        }
        self.t_imu = Some(s.t);
        self.last_t[Kind::Imu as usize] = s.t;
        self.record(Kind::Imu, Verdict::Accepted)
    }

    /// One pressure sample: depth `(p - p_atm) / (rho g)`, gated, stuck detection.
    /// Fused, its change of the estimate waits in [`Navigator::take_correction`].
    pub fn handle_pressure(&mut self, s: &Pressure, now: f64) -> Verdict {
        let before = self.estimate(now);
        let v = self.fuse_pressure(s, now);
        self.fused(&before, now, v)
    }

    fn fuse_pressure(&mut self, s: &Pressure, now: f64) -> Verdict {
        let d = self.cfg.depth;
        if let Err(r) = self.check_time_and_values(Kind::Pressure, s.t, now, &[s.pascal], d.max_age)
        {
            return self.record(Kind::Pressure, Verdict::Refused(r));
        }
        if !(d.pressure_range[0]..=d.pressure_range[1]).contains(&s.pascal) {
            return self.record(Kind::Pressure, Verdict::Refused(Reason::OutOfRange));
        }
        self.last_t[Kind::Pressure as usize] = s.t;
        let (stuck, onset) = self.depth.check_stuck(s.pascal, s.t, d.stuck_time);
        if onset {
            self.push_event(Event::PressureStuck);
        }
        if stuck {
            return self.record(Kind::Pressure, Verdict::Refused(Reason::Stuck));
        }
        let z = self.cfg.depth_of(s.pascal);
        let (accel, extra_q) = (self.depth.accel(), self.depth.extra_q());
        self.depth
            .predict(s.t, accel, extra_q, self.cfg.limits.imu_max_gap, &d);
        let (v, nu) = self.depth.update(z, &d);
        match v {
            Verdict::Accepted => self.t_pressure = Some(s.t),
            Verdict::Reacquired => {
                self.t_pressure = Some(s.t);
                self.push_event(Event::Reacquired {
                    kind: Kind::Pressure,
                    jump: [nu, 0.0],
                });
            }
            _ => {}
        }
        self.record(Kind::Pressure, v)
    }

    /// One DVL sample: the body velocity levelled and expressed in the heading frame,
    /// gated, fused at the current filter time. Fused, its change of the estimate waits
    /// in [`Navigator::take_correction`].
    pub fn handle_dvl(&mut self, s: &Dvl, now: f64) -> Verdict {
        let before = self.estimate(now);
        let v = self.fuse_dvl(s, now);
        self.fused(&before, now, v)
    }

    fn fuse_dvl(&mut self, s: &Dvl, now: f64) -> Verdict {
        let h = self.cfg.horizontal;
        let values = s.vel_body.unwrap_or([0.0; 3]);
        if let Err(r) = self.check_time_and_values(Kind::Dvl, s.t, now, &values, h.dvl_max_age) {
            return self.record(Kind::Dvl, Verdict::Refused(r));
        }
        if values.iter().any(|v| v.abs() > self.cfg.limits.max_speed) {
            return self.record(Kind::Dvl, Verdict::Refused(Reason::OutOfRange));
        }
        let Some(v) = s.vel_body else {
            self.last_t[Kind::Dvl as usize] = s.t;
            self.ahrs.velocity(s.t, None);
            return self.record(Kind::Dvl, Verdict::Lost);
        };
        if !self.horizontal.started() {
            return self.record(Kind::Dvl, Verdict::Refused(Reason::NotReady));
        }
        self.last_t[Kind::Dvl as usize] = s.t;
        let ve = self.ahrs.rotation() * Vector3::from(v);
        let (_, _, psi) = self.ahrs.euler();
        let (sn, cs) = psi.sin_cos();
        let z = [cs * ve.x + sn * ve.y, -sn * ve.x + cs * ve.y];
        // Every locked sample, accepted or not: the gate judges the horizontal filter's
        // state, not the DVL, and a tilt error is what makes that state drift.
        self.ahrs.velocity(s.t, Some(&Vector3::from(v)));
        let o = self.horizontal.dvl(
            z,
            h.dvl_sigma * h.dvl_sigma,
            h.dvl_gate_chi2,
            h.dvl_reacquire,
        );
        self.innovations.dvl = Some(o.nis);
        if matches!(o.verdict, Verdict::Accepted | Verdict::Reacquired) {
            self.t_dvl = Some(s.t);
        }
        if o.verdict == Verdict::Reacquired {
            self.push_event(Event::Reacquired {
                kind: Kind::Dvl,
                jump: o.nu,
            });
        }
        self.record(Kind::Dvl, o.verdict)
    }

    /// One position fix, fused at its time of validity (or at arrival, if so
    /// configured). Fixes must come in the order of their time of validity. Fused, its
    /// change of the estimate now waits in [`Navigator::take_correction`].
    pub fn handle_fix(&mut self, s: &Fix, now: f64) -> Verdict {
        let before = self.estimate(now);
        let v = self.fuse_fix(s, now);
        self.fused(&before, now, v)
    }

    fn fuse_fix(&mut self, s: &Fix, now: f64) -> Verdict {
        let h = self.cfg.horizontal;
        let l = self.cfg.limits;
        let values = [s.north, s.east, s.sigma];
        if let Err(r) =
            self.check_time_and_values(Kind::Fix, s.t_valid, now, &values, h.max_latency)
        {
            return self.record(Kind::Fix, Verdict::Refused(r));
        }
        let in_range = s.north.abs() <= l.max_range
            && s.east.abs() <= l.max_range
            && (l.fix_sigma[0]..=l.fix_sigma[1]).contains(&s.sigma);
        if !in_range {
            return self.record(Kind::Fix, Verdict::Refused(Reason::OutOfRange));
        }
        if !self.horizontal.started() {
            return self.record(Kind::Fix, Verdict::Refused(Reason::NotReady));
        }
        self.last_t[Kind::Fix as usize] = s.t_valid;
        let t = match h.fix_timing {
            FixTiming::AtValidity => s.t_valid,
            FixTiming::AtArrival => self.t_imu.unwrap_or(s.t_valid).max(s.t_valid),
        };
        // Until the position is initialized every fix waits for the next one to agree
        // with it (the re-acquisition rule with a run of two): the position starts
        // from the second, and one outlier cannot place it.
        let confirm = !self.position_initialized;
        let reacquire = if confirm { 2 } else { h.fix_reacquire };
        let (_, _, psi) = self.ahrs.euler();
        let var = s.sigma * s.sigma;
        let gate = FixGate {
            chi2: h.fix_gate_chi2,
            reacquire,
            confirm,
        };
        let o = match self.horizontal.fix(t, [s.north, s.east], var, psi, gate) {
            Ok(o) => o,
            Err(r) => return self.record(Kind::Fix, Verdict::Refused(r)),
        };
        self.innovations.fix = Some(o.nis);
        // The fix that initializes the position is fused, not re-acquired.
        let verdict = match o.verdict {
            Verdict::Reacquired if confirm => Verdict::Accepted,
            v => v,
        };
        if verdict == Verdict::Accepted || verdict == Verdict::Reacquired {
            self.t_fix = Some(s.t_valid);
            self.position_initialized = true;
        }
        if verdict == Verdict::Reacquired {
            self.push_event(Event::Reacquired {
                kind: Kind::Fix,
                jump: o.nu,
            });
        }
        self.record(Kind::Fix, verdict)
    }
}
