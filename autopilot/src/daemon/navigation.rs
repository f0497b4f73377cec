//! [`Navigation`]: the control-loop side of the autopilot: the control loop (observer,
//! law, fault detector, probe, allocation), the measurement gate, the latest
//! measurement's times, the control period, the estimate-convergence check, the last
//! outputs, and the bookkeeping of refused measurements.
//!
//! * Vehicle time is the time of the latest measurement that reached the loop (accepted,
//!   or replaced by the estimate's prediction) on the gate's time base (s); 0 before the
//!   first one.
//! * Not in lockstep, the loop steps at most once per control period (vehicle time);
//!   the measurements in between only update the observer. In lockstep every
//!   measurement is a step.
//! * The estimate is converged once every accepted measurement for `ARM_CONV_TIME` (s)
//!   was within `ARM_MAX_INNOV` (m, rad) of it; a refused or distant one starts over.
//! * The wrench limits (`Navigation::axis_limits`) follow the allocation: after a
//!   fault declaration, a fault reset and new detector settings.
//! * A refused measurement is counted; a STATUSTEXT about it is due at most once per
//!   [`REPORT_EVERY`] seconds of vehicle time.

use std::time::Duration;

use model::{Frame, Vector4, Vector6, wrap_angle};

use control::control_loop::{Detection, Manual};
use control::fdi::Diagnosis;
use control::gate::{Gate, GateCounts, GateSettings, Verdict};
use control::{ControlLoop, ControllerSpec, Estimate, Output, StepError};
use guidance::Reference;

use super::io::{Actuation, Measurement};
use super::limits::axis_limits;
use super::params::FdiSettings;

/// Fewest seconds of vehicle time between two STATUSTEXTs about refused measurements.
pub const REPORT_EVERY: f64 = 5.0;

/// How long a refusal clears the sensor-health bit (s of vehicle time).
pub const UNHEALTHY_FOR: f64 = 1.0;

/// The latest measurement that reached the loop.
#[derive(Debug, Clone, Copy)]
struct Last {
    /// Loop time (s): the measurement's time on the gate's time base.
    t: f64,
    /// The measurement's own stamp (us), echoed to the plant.
    time_usec: u64,
    /// Wall time it arrived (since start).
    wall: Duration,
}

/// The control-loop side (see the module header).
#[derive(Debug)]
pub struct Navigation {
    /// Observer, law, fault detector, probe and allocation.
    control: ControlLoop,
    /// Measurement integrity (time and innovation checks).
    gate: Gate,
    /// Thrust (N) to command (-1..1) and back.
    frame: Frame,
    /// Every measurement is answered and stepped.
    lockstep: bool,
    /// Achievable body wrench per axis: (most negative, most positive) (N, N m).
    axis_limits: [(f64, f64); 4],
    last: Option<Last>,
    /// Vehicle time (s) of the next control step when not in lockstep.
    next_control_t: f64,
    /// Vehicle time (s) since which the estimate has matched the measurements.
    converged_since: Option<f64>,
    last_act: Option<Actuation>,
    /// Body wrench of the last step (N, N m).
    last_wrench: Vector4,
    last_out: Option<Output>,
    /// Vehicle time (s) of the last STATUSTEXT about a refused measurement.
    refusal_reported: Option<f64>,
    /// Measurements the decoder refused (bad frame, not finite).
    bad_measurements: u64,
}

impl Navigation {
    /// The loop `control` on `frame`, behind a gate with `gate` settings, no measurement
    /// yet.
    pub(super) fn new(
        control: ControlLoop,
        gate: GateSettings,
        frame: Frame,
        lockstep: bool,
    ) -> Self {
        Navigation {
            axis_limits: axis_limits(control.allocator()),
            control,
            gate: Gate::new(gate),
            frame,
            lockstep,
            last: None,
            next_control_t: 0.0,
            converged_since: None,
            last_act: None,
            last_wrench: Vector4::zeros(),
            last_out: None,
            refusal_reported: None,
            bad_measurements: 0,
        }
    }

