//! The control loop: a measurement in, the plant's controls out (the fast path).

use std::time::Duration;

use guidance::Reference;
use model::{Vector4, body_to_earth, wrap_angle};

use control::Output;
use control::control_loop::Manual;

use control::gate::Verdict;

use super::core::{Autopilot, Last};
use super::io::{Actuation, Measurement, Severity};
use super::modes::FlightMode;
use guidance::shaper::{Shaper, Target};

impl Autopilot {
    /// The fast path: a measurement from the plant. Returns the controls to send back
    /// (every measurement in lockstep, every control period otherwise).
    ///
    /// The measurement goes through the gate (`control::gate`) first: a repeat is answered
    /// as before, one refused for its time changes nothing (the previous thrust is held),
    /// one refused for its value is replaced by the estimate's prediction. A position
    /// jump that persists shifts the estimate and holds where the vehicle is; refusals
    /// that last `NAV_TIMEOUT` lose navigation (thrusters off, disarmed, EMERGENCY).
    pub fn handle_measurement(&mut self, m: &Measurement, now: Duration) -> Option<Actuation> {
        self.now = now;
        if self.plant_lost {
            self.plant_lost = false;
            self.restart_estimate();
            self.say(Severity::Notice, "Plant link recovered (disarmed)");
        }
        let est_yaw = self.control.estimate().pos[3];
        let yaw = if self.last.is_some() {
            est_yaw + wrap_angle(m.yaw - est_yaw)
        } else {
            m.yaw
        };
        let measured = Vector4::new(m.pos[0], m.pos[1], m.pos[2], yaw);
        let control = &self.control;
        let verdict = self
            .gate
            .check(m.time_usec, &measured, |dt| control.predicted(dt));
        if matches!(
            verdict,
            Verdict::Predict { rebased: true, .. } | Verdict::Accept { rebased: true, .. }
        ) {
            self.say(Severity::Warning, "Sensor clock restarted: time re-based");
        }
        let (t, dt, y) = match verdict {
            Verdict::Repeat => return self.last_act,
            Verdict::Hold(why) => {
                self.refused(why);
                if let Some(l) = &mut self.last {
                    l.wall = now;
                }
                return self.hold_answer(m.time_usec);
            }
            Verdict::Lost(why) => {
                self.refused(why);
                self.navigation_lost(why);
                return self.hold_answer(m.time_usec);
            }
            Verdict::Predict { t, dt, why, .. } => {
                self.refused(why);
                (t, dt, self.control.predicted(dt))
            }
            Verdict::Accept { t, dt, shift, .. } => {
                if let Some(d) = shift {
                    self.position_jumped(t, &d);
                }
                (t, dt, measured)
            }
        };
        self.last = Some(Last {
            t,
            time_usec: m.time_usec,
            wall: now,
        });
        let dt = if self.control.estimate().bandwidth == Vector4::zeros() || dt <= 0.0 {
            1e-3
        } else {
            dt
        };
        let control_now = self.lockstep || t + 1e-9 >= self.next_control_t;
        if !control_now {
            let _ = self.control.observe_held(&y, dt);
            self.track_convergence(t, &y, matches!(verdict, Verdict::Accept { .. }));
            return None;
        }
        let period = 1.0 / self.settings.control_rate_hz;
        self.next_control_t = if self.next_control_t + period > t {
            self.next_control_t + period
        } else {
            t + period
        };
        let act = self.control_step(t, &y, dt, now);
        let act = self.guard(act);
        self.track_convergence(t, &y, matches!(verdict, Verdict::Accept { .. }));
        self.last_act = Some(act);
        Some(act)
    }

    /// The answer to a measurement that changes nothing: the previous thrust, for the
    /// new time stamp (lockstep needs an answer to every measurement).
    pub(super) fn hold_answer(&self, time_usec: u64) -> Option<Actuation> {
        if !self.lockstep {
            return None;
        }
        Some(match self.last_act {
            Some(a) => Actuation { time_usec, ..a },
            None => Actuation {
                time_usec,
                commands: [0.0; 6],
                armed: false,
                lockstep: true,
            },
        })
    }

    pub(super) fn restart_estimate(&mut self) {
        self.forget_estimate();
        self.last = None;
        self.next_control_t = 0.0;
    }

