//! The daemon's logic, without sockets or clock (quinn-proto style).
//!
//! Inputs: [`Autopilot::handle_measurement`] (the fast path: returns the plant's controls
//! at once), `handle_gcs` (in `gcs.rs`), [`Autopilot::handle_timeout`]. Outputs:
//! [`Autopilot::poll_transmit`], [`Autopilot::poll_persist`], [`Autopilot::poll_timeout`].
//!
//! Two clocks come in as arguments. `now` is wall time since start (a `Duration`):
//! telemetry rates, the plant-link timeout and the GCS heartbeat timeout use it, because
//! a plant that stops sending freezes simulation time, and a GCS lives in wall time.
//! Vehicle time is the measurement's `time_usec` (the plant's simulation time in
//! lockstep, PX4's convention): the control law, the reference, the setpoint timeout and
//! the estimate-convergence check use it, so a dive's result does not depend on machine
//! speed.

use std::collections::{BTreeMap, VecDeque};
use std::time::Duration;

use guidance::Reference;
use mission::executor::Executor;
use mission::protocol::Protocol;
use mission::{Mission, Origin};
use model::{Frame, Vector4, Vector6, Vehicle};

use control::alloc::Allocator;
use control::control_loop::Detection;
use control::gate::Gate;
use control::{ControlLoop, Output};

use super::commands::CachedAck;
use super::config::{DaemonConfig, GcsAction};
use super::io::{Actuation, Dest, Out, Severity, Sticks, SystemState};
use super::modes::FlightMode;
use super::params::{Params, Settings};
use super::stats::LoopStats;
use super::statustext::TextBudget;
use super::telemetry::{Scheduler, Stream};
use guidance::shaper::{Limits, Shaper, Target};

#[derive(Debug, Clone, Copy)]
pub(super) struct Last {
    /// Loop time (s): the measurement's time on the gate's time base.
    pub t: f64,
    /// The measurement's own stamp (us), echoed to the plant.
    pub time_usec: u64,
    /// Wall time it arrived.
    pub wall: Duration,
}

/// Achievable body wrench per axis (most negative, most positive), one axis at a time.
pub(super) fn axis_limits(allocator: &Allocator) -> [(f64, f64); 4] {
    std::array::from_fn(|i| {
        let mut w = Vector4::zeros();
        w[i] = 1e9;
        let hi = allocator.allocate(&w).achieved[i];
        w[i] = -1e9;
        (allocator.allocate(&w).achieved[i], hi)
    })
}

/// The autopilot.
#[derive(Debug)]
pub struct Autopilot {
    pub(super) system_id: u8,
    pub(super) lockstep: bool,
    pub(super) params: Params,
    pub(super) settings: Settings,
    pub(super) frame: Frame,
    pub(super) vehicle: Vehicle,
    /// Observer, law, fault detector, probe and allocation.
    pub(super) control: ControlLoop,
    /// Achievable body wrench per axis: (most negative, most positive).
    pub(super) axis_limits: [(f64, f64); 4],
    pub(super) mode: FlightMode,
    pub(super) armed: bool,
    pub(super) shaper: Option<Shaper>,
    pub(super) last: Option<Last>,
    pub(super) plant_lost: bool,
    /// Measurement integrity (time and innovation checks).
    pub(super) gate: Gate,
    /// Vehicle time of the last STATUSTEXT about a refused measurement.
    pub(super) refusal_reported: Option<f64>,
    /// The last guard or the navigation failsafe tripped (EMERGENCY until armed).
    pub(super) emergency: bool,
    pub(super) converged_since: Option<f64>,
    pub(super) next_control_t: f64,
    pub(super) last_act: Option<Actuation>,
    pub(super) last_wrench: Vector4,
    pub(super) last_out: Option<Output>,
    pub(super) gcs_heartbeat: Option<Duration>,
    pub(super) gcs_failsafe: bool,
    pub(super) armed_at: Duration,
    pub(super) sticks: Sticks,
    pub(super) sticks_at: Option<Duration>,
    pub(super) setpoint_at: Option<f64>,
    pub(super) last_command: Option<CachedAck>,
    pub(super) telemetry: Scheduler,
    /// Loop timing (measured by the I/O layer, exported as telemetry).
    pub(super) stats: LoopStats,
    pub(super) outbox: VecDeque<(Dest, Out)>,
    pub(super) text_id: u16,
    /// Rate limit of low-severity STATUSTEXTs.
    pub(super) text_budget: TextBudget,
    /// Wall time of the latest input (s since start).
    pub(super) now: Duration,
    pub(super) persist: bool,
    /// Measurements refused (bad frame, not finite).
    pub bad_measurements: u64,
    pub(super) missions: Protocol,
    pub(super) exec: Option<Executor>,
    pub(super) origin: Option<Origin>,
    pub(super) mission_dirty: bool,
}