    /// Vehicle time (s) of the latest measurement (0 before the first).
    pub(super) fn vehicle_time(&self) -> f64 {
        self.last.map_or(0.0, |l| l.t)
    }

    /// The latest measurement's own stamp (us; 0 before the first).
    pub(super) fn time_usec(&self) -> u64 {
        self.last.map_or(0, |l| l.time_usec)
    }

    /// Whether a measurement reached the loop since start (or the last restart).
    pub(super) fn has_measurement(&self) -> bool {
        self.last.is_some()
    }

    /// Wall time at which the plant link is lost without a new measurement, `timeout`
    /// (s) after the latest one.
    pub(super) fn plant_deadline(&self, timeout: f64) -> Option<Duration> {
        self.last.map(|l| l.wall + Duration::from_secs_f64(timeout))
    }

    /// The observer's current estimate.
    pub(super) fn estimate(&self) -> &Estimate {
        self.control.estimate()
    }

    /// Whether the observer has started (its bandwidth is no longer zero).
    pub(super) fn estimate_started(&self) -> bool {
        self.control.estimate().bandwidth != Vector4::zeros()
    }

    /// Whether every part of the estimate is finite.
    pub(super) fn estimate_finite(&self) -> bool {
        let e = self.control.estimate();
        [e.pos, e.vel, e.disturbance, e.bandwidth]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
    }

    /// The controller's output of the last step (the estimate alone when disarmed).
    pub(super) fn last_output(&self) -> Option<Output> {
        self.last_out
    }

    /// The body wrench of the last step (N, N m).
    pub(super) fn last_wrench(&self) -> Vector4 {
        self.last_wrench
    }

    /// The thruster commands of the last answer (-1..1).
    pub(super) fn last_commands(&self) -> [f64; 6] {
        self.last_act.map_or([0.0; 6], |a| a.commands)
    }

    /// The thrust of each thruster for the last answer (N).
    pub(super) fn last_thrust(&self) -> Vector6 {
        let c = self.last_commands();
        Vector6::from_fn(|k, _| self.frame.thrust_of_command(k, c[k]))
    }

    /// Achievable body wrench per axis: (most negative, most positive) (N, N m).
    pub(super) fn axis_limits(&self) -> [(f64, f64); 4] {
        self.axis_limits
    }

    /// What the gate did so far.
    pub(super) fn gate_counts(&self) -> GateCounts {
        self.gate.counts()
    }

    /// Whether the sensor counts as healthy: a measurement came and none was refused for
    /// [`UNHEALTHY_FOR`].
    pub(super) fn sensor_healthy(&self) -> bool {
        self.last.is_some() && self.gate.healthy(UNHEALTHY_FOR)
    }

    /// Whether a thruster is believed faulty.
    pub(super) fn fault_active(&self) -> bool {
        self.control.fault_active()
    }

    /// The effectiveness believed for each thruster (0..1).
    pub(super) fn effectiveness(&self) -> Vector6 {
        self.control.effectiveness()
    }

    /// Measurements refused so far: by the gate (time or value) and by the decoder.
    pub(super) fn rejected(&self) -> u64 {
        let c = self.gate.counts();
        c.refused_time + c.refused_value + self.bad_measurements
    }

    /// Measurements the decoder refused so far.
    pub(super) fn bad_measurements(&self) -> u64 {
        self.bad_measurements
    }

    /// Counts a measurement the decoder refused.
    pub(super) fn count_bad_measurement(&mut self) {
        self.bad_measurements += 1;
    }

    /// Whether a STATUSTEXT about a refusal is due now: `Some(n)` with the refusals so
    /// far, at most once per [`REPORT_EVERY`] seconds of gate time (or when that time
    /// went back).
    pub(super) fn refusal_report_due(&mut self) -> Option<u64> {
        let t = self.gate.time();
        let due = self
            .refusal_reported
            .is_none_or(|at| t - at >= REPORT_EVERY || t < at);
        due.then(|| {
            self.refusal_reported = Some(t);
            self.rejected()
        })
    }

