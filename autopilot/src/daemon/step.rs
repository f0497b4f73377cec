//! The control loop: a measurement in, the plant's controls out (the fast path).
//!
//! Disarmed (or with the plant link lost) the observer and the fault detector run with
//! the thrusters off and the reference rests at the estimate. Armed, each control step
//! checks the GUIDED setpoint stream, runs the mission in AUTO, the return in RTL or
//! the position target's leg in GUIDED, lets the sticks move the held axes' targets in
//! STABILIZE, ALT_HOLD and POSHOLD ([`super::pilot`]),
//! shapes the reference, replaces the axes the mode does not hold by the sticks'
//! wrench, and steps the loop.
//!
//! The measurement is the plant's ODOMETRY, or, flying on the sensor suite
//! ([`super::sensing`]), the navigator's fused estimate at each HIL_SENSOR tick: both
//! take the same path from the gate on ([`Autopilot::fly`]). A tick also gives the
//! fault detector the IMU's acceleration, its residual on the sensor suite.

use std::time::Duration;

use model::{Vector4, body_to_earth};

use control::control_loop::Manual;
use control::gate::Verdict;

use super::config::{DepthAction, NavAction};
use super::core::Autopilot;
use super::io::{Actuation, DvlInput, FixInput, Measurement, SensorTick, Severity};
use super::modes::FlightMode;
use super::pilot::PilotLimits;
use super::sensing::watch::Change;
use super::sensing::{Note, Tick};

