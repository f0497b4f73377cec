//! The daemon's logic, without sockets or clock (quinn-proto style): the [`Autopilot`],
//! a router over sub-states that each own their fields and keep their invariants.
//!
//! * [`Navigation`] (`navigation.rs`): the control loop, the measurement gate, the
//!   measurement times, the convergence check, the last outputs;
//! * [`Guidance`] (`targets.rs`): the reference shaper, the setpoint stream, the sticks;
//! * [`Failsafes`] (`failsafe.rs`): armed, EMERGENCY, plant link and GCS heartbeat;
//! * [`Missions`] (`mission_state.rs`): the mission protocol, the executor, the origin;
//! * [`Rtl`] (`rtl.rs`): the return of mode RTL;
//! * [`Outbox`] (`outbox.rs`): the output queue and the STATUSTEXT budget;
//! * [`Services`] (`service_state.rs`): home, the clocks, the battery;
//! * [`Sensing`] (`sensing.rs`): the navigation front end on the plant's sensor
//!   suite, and which pose the loop flies on;
//! * here: the mode, the parameters and settings, the telemetry scheduler, the loop
//!   statistics, the last command's acknowledgement.
//!
//! Inputs: [`Autopilot::handle_measurement`] (the fast path: returns the plant's controls
//! at once), `handle_sensor_tick` (the same for a HIL_SENSOR), `handle_dvl`,
//! `handle_fix` (in `step.rs`), `handle_gcs` (in `gcs.rs`), [`Autopilot::handle_timeout`].
//! Outputs: [`Autopilot::poll_transmit`], [`Autopilot::poll_persist`],
//! [`Autopilot::poll_timeout`], [`Autopilot::poll_plant`] (controls a timer released).
//!
//! Two clocks come in as arguments. `now` is wall time since start (a `Duration`):
//! telemetry rates, the plant-link timeout and the GCS heartbeat timeout use it, because
//! a plant that stops sending freezes simulation time, and a GCS lives in wall time.
//! Vehicle time is the measurement's `time_usec` (the plant's simulation time in
//! lockstep, PX4's convention): the control law, the reference, the setpoint timeout and
//! the estimate-convergence check use it, so a dive's result does not depend on machine
//! speed.

use std::time::Duration;

use guidance::Reference;
use mission::Origin;
use mission::executor::Reach;
use model::{Vector4, Vector6, Vehicle};

use control::ControlLoop;
use control::control_loop::Detection;

use super::commands::CachedAck;
use super::config::{DaemonConfig, GcsAction};
use super::failsafe::Failsafes;
use super::io::Actuation;
use super::io::{Dest, Out, Severity, SystemState};
use super::limits;
use super::mission_state::{Missions, path_limits};
use super::modes::FlightMode;
use super::navigation::Navigation;
use super::outbox::Outbox;
use super::ownership::Ownership;
use super::param_store::ParamStore;
use super::params::{Params, Settings};
use super::rtl::Rtl;
use super::sensing::Sensing;
use super::sensing::status::SensingReport;
use super::service_state::Services;
use super::stats::{LoopReport, LoopStats};
use super::targets::{Guidance, shaper_limits};
use super::telemetry::{Scheduler, Stream};

/// The autopilot.
#[derive(Debug)]
pub struct Autopilot {
    pub(super) system_id: u8,
    pub(super) params: Params,
    pub(super) settings: Settings,
    /// Durable parameters: confirmations held until their values are on disk.
    pub(super) param_store: ParamStore,
    /// Which ground station owns the vehicle; refusals of the others.
    pub(super) ownership: Ownership,
    pub(super) vehicle: Vehicle,
    /// Changed only by `enter_mode`.
    mode: FlightMode,
    /// The mode a ground station last asked for (differs from `mode` after a failsafe
    /// changed it); changed only by `set_mode`.
    intended: FlightMode,
    /// The control-loop side.
    pub(super) nav: Navigation,
    /// The reference, the setpoint stream, the sticks.
    pub(super) guidance: Guidance,
    /// Armed and the failsafe latches.
    pub(super) failsafes: Failsafes,
    /// The stored mission, its executor and origin.
    pub(super) missions: Missions,
    /// RTL's return (none outside RTL).
    pub(super) rtl: Rtl,
    pub(super) telemetry: Scheduler,
    /// Loop timing (measured by the I/O layer, exported as telemetry).
    pub(super) stats: LoopStats,
    pub(super) outbox: Outbox,
    /// Home, clocks, the battery.
    pub(super) services: Services,
    /// The navigator on the sensor suite, the source flown.
    pub(super) sensing: Sensing,
    /// Controls for the plant released by a timer (a first HIL_SENSOR answered once
    /// the source is decided).
    pub(super) plant_out: Option<Actuation>,
    pub(super) last_command: Option<CachedAck>,
    /// Wall time of the latest input (since start).
    pub(super) now: Duration,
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
        let detection = Detection {
            enabled: settings.fdi.enabled,
            reallocate: settings.fdi.reallocate,
        };
        let mut control = ControlLoop::new(
            &settings.active_spec(),
            cfg.vehicle,
            &cfg.frame,
            Some((cfg.fdi, detection)),
        );
        control.set_allocation_mode(cfg.file.control.allocation);
        let mut ap = Autopilot {
            system_id: cfg.file.mavlink.system_id,
            nav: Navigation::new(
                control,
                cfg.file.navigation.gate(),
                cfg.frame.clone(),
                cfg.file.links.lockstep,
            ),
            guidance: Guidance::new(shaper_limits(&settings.reference)),
            failsafes: Failsafes::new(now),
            missions: Missions::new(&settings, origin, Reach::UNLIMITED),
            rtl: Rtl::default(),
            params,
            settings,
            param_store: ParamStore::default(),
            ownership: Ownership::default(),
            vehicle: cfg.vehicle,
            mode: FlightMode::Manual,
            intended: FlightMode::Manual,
            telemetry: Scheduler::new(&cfg.file.telemetry, now),
            stats: LoopStats::default(),
            outbox: Outbox::default(),
            services: Services::new(cfg.file.battery),
            sensing: Sensing::new(&cfg.file.sensing),
            plant_out: None,
            last_command: None,
            now,
        };
        ap.relimit();
        let defaults = ap.param_values();
        ap.param_store.start(defaults);
        ap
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