    /// The gate's verdict on `m`, with the measurement (m, rad) it judged: the yaw is
    /// unwrapped to within pi of the estimate's once a measurement has come.
    pub(super) fn check(&mut self, m: &Measurement) -> (Verdict, Vector4) {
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
        (verdict, measured)
    }

    /// The measurement (m, rad) the observer expects `dt` (s) after its last update.
    pub(super) fn predicted(&self, dt: f64) -> Vector4 {
        self.control.predicted(dt)
    }

    /// A measurement the gate held still shows the plant link alive at wall time `now`.
    pub(super) fn held(&mut self, now: Duration) {
        if let Some(l) = &mut self.last {
            l.wall = now;
        }
    }

    /// A measurement reaches the loop at vehicle time `t` (s), `dt` (s) after the
    /// previous one, stamped `time_usec`, at wall time `now`. Returns the interval the
    /// observer integrates over: `dt`, or 1 ms before the observer has started or when
    /// `dt` is not positive.
    pub(super) fn arrived(&mut self, t: f64, dt: f64, time_usec: u64, now: Duration) -> f64 {
        self.last = Some(Last {
            t,
            time_usec,
            wall: now,
        });
        if !self.estimate_started() || dt <= 0.0 {
            1e-3
        } else {
            dt
        }
    }

    /// Whether the measurement at vehicle time `t` (s) is a control step (always in
    /// lockstep); when it is, the next one is due one `period` (s) later.
    pub(super) fn control_due(&mut self, t: f64, period: f64) -> bool {
        if !(self.lockstep || t + 1e-9 >= self.next_control_t) {
            return false;
        }
        self.next_control_t = if self.next_control_t + period > t {
            self.next_control_t + period
        } else {
            t + period
        };
        true
    }

    /// The IMU's sample for the next step or observation (the fault detector's
    /// inertial residual).
    pub(super) fn sense(&mut self, s: &control::fdi::Inertial) {
        self.control.sense(s);
    }

    /// Between two control steps: the observer takes in `y` (m, rad), `dt` (s) after the
    /// previous measurement, the applied force kept.
    pub(super) fn observe_held(&mut self, y: &Vector4, dt: f64) {
        let _ = self.control.observe_held(y, dt);
    }

    /// A step with the thrusters off: the observer and the detector take in `y` (m,
    /// rad) at `t` (s); returns the estimate (the default one when refused).
    pub(super) fn observe(&mut self, t: f64, y: &Vector4, dt: f64) -> Estimate {
        let est = self.control.observe(t, y, dt).unwrap_or_default();
        self.last_out = Some(Output {
            estimate: est,
            ..Default::default()
        });
        self.last_wrench = Vector4::zeros();
        est
    }

    /// One control step at `t` (s) towards the reference `r`: the thruster commands for
    /// the latest measurement, armed.
    pub(super) fn step(
        &mut self,
        t: f64,
        y: &Vector4,
        r: &Reference,
        dt: f64,
        manual: &Manual,
    ) -> Result<Actuation, StepError> {
        let a = self.control.step(t, y, r, dt, manual)?;
        self.last_wrench = a.achieved;
        self.last_out = Some(a.output);
        Ok(Actuation {
            time_usec: self.time_usec(),
            commands: std::array::from_fn(|k| self.frame.command_of_thrust(k, a.thrust[k])),
            armed: true,
            lockstep: self.lockstep,
        })
    }

    /// Zero thrust, disarmed, for the latest measurement.
    pub(super) fn disarmed(&self) -> Actuation {
        Actuation {
            time_usec: self.time_usec(),
            commands: [0.0; 6],
            armed: false,
            lockstep: self.lockstep,
        }
    }

    /// The answer sent to the plant for the latest measurement.
    pub(super) fn answered(&mut self, act: Actuation) {
        self.last_act = Some(act);
    }

    /// The previous answer, for a measurement the gate found a repeat of.
    pub(super) fn last_answer(&self) -> Option<Actuation> {
        self.last_act
    }