/// The share of the achievable upward wrench SURFACE thrusts with while the depth is
/// lost (open loop: no depth to close the vertical axis on).
pub const SURFACE_THRUST: f64 = 0.5;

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
    ///
    /// An ODOMETRY is flown unless the loop flies on the fused estimate (`[sensing]
    /// source`); without a sensor suite it always is.
    pub fn handle_measurement_on(
        &mut self,
        m: &Measurement,
        now: Duration,
        clock: Clock,
    ) -> Option<Actuation> {
        if !self.sensing.odometry() {
            return None;
        }
        self.fly(m, now, clock)
    }

    /// A HIL_SENSOR from the plant, on the measurement clock: its IMU and pressure go
    /// to the navigator; flying on the fused estimate, it is the lockstep tick (see
    /// [`Autopilot::handle_sensor_tick_on`]).
    pub fn handle_sensor_tick(&mut self, s: &SensorTick, now: Duration) -> Option<Actuation> {
        self.handle_sensor_tick_on(s, now, Clock::Measurement)
    }

    /// A HIL_SENSOR, the control step decided by `clock` as for a measurement. Flying on
    /// the fused estimate, the loop steps on the navigator's estimate at the tick
    /// through [`Autopilot::fly`], as on an ODOMETRY; until the navigator is healthy, or
    /// for a tick whose stamp is refused, the held controls answer it (lockstep). Not
    /// answered while the source is being decided (`poll_plant` then has the answer) or
    /// when the loop flies ODOMETRY. No allocation.
    pub fn handle_sensor_tick_on(
        &mut self,
        s: &SensorTick,
        now: Duration,
        clock: Clock,
    ) -> Option<Actuation> {
        self.now = now;
        if self.sensing.flying() == super::sensing::Flying::Fused && self.failsafes.plant_heard() {
            self.restart_estimate();
            self.say(Severity::Notice, "Plant link recovered (disarmed)");
        }
        self.sensing
            .set_position_threshold(self.settings.failsafe.ekf_threshold);
        let tick = self.sensing.tick(s, now);
        self.take_correction();
        self.sensing_notes();
        self.navigation_failsafes();
        match tick {
            Tick::Fly(m) => {
                if let Some(imu) = self.sensing.inertial() {
                    self.nav.sense(&imu);
                }
                self.fly(&m, now, clock)
            }
            Tick::Hold => {
                self.nav.held(now);
                self.nav.hold_answer(s.time_usec)
            }
            Tick::Wait | Tick::Ignore => None,
        }
    }

    /// The answer to the tick stamped `time_usec` once the source is decided.
    pub(super) fn answer_tick(&mut self, time_usec: u64, now: Duration) -> Option<Actuation> {
        let tick = self.sensing.flight(time_usec);
        self.sensing_notes();
        self.navigation_failsafes();
        match tick {
            Tick::Fly(m) => {
                if let Some(imu) = self.sensing.inertial() {
                    self.nav.sense(&imu);
                }
                self.fly(&m, now, Clock::Measurement)
            }
            _ => self.nav.hold_answer(time_usec),
        }
    }

    /// A VISION_SPEED_ESTIMATE (the DVL) at wall time `now`.
    pub fn handle_dvl(&mut self, d: &DvlInput, now: Duration) {
        self.now = now;
        self.sensing.dvl(d);
        self.take_correction();
        self.sensing_notes();
    }

    /// A GPS_INPUT (an acoustic fix) at wall time `now`, placed about the origin.
    pub fn handle_fix(&mut self, f: &FixInput, now: Duration) {
        self.now = now;
        let origin = self.missions.origin();
        self.sensing.fix(f, origin);
        self.take_correction();
        self.sensing_notes();
    }

    /// The navigator's fusions since the last call corrected its estimate's past: the
    /// observer takes their sum as a correction of its state, when the loop flies the
    /// fused estimate and `[sensing] correct_observer` is on.
    fn take_correction(&mut self) {
        let c = self.sensing.take_correction();
        if let Some(c) = c.filter(|_| self.flies_sensor_ticks() && self.sensing.corrects_observer())
        {
            self.nav.correct(&c.d_pos, &c.d_vel);
        }
    }

    /// The sensing side's notes, as STATUSTEXTs.
    fn sensing_notes(&mut self) {
        while let Some(n) = self.sensing.poll_note() {
            let severity = match n {
                Note::Navigator(navigation::Event::Aligned) | Note::Fused | Note::Ready => {
                    Severity::Info
                }
                Note::Navigator(_) => Severity::Warning,
                Note::Watch(Change::DepthLost(_)) => Severity::Critical,
                Note::Watch(
                    Change::NoFix { .. } | Change::DvlLost | Change::PositionLost { .. },
                ) => Severity::Warning,
                Note::Watch(_) => Severity::Notice,
            };
            self.say(severity, n.text());
        }
    }

    /// The failsafes of the fused estimate, armed (`sensing::watch`; ArduSub's
    /// `failsafe_ekf_check` and `failsafe_sensors_check`): while the position is lost in
    /// a mode that needs one, FS_EKF_ACTION (ALT_HOLD, SURFACE or disarm); while the
    /// depth is lost in a mode that holds depth, FS_DEPTH_ACTION (SURFACE or disarm).
    /// Checked at every tick, so a mode entered while it lasts is left at once, said
    /// each time. Warn only (and disabled) keep the mode; the axes lost are not closed
    /// either way ([`Autopilot::control_step`]).
    fn navigation_failsafes(&mut self) {
        if !self.failsafes.armed() {
            return;
        }
        let axes = self.sensing.axes();
        let mode = self.mode();
        let t = self.vehicle_time();
        if !axes.position && mode.needs_position() {
            let (to, what) = match self.settings.failsafe.ekf_action {
                NavAction::Hold => (
                    Some(FlightMode::AltHold),
                    "ALT_HOLD (depth and heading held)",
                ),
                NavAction::Surface => (Some(FlightMode::Surface), "SURFACE"),
                NavAction::Disarm => (None, "disarmed"),
                NavAction::Warn | NavAction::Disabled => return self.depth_failsafe(t),
            };
            match to {
                Some(m) => self.enter_mode(m, t),
                None => {
                    self.failsafes.disarm();
                }
            }
            self.say(
                Severity::Critical,
                format!(
                    "Navigation failsafe: {} needs a position: {what}",
                    mode.name()
                ),
            );
        }
        self.depth_failsafe(t);
    }

    fn depth_failsafe(&mut self, t: f64) {
        let mode = self.mode();
        if self.sensing.axes().depth || !mode.holds_depth() || !self.failsafes.armed() {
            return;
        }
        let what = match self.settings.failsafe.depth_action {
            DepthAction::Surface if mode != FlightMode::Surface => {
                self.enter_mode(FlightMode::Surface, t);
                "SURFACE (thrust up, no depth control)"
            }
            DepthAction::Disarm => {
                self.failsafes.disarm();
                "disarmed"
            }
            _ => return,
        };
        self.say(
            Severity::Critical,
            format!("Depth failsafe: {} needs the depth: {what}", mode.name()),
        );
    }

    /// A measurement (ODOMETRY, or the fused estimate at a tick) through the gate and
    /// the loop.
    fn fly(&mut self, m: &Measurement, now: Duration, clock: Clock) -> Option<Actuation> {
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
    /// came back); the navigator starts over too.
    pub(super) fn restart_estimate(&mut self) {
        self.nav.restart();
        self.guidance.forget();
        self.sensing.restart();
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
        self.pilot_step(t, y[3], now);
        // Flying on the fused estimate, an axis whose estimate is lost is not closed.
        let axes = self.sensing.axes();
        let mut controlled = self.mode().controlled();
        controlled[0] &= axes.position;
        controlled[1] &= axes.position;
        controlled[2] &= axes.depth;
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
                let mut w = self.manual_wrench(now);
                if !axes.depth && self.mode() == FlightMode::Surface {
                    w[2] = SURFACE_THRUST * self.nav.axis_limits()[2].0.min(0.0);
                }
                body_to_earth(y[3], &w)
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

    /// STABILIZE, ALT_HOLD and POSHOLD at vehicle time `t` (s) and wall time `now`: the
    /// sticks (neutral after `MAN_TIMEOUT`) move the targets of the axes the mode holds
    /// (`FlightMode::piloted`) within the PILOT_* limits, the horizontal ones turned by
    /// the measured `heading` (rad); a depth limit they are stopped at is said once. The
    /// limits are converted from the parameters here, each step, so a PARAM_SET applies
    /// at once (a few multiplications, no allocation).
    pub(super) fn pilot_step(&mut self, t: f64, heading: f64, now: Duration) {
        let piloted = self.mode().piloted();
        if !piloted.contains(&true) {
            return;
        }
        let s = &self.settings;
        let limits = PilotLimits::new(&s.pilot, &s.reference, &s.limits);
        let timeout = s.manual.timeout;
        if let Some(limit) = self
            .guidance
            .pilot_step(t, now, timeout, piloted, heading, &limits)
        {
            self.say(Severity::Warning, limit.to_string());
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