    /// The real-time clock's timing of one deadline: woken `lateness` after it,
    /// `missed` later deadlines skipped, a step taken or not (`measured`: a new
    /// measurement had come).
    pub fn handle_deadline(&mut self, lateness: Duration, missed: u64, measured: bool) {
        self.stats.lateness.record(lateness.as_secs_f64() * 1e6);
        self.stats.missed_deadlines += missed;
        self.stats.without_measurement += u64::from(!measured);
    }

    /// The control loop's timing so far.
    pub fn loop_report(&self) -> LoopReport {
        self.stats.report()
    }

    /// Current mode.
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// The mode a ground station last asked for (CURRENT_MODE's intended mode).
    pub fn intended_mode(&self) -> FlightMode {
        self.intended
    }

    /// Records the mode a ground station asked for (accepted).
    pub(super) fn set_intended(&mut self, mode: FlightMode) {
        self.intended = mode;
    }

    /// Armed.
    pub fn is_armed(&self) -> bool {
        self.failsafes.armed()
    }

    /// HEARTBEAT's system_status as things stand.
    pub fn state(&self) -> SystemState {
        if !self.nav.has_measurement() && !self.failsafes.plant_lost() {
            // No plant has spoken yet: nothing is known about the vehicle.
            return SystemState::Uninit;
        }
        self.failsafes.state(self.nav.fault_active())
    }

    /// Vehicle time (s) of the latest measurement.
    pub fn vehicle_time(&self) -> f64 {
        self.nav.vehicle_time()
    }

    /// Vehicle time of the latest measurement (ms), as telemetry stamps it.
    pub(super) fn t_ms(&self) -> u32 {
        (self.vehicle_time() * 1000.0) as u32
    }

    /// Queues a STATUSTEXT for every ground station (and logs it); below CRITICAL,
    /// rate-limited (see `outbox.rs`).
    pub fn say(&mut self, severity: Severity, text: impl Into<String>) {
        self.outbox.say(severity, text.into(), self.now);
    }

    /// Queues `out` for `dest`.
    pub(super) fn send(&mut self, dest: Dest, out: Out) {
        self.outbox.send(dest, out);
    }

    /// The next output for ground stations.
    pub fn poll_transmit(&mut self) -> Option<(Dest, Out)> {
        self.outbox.poll()
    }

    /// Re-derives everything that depends on the settings: the law's gains, the gate,
    /// the detector, the reference limits, the mission and return limits.
    pub(super) fn apply_settings(&mut self) {
        let s = &self.settings;
        self.nav.retune(&s.active_spec(), s.gate);
        self.nav.set_detection(&s.fdi);
        self.guidance.set_limits(shaper_limits(&s.reference));
        self.services.set_battery_settings(s.battery);
        self.relimit();
    }

    /// How fast legs can be flown now ([`limits::reach`]): the vehicle's damping
    /// against the wrench the allocation achieves with the effectiveness it assumes,
    /// at the reference's acceleration limits.
    pub(super) fn reach(&self) -> Reach {
        if !self.settings.mission.reach {
            return Reach::UNLIMITED;
        }
        let r = &self.settings.reference;
        limits::reach(
            &self.vehicle,
            &self.nav.axis_limits(),
            r.max_accel_xy,
            r.max_accel_z,
        )
    }

    /// The mission's, the return's and GUIDED's legs follow the settings and the reach (after
    /// new settings, and when the detector declares or clears a fault).
    pub(super) fn relimit(&mut self) {
        let reach = self.reach();
        self.guidance.set_reach(reach);
        self.missions.set_limits(&self.settings, reach);
        self.rtl.set_limits(path_limits(&self.settings, reach));
    }

