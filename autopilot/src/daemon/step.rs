//! The control loop: a measurement in, the plant's controls out (the fast path).
//!
//! Disarmed (or with the plant link lost) the observer and the fault detector run with
//! the thrusters off and the reference rests at the estimate. Armed, each control step
//! checks the GUIDED setpoint stream, runs the mission in AUTO, the return in RTL or
//! the position target's leg in GUIDED,
//! shapes the reference, replaces the axes the mode does not hold by the sticks'
//! wrench, and steps the loop.

use std::time::Duration;

use model::{Vector4, body_to_earth};

use control::control_loop::Manual;
use control::gate::Verdict;

use super::core::Autopilot;
use super::io::{Actuation, Measurement, Severity};
use super::modes::FlightMode;

/// Which clock makes a measurement a control step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clock {
    /// The measurement's own: every measurement in lockstep, otherwise the first one of
    /// each control period of vehicle time (the ones in between update the observer).
    Measurement,
    /// The caller's real-time deadlines, not come yet: the observer only.
    Between,
    /// The caller's real-time deadline: this measurement, the newest, is a step.
    Deadline,
}

impl Autopilot {
    /// The fast path: a measurement from the plant, on the measurement clock
    /// ([`Clock::Measurement`]). Returns the controls to send back (every measurement
    /// in lockstep, every control period otherwise).
    pub fn handle_measurement(&mut self, m: &Measurement, now: Duration) -> Option<Actuation> {
        self.handle_measurement_on(m, now, Clock::Measurement)
    }

    /// A measurement from the plant, the control step decided by `clock`. At a
    /// real-time deadline the measurements that came since the previous one go in with
    /// [`Clock::Between`], in order, the newest with [`Clock::Deadline`]: the observer
    /// uses every one, the law runs once. No allocation.
    ///
    /// The measurement goes through the gate (`control::gate`) first: a repeat is answered
    /// as before, one refused for its time changes nothing (the previous thrust is held),
    /// one refused for its value is replaced by the estimate's prediction. A position
    /// jump that persists shifts the estimate and holds where the vehicle is; refusals
    /// that last `NAV_TIMEOUT` lose navigation (thrusters off, disarmed, EMERGENCY).
    pub fn handle_measurement_on(
        &mut self,
        m: &Measurement,
        now: Duration,
        clock: Clock,
    ) -> Option<Actuation> {
        self.now = now;
        if self.failsafes.plant_heard() {
            self.restart_estimate();
            self.say(Severity::Notice, "Plant link recovered (disarmed)");
        }
        let (verdict, measured) = self.nav.check(m);
        if matches!(
            verdict,
            Verdict::Predict { rebased: true, .. } | Verdict::Accept { rebased: true, .. }
        ) {
            self.say(Severity::Warning, "Sensor clock restarted: time re-based");
        }
        let (t, dt, y) = match verdict {
            Verdict::Repeat => return self.nav.last_answer(),
            Verdict::Hold(why) => {
                self.refused(why);
                self.nav.held(now);
                return self.nav.hold_answer(m.time_usec);
            }
            Verdict::Lost(why) => {
                self.refused(why);
                self.navigation_lost(why);
                return self.nav.hold_answer(m.time_usec);
            }
            Verdict::Predict { t, dt, why, .. } => {
                self.refused(why);
                (t, dt, self.nav.predicted(dt))
            }
            Verdict::Accept { t, dt, shift, .. } => {
                if let Some(d) = shift {
                    self.position_jumped(t, &d);
                }
                (t, dt, measured)
            }
        };
        let dt = self.nav.arrived(t, dt, m.time_usec, now);
        let accepted = matches!(verdict, Verdict::Accept { .. });
        let due = match clock {
            Clock::Measurement => self.nav.control_due(t, 1.0 / self.settings.control_rate_hz),
            Clock::Between => false,
            Clock::Deadline => true,
        };
        if !due {
            self.nav.observe_held(&y, dt);
            self.nav
                .track_convergence(t, &y, accepted, self.settings.arming.max_innovation);
            return None;
        }
        let act = self.control_step(t, &y, dt, now);
        let act = self.guard(act);
        self.nav
            .track_convergence(t, &y, accepted, self.settings.arming.max_innovation);
        self.nav.answered(act);
        Some(act)
    }

    /// Forgets the estimate and the latest measurement, as at start (the plant link
    /// came back).
    pub(super) fn restart_estimate(&mut self) {
        self.nav.restart();
        self.guidance.forget();
    }

    /// Forgets the estimate, the gate's time base and everything derived from them (the
    /// reference too); the next measurement starts them again.
    pub(super) fn forget_estimate(&mut self) {
        self.nav.forget_estimate();
        self.guidance.forget();
    }

    /// One control step at vehicle time `t` (s) on the measurement `y` (m, rad), `dt`
    /// (s) after the previous one, at wall time `now`.
    pub(super) fn control_step(
        &mut self,
        t: f64,
        y: &Vector4,
        dt: f64,
        now: Duration,
    ) -> Actuation {
        self.take_fault_reset();
        if !self.failsafes.armed() || self.failsafes.plant_lost() {
            let est = self.nav.observe(t, y, dt);
            self.report_faults();
            let started = self.nav.estimate_started();
            self.guidance.rest_at(t, &est.pos, started);
            return self.nav.disarmed();
        }
        self.check_setpoint_stream(t);
        match self.mode() {
            FlightMode::Auto => self.mission_step(t),
            FlightMode::Rtl => self.rtl_step(t),
            FlightMode::Guided => self.guided_step(t),
            _ => {}
        }
        let controlled = self.mode().controlled();
        let est = *self.nav.estimate();
        let mut r = self.guidance.step(t, &est.pos);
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
        match self.nav.step(t, y, &r, dt, &manual) {
            Ok(act) => {
                self.report_faults();
                act
            }
            Err(e) => {
                self.trip(format!("Control step refused: {e}"));
                self.nav.disarmed()
            }
        }
    }

    /// The body wrench (N, N m) the sticks ask for at wall time `now` (neutral when
    /// stale).
    pub(super) fn manual_wrench(&self, now: Duration) -> Vector4 {
        let m = &self.settings.manual;
        self.guidance
            .manual_wrench(now, m.timeout, m.gain, &self.nav.axis_limits())
    }

    /// In GUIDED, at vehicle time `t` (s): a setpoint stream (velocities,
    /// accelerations, yaw rates) silent for `SP_TIMEOUT` holds the current reference; a
    /// position target needs no stream.
    pub(super) fn check_setpoint_stream(&mut self, t: f64) {
        if self.mode() != FlightMode::Guided {
            return;
        }
        if self
            .guidance
            .setpoint_stale(t, self.settings.setpoints.timeout)
        {
            self.say(Severity::Warning, "Setpoint stream stale: holding position");
        }
    }
}