impl Autopilot {
    /// An autopilot for a validated configuration, disarmed, in MANUAL.
    pub fn new(cfg: &DaemonConfig, now: Duration) -> Self {
        let settings = Settings::from_config(cfg);
        let params = Params::new(&settings);
        let origin = cfg
            .file
            .mission
            .origin
            .map(|[lat, lon]| Origin { lat, lon });
        let missions = Protocol::new(
            Mission::default(),
            super::missions::upload_limits(&settings, origin),
        );
        let detection = Detection {
            enabled: settings.fdi.enabled,
            reallocate: settings.fdi.reallocate,
        };
        let control = ControlLoop::new(
            &settings.active_spec(),
            cfg.vehicle,
            &cfg.frame,
            Some((cfg.fdi, detection)),
        );
        let axis_limits = axis_limits(control.allocator());
        Autopilot {
            system_id: cfg.file.mavlink.system_id,
            lockstep: cfg.file.links.lockstep,
            control,
            params,
            settings,
            frame: cfg.frame.clone(),
            vehicle: cfg.vehicle,
            axis_limits,
            mode: FlightMode::Manual,
            armed: false,
            shaper: None,
            last: None,
            plant_lost: false,
            gate: Gate::new(cfg.file.navigation.gate()),
            refusal_reported: None,
            emergency: false,
            converged_since: None,
            next_control_t: 0.0,
            last_act: None,
            last_wrench: Vector4::zeros(),
            last_out: None,
            gcs_heartbeat: None,
            gcs_failsafe: false,
            armed_at: now,
            sticks: Sticks::default(),
            sticks_at: None,
            setpoint_at: None,
            last_command: None,
            telemetry: Scheduler::new(&cfg.file.telemetry, now),
            stats: LoopStats::default(),
            outbox: VecDeque::new(),
            text_id: 0,
            text_budget: TextBudget::default(),
            now,
            persist: false,
            bad_measurements: 0,
            missions,
            exec: None,
            origin,
            mission_dirty: false,
        }
    }

    /// The I/O layer's timing of one control step: `latency` from the measurement in
    /// to the controls out, `period` since the previous step when not in lockstep.
    pub fn handle_step_timing(&mut self, latency: Duration, period: Option<Duration>) {
        self.stats.latency.record(latency.as_secs_f64() * 1e6);
        self.stats.steps += 1;
        if let Some(p) = period {
            let nominal = 1.0 / self.settings.control_rate_hz;
            self.stats
                .jitter
                .record((p.as_secs_f64() - nominal).abs() * 1e6);
        }
    }

    /// The control loop's timing so far.
    pub fn loop_report(&self) -> super::stats::LoopReport {
        self.stats.report()
    }

    /// Current mode.
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// Armed.
    pub fn is_armed(&self) -> bool {
        self.armed
    }

    /// HEARTBEAT's system_status as things stand.
    pub fn state(&self) -> SystemState {
        if self.plant_lost || self.emergency {
            SystemState::Emergency
        } else if self.gcs_failsafe || self.fault_active() {
            SystemState::Critical
        } else if self.armed {
            SystemState::Active
        } else {
            SystemState::Standby
        }
    }

    /// Vehicle time (s) of the latest measurement.
    pub fn vehicle_time(&self) -> f64 {
        self.last.map_or(0.0, |l| l.t)
    }