    /// The earliest wall-time deadline for [`Autopilot::handle_timeout`].
    pub fn poll_timeout(&self) -> Option<Duration> {
        let plant = if self.failsafes.plant_lost() {
            None
        } else {
            self.nav
                .plant_deadline(self.settings.failsafe.plant_timeout)
        };
        [
            self.telemetry.next_deadline(),
            plant,
            self.gcs_deadline(),
            self.missions.poll_timeout(),
            self.services.poll_timeout(),
            self.sensing.poll_timeout(),
        ]
        .into_iter()
        .flatten()
        .min()
    }

    fn gcs_deadline(&self) -> Option<Duration> {
        let f = &self.settings.failsafe;
        self.failsafes
            .gcs_deadline(f.gcs_enable, self.mode.needs_gcs(), f.gcs_timeout)
    }

    /// Timers: the sensing source's decision, mission transfers, plant-link loss, GCS
    /// heartbeat loss, telemetry.
    pub fn handle_timeout(&mut self, now: Duration) {
        self.now = now;
        if let Some(time_usec) = self.sensing.handle_timeout(now) {
            self.plant_out = self.answer_tick(time_usec, now);
        }
        if self.services.poll_timeout().is_some_and(|d| now >= d) {
            self.battery_tick(now);
        }
        if self.missions.handle_timeout(now) {
            self.flush_missions();
        }
        if !self.failsafes.plant_lost()
            && self
                .nav
                .plant_deadline(self.settings.failsafe.plant_timeout)
                .is_some_and(|d| now >= d)
        {
            self.failsafes.lose_plant();
            self.nav.plant_lost();
            self.say(
                Severity::Critical,
                "Plant link lost: thrusters off, disarmed",
            );
        }
        if self.gcs_deadline().is_some_and(|d| now >= d) {
            self.failsafes.lose_gcs();
            let action = self.settings.failsafe.gcs_action;
            let t = self.vehicle_time();
            match action {
                GcsAction::Surface => self.enter_mode(FlightMode::Surface, t),
                GcsAction::Poshold => self.enter_mode(FlightMode::PosHold, t),
                GcsAction::Disarm => {
                    self.failsafes.disarm();
                }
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

    /// Whether the estimate passes the pre-arm check: converged on the measurements,
    /// and, flying on the fused estimate, the navigator healthy.
    pub fn estimate_converged(&self) -> bool {
        self.nav
            .estimate_converged(self.settings.arming.converge_time)
            && self.sensing.prearm_ok()
    }

    /// Controls for the plant that a timer released (see `plant_out`).
    pub fn poll_plant(&mut self) -> Option<Actuation> {
        self.plant_out.take()
    }

    /// Whether the loop flies on the fused estimate (HIL_SENSOR is the tick).
    pub fn flies_sensor_ticks(&self) -> bool {
        self.sensing.flying() == super::sensing::Flying::Fused
    }

    /// Whether an ODOMETRY would be flown (the ideal pose, or not decided yet).
    pub fn flies_odometry(&self) -> bool {
        self.sensing.flying() != super::sensing::Flying::Fused
    }

    /// What the sensor suite's side counted so far.
    pub fn sensing_report(&self) -> SensingReport {
        self.sensing.report()
    }

    /// Enters `mode` at vehicle time t (s): the reference restarts from the estimate,
    /// the setpoint stream is forgotten, the mission resumes (AUTO) or pauses (leaving
    /// AUTO), and the return starts (RTL) or stops (leaving RTL).
    pub(super) fn enter_mode(&mut self, mode: FlightMode, t: f64) {
        let est = self
            .nav
            .last_output()
            .map(|o| (o.estimate.pos, o.estimate.vel));
        self.guidance.enter(t, est, mode == FlightMode::Surface);
        let was = self.mode;
        if mode != was {
            self.say(Severity::Info, format!("Mode {}", mode.name()));
        }
        self.mode = mode;
        if mode == FlightMode::Auto {
            self.resume_mission(t);
        } else if was == FlightMode::Auto {
            self.pause_mission();
        }
        if mode == FlightMode::Rtl {
            self.start_return(t);
        } else if was == FlightMode::Rtl {
            self.rtl.stop();
        }
    }

    /// The current reference (for tests and diagnostics).
    pub fn debug_reference(&self) -> Reference {
        self.guidance.current().unwrap_or_default()
    }

    /// The current estimate.
    pub fn estimate(&self) -> control::Estimate {
        *self.nav.estimate()
    }

    /// What the measurement gate did so far.
    pub fn gate_counts(&self) -> control::gate::GateCounts {
        self.nav.gate_counts()
    }

    /// Measurements the decoder refused so far (bad frame, not finite).
    pub fn bad_measurements(&self) -> u64 {
        self.nav.bad_measurements()
    }

    /// Achievable body wrench per axis: (most negative, most positive) (N, N m).
    pub fn axis_limits(&self) -> [(f64, f64); 4] {
        self.nav.axis_limits()
    }

    /// The body wrench of the last step (N, N m).
    pub fn last_wrench(&self) -> Vector4 {
        self.nav.last_wrench()
    }

    /// The thrust of each thruster for the last step (N).
    pub fn last_thrust(&self) -> Vector6 {
        self.nav.last_thrust()
    }
}