    /// The answer to a measurement that changes nothing: the previous thrust, for the
    /// new stamp `time_usec` (lockstep needs an answer to every measurement; none
    /// otherwise).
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

    /// Tracks the convergence of the estimate on the measurement `y` (m, rad) at `t`
    /// (s): an `accepted` one within `max_innovation` (m, rad) keeps it, any other
    /// starts it over.
    pub(super) fn track_convergence(
        &mut self,
        t: f64,
        y: &Vector4,
        accepted: bool,
        max_innovation: f64,
    ) {
        if !accepted {
            self.converged_since = None;
            return;
        }
        let mut e = y - self.control.estimate().pos;
        e[3] = wrap_angle(e[3]);
        if e.amax() <= max_innovation {
            self.converged_since.get_or_insert(t);
        } else {
            self.converged_since = None;
        }
    }

    /// Whether the estimate has been converged for `converge_time` (s) of vehicle time.
    pub(super) fn estimate_converged(&self, converge_time: f64) -> bool {
        match (self.converged_since, self.last) {
            (Some(since), Some(l)) => l.t - since >= converge_time,
            _ => false,
        }
    }

    /// Forgets the estimate, the gate's time base and everything derived from them
    /// (the last answer and output, the convergence); the next measurement starts them
    /// again.
    pub(super) fn forget_estimate(&mut self) {
        self.control.reset();
        self.gate.restart();
        self.last_act = None;
        self.last_out = None;
        self.converged_since = None;
    }

    /// [`Navigation::forget_estimate`], and the latest measurement and the control
    /// period too: as at start.
    pub(super) fn restart(&mut self) {
        self.forget_estimate();
        self.last = None;
        self.next_control_t = 0.0;
    }

    /// The plant link is lost: no answer to hold, no convergence.
    pub(super) fn plant_lost(&mut self) {
        self.converged_since = None;
        self.last_act = None;
    }

    /// The navigator corrected its estimate's past (a delayed fix): the observer takes
    /// the correction as one of its state ([`control::ControlLoop::correct`]), and the
    /// last output follows.
    pub(super) fn correct(&mut self, d_pos: &Vector4, d_vel: &Vector4) {
        self.control.correct(d_pos, d_vel);
        if let Some(out) = &mut self.last_out {
            out.estimate.pos += d_pos;
            out.estimate.vel += d_vel;
        }
    }

    /// The sensor's frame moved for good by `d` (m, rad) at `t` (s): the estimate and
    /// the last output follow.
    pub(super) fn shift(&mut self, t: f64, d: &Vector4) {
        self.control.shift(t, d);
        if let Some(out) = &mut self.last_out {
            out.estimate.pos += d;
        }
    }

    /// Restarts the law (estimate kept) and the detector's window from `t` (s).
    pub(super) fn restart_law(&mut self, t: f64) {
        self.control.restart_law(t);
    }

    /// New gains or scheme, and new gate settings.
    pub(super) fn retune(&mut self, spec: &ControllerSpec, gate: GateSettings) {
        self.control.retune(spec);
        self.gate.set_settings(gate);
    }

    /// The detector's settings (FD_*) into the loop; the wrench limits follow the
    /// allocation.
    pub(super) fn set_detection(&mut self, s: &FdiSettings) {
        let detection = Detection {
            enabled: s.enabled,
            reallocate: s.reallocate,
        };
        if self.control.set_detection(detection, s.threshold, s.probe) {
            self.axis_limits = axis_limits(self.control.allocator());
        }
    }

    /// Every thruster healthy again; the wrench limits follow the allocation.
    pub(super) fn reset_faults(&mut self) {
        if self.control.reset_faults() {
            self.axis_limits = axis_limits(self.control.allocator());
        }
    }

    /// The detector's next declaration; the wrench limits follow the allocation.
    pub(super) fn poll_fault(&mut self) -> Option<Diagnosis> {
        let d = self.control.poll_event()?;
        self.axis_limits = axis_limits(self.control.allocator());
        Some(d)
    }
}