    pub(super) fn t_ms(&self) -> u32 {
        (self.vehicle_time() * 1000.0) as u32
    }

    pub(super) fn limits(&self) -> Limits {
        let r = &self.settings.reference;
        Limits {
            bandwidth: r.bandwidth,
            speed: [
                r.max_speed_xy,
                r.max_speed_xy,
                r.max_speed_z,
                r.max_yaw_rate,
            ],
            accel: [
                r.max_accel_xy,
                r.max_accel_xy,
                r.max_accel_z,
                r.max_yaw_accel,
            ],
            jerk: [r.max_jerk, r.max_jerk, r.max_jerk, 2.0 * r.max_yaw_accel],
        }
    }

    /// Queues a STATUSTEXT for every ground station (and logs it).
    ///
    /// Below CRITICAL, texts are rate-limited ([`super::statustext`]): one that does not
    /// fit is only logged at debug level, and the next one that goes out is preceded by
    /// a NOTICE with the number suppressed.
    pub fn say(&mut self, severity: Severity, text: impl Into<String>) {
        let text = text.into();
        if !matches!(severity, Severity::Critical | Severity::Error) {
            match self.text_budget.admit(self.now) {
                None => {
                    tracing::debug!("{text} (suppressed)");
                    return;
                }
                Some(0) => {}
                Some(n) => self.send_text(Severity::Notice, format!("{n} messages suppressed")),
            }
        }
        match severity {
            Severity::Critical | Severity::Error => tracing::error!("{text}"),
            Severity::Warning => tracing::warn!("{text}"),
            _ => tracing::info!("{text}"),
        }
        self.send_text(severity, text);
    }

    fn send_text(&mut self, severity: Severity, text: String) {
        self.text_id = self.text_id.wrapping_add(1);
        self.send(
            Dest::AllGcs,
            Out::StatusText {
                severity,
                text,
                id: self.text_id,
            },
        );
    }

    pub(super) fn send(&mut self, dest: Dest, out: Out) {
        self.outbox.push_back((dest, out));
    }

    /// The next output for ground stations.
    pub fn poll_transmit(&mut self) -> Option<(Dest, Out)> {
        self.outbox.pop_front()
    }

    /// Parameter values to persist, when they changed since the last call.
    pub fn poll_persist(&mut self) -> Option<BTreeMap<String, f64>> {
        if !std::mem::take(&mut self.persist) {
            return None;
        }
        Some(
            (0..self.params.len())
                .map(|i| {
                    let d = self.params.def(i).expect("index in range");
                    (d.id.clone(), self.params.get(&self.settings, i))
                })
                .collect(),
        )
    }

    /// Applies persisted parameter values at start; returns the ids refused.
    pub fn load_params(&mut self, values: &BTreeMap<String, f64>) -> Vec<String> {
        let mut refused = Vec::new();
        for (id, v) in values {
            if self.params.set(&mut self.settings, id, *v, false).is_err() {
                refused.push(id.clone());
            }
        }
        self.apply_settings();
        refused
    }

    /// Re-derives everything that depends on the settings.
    pub(super) fn apply_settings(&mut self) {
        self.control.retune(&self.settings.active_spec());
        self.gate.set_settings(self.settings.gate);
        self.apply_detection();
        let limits = self.limits();
        if let Some(s) = &mut self.shaper {
            s.set_limits(limits);
        }
        let (m, p) = (self.mission_limits(), self.path_limits());
        self.missions.set_limits(m);
        if let Some(e) = &mut self.exec {
            e.set_limits(p);
        }
    }

    /// The earliest wall-time deadline for [`Autopilot::handle_timeout`].
    pub fn poll_timeout(&self) -> Option<Duration> {
        let plant = match self.last {
            Some(l) if !self.plant_lost => {
                Some(l.wall + Duration::from_secs_f64(self.settings.failsafe.plant_timeout))
            }
            _ => None,
        };
        [
            self.telemetry.next_deadline(),
            plant,
            self.gcs_deadline(),
            self.missions.poll_timeout(),
        ]
        .into_iter()
        .flatten()
        .min()
    }