    /// Forgets the estimate, the gate's time base and everything derived from them; the
    /// next measurement starts them again.
    pub(super) fn forget_estimate(&mut self) {
        self.control.reset();
        self.gate.restart();
        self.shaper = None;
        self.last_act = None;
        self.last_out = None;
        self.converged_since = None;
    }

    pub(super) fn track_convergence(&mut self, t: f64, y: &Vector4, accepted: bool) {
        if !accepted {
            self.converged_since = None;
            return;
        }
        let est = self.control.estimate();
        let mut e = y - est.pos;
        e[3] = wrap_angle(e[3]);
        if e.amax() <= self.settings.arming.max_innovation {
            self.converged_since.get_or_insert(t);
        } else {
            self.converged_since = None;
        }
    }

    pub(super) fn control_step(
        &mut self,
        t: f64,
        y: &Vector4,
        dt: f64,
        now: Duration,
    ) -> Actuation {
        let time_usec = self.last.map_or(0, |l| l.time_usec);
        let disarmed = |lockstep| Actuation {
            time_usec,
            commands: [0.0; 6],
            armed: false,
            lockstep,
        };
        self.take_fault_reset();
        if !self.armed || self.plant_lost {
            let est = self.control.observe(t, y, dt).unwrap_or_default();
            self.report_faults();
            self.last_out = Some(Output {
                estimate: est,
                ..Default::default()
            });
            self.last_wrench = Vector4::zeros();
            if self.shaper.is_none() && self.control.estimate().bandwidth != Vector4::zeros() {
                self.shaper = Some(Shaper::new(self.limits(), t, est.pos));
            }
            if let Some(s) = &mut self.shaper {
                s.start_from(t, &est.pos, &Vector4::zeros());
            }
            return disarmed(self.lockstep);
        }
        self.check_setpoint_stream(t);
        if self.mode == FlightMode::Auto {
            self.mission_step(t);
        }
        let controlled = self.mode.controlled();
        let est = *self.control.estimate();
        let limits = self.limits();
        let shaper = self
            .shaper
            .get_or_insert_with(|| Shaper::new(limits, t, est.pos));
        let mut r: Reference = shaper.step(t);
        for i in 0..4 {
            if !controlled[i] {
                r.pos[i] = y[i];
                r.vel[i] = est.vel[i];
                r.acc[i] = 0.0;
            }
        }
        let manual = Manual {
            manual: controlled.map(|c| !c),
            force: if controlled.iter().all(|c| *c) {
                Vector4::zeros()
            } else {
                body_to_earth(y[3], &self.manual_wrench(now))
            },
        };
        let a = match self.control.step(t, y, &r, dt, &manual) {
            Ok(a) => a,
            Err(e) => {
                self.trip(format!("Control step refused: {e}"));
                return disarmed(self.lockstep);
            }
        };
        self.report_faults();
        self.last_wrench = a.achieved;
        self.last_out = Some(a.output);
        Actuation {
            time_usec,
            commands: std::array::from_fn(|k| self.frame.command_of_thrust(k, a.thrust[k])),
            armed: true,
            lockstep: self.lockstep,
        }
    }

    /// The body wrench the sticks ask for (neutral when stale).
    pub(super) fn manual_wrench(&self, now: Duration) -> Vector4 {
        let fresh = self
            .sticks_at
            .is_some_and(|at| now.saturating_sub(at).as_secs_f64() <= self.settings.manual.timeout);
        if !fresh {
            return Vector4::zeros();
        }
        let g = self.settings.manual.gain;
        let s = [self.sticks.x, self.sticks.y, self.sticks.z, self.sticks.r];
        Vector4::from_fn(|i, _| {
            let v = s[i].unwrap_or(0.0);
            let (lo, hi) = self.axis_limits[i];
            g * if v >= 0.0 { v * hi } else { -v * lo }
        })
    }

    pub(super) fn check_setpoint_stream(&mut self, t: f64) {
        if self.mode != FlightMode::Guided {
            return;
        }
        if let Some(at) = self.setpoint_at {
            if t - at > self.settings.setpoints.timeout {
                self.setpoint_at = None;
                if let Some(s) = &mut self.shaper {
                    let r = *s.current();
                    for i in 0..4 {
                        s.set_target(i, t, Target::hold(r.pos[i], t));
                    }
                }
                self.say(Severity::Warning, "Setpoint stream stale: holding position");
            }
        }
    }
}