    fn gcs_deadline(&self) -> Option<Duration> {
        let f = &self.settings.failsafe;
        (f.gcs_enable && self.armed && self.mode.needs_gcs() && !self.gcs_failsafe).then(|| {
            self.gcs_heartbeat
                .map_or(self.armed_at, |h| h.max(self.armed_at))
                + Duration::from_secs_f64(f.gcs_timeout)
        })
    }

    /// Timers: telemetry, plant-link loss, GCS heartbeat loss, mission transfers.
    pub fn handle_timeout(&mut self, now: Duration) {
        self.now = now;
        if self.missions.poll_timeout().is_some_and(|d| now >= d) {
            self.missions.handle_timeout(now);
            self.flush_missions();
        }
        if let Some(l) = self.last {
            if !self.plant_lost
                && now >= l.wall + Duration::from_secs_f64(self.settings.failsafe.plant_timeout)
            {
                self.plant_lost = true;
                self.armed = false;
                self.converged_since = None;
                self.last_act = None;
                self.say(
                    Severity::Critical,
                    "Plant link lost: thrusters off, disarmed",
                );
            }
        }
        if self.gcs_deadline().is_some_and(|d| now >= d) {
            self.gcs_failsafe = true;
            let action = self.settings.failsafe.gcs_action;
            let t = self.vehicle_time();
            match action {
                GcsAction::Surface => self.enter_mode(FlightMode::Surface, t),
                GcsAction::Poshold => self.enter_mode(FlightMode::PosHold, t),
                GcsAction::Disarm => self.armed = false,
            }
            self.say(
                Severity::Critical,
                format!(
                    "GCS heartbeat lost: failsafe {}",
                    match action {
                        GcsAction::Surface => "SURFACE",
                        GcsAction::Poshold => "POSHOLD",
                        GcsAction::Disarm => "DISARM",
                    }
                ),
            );
        }
        let due: Vec<Stream> = self.telemetry.due(now).collect();
        for s in due {
            self.stream(s);
        }
    }

    /// Whether the estimate passes the pre-arm check.
    pub fn estimate_converged(&self) -> bool {
        match (self.converged_since, self.last) {
            (Some(since), Some(l)) => l.t - since >= self.settings.arming.converge_time,
            _ => false,
        }
    }

    /// Enters `mode` at vehicle time t: the reference restarts from the estimate.
    pub(super) fn enter_mode(&mut self, mode: FlightMode, t: f64) {
        if let Some(out) = self.last_out {
            let est = out.estimate;
            let limits = self.limits();
            let shaper = self
                .shaper
                .get_or_insert_with(|| Shaper::new(limits, t, est.pos));
            shaper.start_from(t, &est.pos, &est.vel);
            if mode == FlightMode::Surface {
                shaper.set_target(2, t, Target::hold(0.0, t));
            }
        }
        let was = self.mode;
        if mode != was {
            self.say(Severity::Info, format!("Mode {}", mode.name()));
        }
        self.mode = mode;
        self.setpoint_at = None;
        if mode == FlightMode::Auto {
            self.resume_mission(t);
        } else if was == FlightMode::Auto {
            self.pause_mission();
        }
    }

    /// The current reference (for tests and diagnostics).
    pub fn debug_reference(&self) -> Reference {
        self.shaper
            .as_ref()
            .map_or_else(Reference::default, |s| *s.current())
    }

    /// The current estimate.
    pub fn estimate(&self) -> control::Estimate {
        *self.control.estimate()
    }

    /// What the measurement gate did so far.
    pub fn gate_counts(&self) -> control::gate::GateCounts {
        self.gate.counts()
    }

    /// Nominal thrust limits and wrench limits, for tests and reports.
    pub fn axis_limits(&self) -> [(f64, f64); 4] {
        self.axis_limits
    }

    /// The body wrench of the last step (N, N m).
    pub fn last_wrench(&self) -> Vector4 {
        self.last_wrench
    }

    /// The thrust of each thruster for the last step (N).
    pub fn last_thrust(&self) -> Vector6 {
        let c = self.last_commands();
        Vector6::from_fn(|k, _| self.frame.thrust_of_command(k, c[k]))
    }
}
