//! The simulator's protocol logic, without sockets or clock (quinn-proto style).
//!
//! Inputs come through `handle_*(…, now)`, outputs leave through `poll_*()`; `now` is
//! the wall time since the process started, used only for pacing (`--speed`,
//! `--realtime`) and resends. Simulation time is the plant's and advances in whole
//! sensor periods.
//!
//! Lockstep (PX4's simulator convention): one measurement goes out, and the plant
//! advances by one sensor period only when the controls answering it arrive. Controls
//! answer the latest measurement when their `time_usec` equals its `time_usec` or is
//! newer (or is 0, for clients that do not stamp); older stamps are stale and ignored.
//! While the latest measurement went out with a wrong stamp (a sensor glitch,
//! [`crate::glitch`]), any controls answer it: a client that refuses it may echo the
//! wrong stamp, the stamp of the last measurement it accepted, or anything else, and
//! only one measurement is in flight, so lockstep goes on. A measurement's noise and
//! glitch are drawn once, so resending it (after a reconnection, or on a lossy UDP
//! link) changes nothing.
//!
//! While no client is connected, time is paused in both modes: without an autopilot
//! there is nothing to simulate, and a reconnecting client finds the state it left.
//!
//! Pacing (`Mode::Lockstep { speed: Some(x) }`) keeps an absolute schedule: step `k`
//! is released at `t0 + (k - k0) period / x`, where `(t0, k0)` is the pacing origin,
//! the wall time and step of the first release of the connection. Errors do not add up
//! (a late answer or a long sleep delays one release, not the ones after it): a
//! measurement whose answer comes after its successor's deadline goes out at once, and
//! the loop catches up at full speed. Catching up is bounded: once a release is more
//! than [`MAX_PACE_LAG`] (0.5 s of wall time) late, the origin restarts at that
//! release, so that a pause (a debugger, a stalled client) is not followed by a burst
//! of seconds of simulation at full speed; the time lost is not made up.
//!
//! The battery ([`crate::battery`]) draws the current of the commands held over each
//! sensor period; its state goes out ([`Session::poll_battery`]) with the first
//! measurement released at or after every multiple of [`BATTERY_PERIOD_US`] of
//! simulation time (5 Hz), so the stream depends on simulation time only.

use std::collections::VecDeque;
use std::time::Duration;

use model::Vector6;

use crate::battery::{Battery, BatteryState};
use crate::glitch::{Glitches, SensorGlitch};
pub use crate::measurement::Measurement;
use crate::sensors::{Reading, Rig};
pub use crate::stats::Stats;
use crate::{Plant, Scenario, Sensor, Truth};

/// How simulation time relates to wall time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// Advance on each answer; `speed` paces at that many times real time (None: as
    /// fast as the link allows).
    Lockstep {
        /// Pacing factor.
        speed: Option<f64>,
    },
    /// Free-run against the wall clock, holding the last controls.
    Realtime,
}

/// Actuator controls after validation by the bridge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controls {
    /// `time_usec` of the message (us): the measurement it answers.
    pub time_usec: u64,
    /// Normalized commands in [-1, 1], one per thruster.
    pub commands: [f64; 6],
    /// MAV_MODE_FLAG_SAFETY_ARMED was set.
    pub armed: bool,
    /// HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP was set.
    pub lockstep: bool,
}

/// One instant of ground truth: the plant's and the battery's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthRow {
    /// The plant.
    pub plant: Truth,
    /// The battery.
    pub battery: BatteryState,
}

/// The simulator session.
#[derive(Debug)]
pub struct Session {
    plant: Plant,
    sensor: Sensor,
    mode: Mode,
    period: Duration,
    period_us: u64,
    end_step: Option<u64>,
    step: u64,
    connected: bool,
    started: bool,
    awaiting: bool,
    resend_after: Option<Duration>,
    sent_at: Duration,
    commands: [f64; 6],
    armed: bool,
    latest: Measurement,
    emitted: Measurement,
    released_step: Option<u64>,
    glitches: Glitches,
    outbox: Option<Measurement>,
    release_at: Option<Duration>,
    /// Pacing origin: wall time and step of the release the schedule counts from.
    pace: Option<(Duration, u64)>,
    next_tick: Option<Duration>,
    battery: Battery,
    /// Simulation time (us) at or after which the next battery state goes out.
    battery_next_us: u64,
    battery_out: Option<BatteryState>,
    /// The realistic sensor suite (`[sensors]`), if any.
    sensors: Option<Rig>,
    truth: VecDeque<TruthRow>,
    stats: Stats,
    finished: bool,
}

/// In realtime, at most this many periods are simulated in one catch-up.
const MAX_CATCH_UP: u64 = 100;

/// In paced lockstep, a release later than this behind the schedule restarts the
/// pacing origin instead of catching up.
pub const MAX_PACE_LAG: Duration = Duration::from_millis(500);

/// Period of the battery state, in simulation time (us): 5 Hz.
pub const BATTERY_PERIOD_US: u64 = 200_000;

impl Session {
    /// A session on `scenario` with noise seed `seed`. `resend_after` (wall time)
    /// re-sends an unanswered measurement in lockstep; use it on links that can lose
    /// messages (UDP), not on TCP.
    pub fn new(scenario: &Scenario, seed: u64, mode: Mode, resend_after: Option<Duration>) -> Self {
        let period_us = (scenario.sensor_period * 1e6).round() as u64;
        let plant = Plant::new(scenario);
        let mut sensor = Sensor::new(&scenario.noise, seed);
        let latest = Measurement {
            time_usec: 0,
            eta: sensor.measure(&plant.state().eta),
            sigma: sensor.sigma(),
        };
        let end_step = scenario
            .duration
            .map(|d| (d / scenario.sensor_period).round() as u64);
        let battery = Battery::new(&scenario.battery);
        let mut sensors = scenario
            .sensors
            .as_ref()
            .map(|c| Rig::new(c, period_us, seed));
        if let Some(r) = &mut sensors {
            r.sample(0, plant.state(), || {
                plant.earth_acceleration(&Vector6::zeros())
            });
        }
        let mut truth = VecDeque::new();
        truth.push_back(TruthRow {
            plant: plant.truth(),
            battery: battery.state(),
        });
        Session {
            plant,
            sensor,
            mode,
            period: Duration::from_micros(period_us),
            period_us,
            end_step,
            step: 0,
            connected: false,
            started: false,
            awaiting: false,
            resend_after,
            sent_at: Duration::ZERO,
            commands: [0.0; 6],
            armed: false,
            latest,
            emitted: latest,
            released_step: None,
            glitches: Glitches::default(),
            outbox: None,
            release_at: None,
            pace: None,
            next_tick: None,
            battery,
            battery_next_us: 0,
            battery_out: None,
            sensors,
            truth,
            stats: Stats::default(),
            finished: end_step == Some(0),
        }
    }

    /// A client connected.
    pub fn handle_connect(&mut self, _now: Duration) {
        self.connected = true;
        self.started = false;
        self.stats.connections += 1;
    }

    /// The client went away: time pauses, the state stays.
    pub fn handle_disconnect(&mut self, _now: Duration) {
        if self.connected {
            self.stats.disconnections += 1;
        }
        self.connected = false;
        self.started = false;
        self.awaiting = false;
        self.outbox = None;
        self.battery_out = None;
        if let Some(r) = &mut self.sensors {
            r.disconnect();
        }
        self.release_at = None;
        self.pace = None;
        self.next_tick = None;
    }

    /// A HEARTBEAT from the client. The first one of a connection starts (or resumes)
    /// the simulation by sending the latest measurement.
    pub fn handle_heartbeat(&mut self, now: Duration) {
        if !self.connected || self.started || self.finished {
            return;
        }
        self.started = true;
        if self.stats.measurements_sent > 0 {
            self.stats.resends += 1;
        }
        self.release();
        match self.mode {
            Mode::Realtime => self.next_tick = Some(now + self.period),
            Mode::Lockstep { speed: Some(_) } => self.pace = Some((now, self.step)),
            Mode::Lockstep { speed: None } => {}
        }
    }

    /// Validated actuator controls from the client.
    pub fn handle_controls(&mut self, c: &Controls, now: Duration) {
        if !self.started {
            self.stats.controls_before_heartbeat += 1;
            return;
        }
        if self.finished {
            return;
        }
        match self.mode {
            Mode::Realtime => {
                self.hold(c);
                self.stats.controls_applied += 1;
            }
            Mode::Lockstep { speed } => {
                if !self.awaiting {
                    self.stats.controls_unsolicited += 1;
                    return;
                }
                let glitched = self.emitted.time_usec != self.latest.time_usec;
                if !glitched && c.time_usec != 0 && c.time_usec < self.latest.time_usec {
                    self.stats.controls_stale += 1;
                    return;
                }
                if !c.lockstep {
                    self.stats.controls_without_lockstep_flag += 1;
                }
                self.hold(c);
                self.stats.controls_applied += 1;
                self.awaiting = false;
                self.advance();
                if self.finished {
                    return;
                }
                match speed.and_then(|x| self.due(x, now)) {
                    Some(due) if due > now => self.release_at = Some(due),
                    Some(due) => {
                        if now - due > MAX_PACE_LAG {
                            self.pace = Some((now, self.step));
                            self.stats.pace_restarts += 1;
                        }
                        self.release();
                    }
                    None => self.release(),
                }
            }
        }
    }

    /// A deadline from [`Session::poll_timeout`] has passed.
    pub fn handle_timeout(&mut self, now: Duration) {
        if !self.started || self.finished {
            return;
        }
        if let Some(t) = self.release_at {
            if now >= t {
                self.release_at = None;
                self.release();
            }
        }
        if let Some(mut tick) = self.next_tick {
            let mut n = 0;
            while tick <= now && !self.finished {
                if n == MAX_CATCH_UP {
                    let behind = (now - tick).as_micros() as u64 / self.period_us + 1;
                    self.stats.periods_skipped += behind;
                    tick += self.period * behind as u32;
                    break;
                }
                self.advance();
                tick += self.period;
                n += 1;
            }
            self.next_tick = Some(tick);
            if n > 0 && !self.finished {
                self.release();
            }
        }
        if let Some(after) = self.resend_after {
            if self.awaiting && self.outbox.is_none() && now >= self.sent_at + after {
                self.stats.resends += 1;
                self.release();
            }
        }
    }

    /// Wall time at which the current step is due at `x` times real time, on the
    /// schedule of the pacing origin (None: a speed that gives no finite deadline).
    fn due(&mut self, x: f64, now: Duration) -> Option<Duration> {
        let (t0, k0) = *self.pace.get_or_insert((now, self.step));
        let n = self.step.saturating_sub(k0) as f64;
        Duration::try_from_secs_f64(self.period.as_secs_f64() * n / x)
            .ok()
            .and_then(|d| t0.checked_add(d))
    }

    fn hold(&mut self, c: &Controls) {
        self.commands = c.commands;
        self.armed = c.armed;
    }

    /// Thrust commanded to each thruster now (N): zero while disarmed.
    pub fn thrust_command(&self) -> Vector6 {
        let frame = self.plant.frame();
        Vector6::from_fn(|k, _| {
            if self.armed {
                frame.thrust_of_command(k, self.commands[k])
            } else {
                0.0
            }
        })
    }

    fn advance(&mut self) {
        let cmd = self.thrust_command();
        let dt = self.period.as_secs_f64();
        self.plant.advance(dt, &cmd);
        let current = self.battery.current(&self.commands, self.armed);
        self.battery.advance(dt, current);
        self.step += 1;
        self.truth.push_back(TruthRow {
            plant: self.plant.truth(),
            battery: self.battery.state(),
        });
        if let Some(r) = &mut self.sensors {
            let plant = &self.plant;
            r.sample(self.step * self.period_us, plant.state(), || {
                plant.mean_acceleration()
            });
        }
        self.latest = Measurement {
            time_usec: self.step * self.period_us,
            eta: self.sensor.measure(&self.plant.state().eta),
            sigma: self.sensor.sigma(),
        };
        if self.end_step == Some(self.step) {
            self.finished = true;
            self.outbox = None;
            self.awaiting = false;
        }
    }

    fn release(&mut self) {
        let first = self.released_step != Some(self.step);
        if let Some(r) = &mut self.sensors {
            r.release(first);
        }
        if first {
            self.emitted = self.glitches.apply(&self.latest);
            self.released_step = Some(self.step);
            let t_us = self.step * self.period_us;
            if t_us >= self.battery_next_us {
                self.battery_out = Some(self.battery.state());
                self.battery_next_us = (t_us / BATTERY_PERIOD_US + 1) * BATTERY_PERIOD_US;
            }
        }
        self.outbox = Some(self.emitted);
        self.awaiting = matches!(self.mode, Mode::Lockstep { .. });
    }

    /// A sensor glitch from the command link: it changes the next measurement released
    /// (one-off) or every later one (persistent), as emitted only; the plant, its clock
    /// and the truth are untouched.
    pub fn inject_glitch(&mut self, g: SensorGlitch) {
        self.glitches.inject(g);
    }

    /// The next measurement to send, if any.
    pub fn poll_transmit(&mut self, now: Duration) -> Option<Measurement> {
        let m = self.outbox.take()?;
        self.sent_at = now;
        self.stats.measurements_sent += 1;
        Some(m)
    }

    /// The battery state to send, if one is due: poll it before
    /// [`Session::poll_transmit`], so that it goes out ahead of its measurement.
    pub fn poll_battery(&mut self) -> Option<BatteryState> {
        let b = self.battery_out.take()?;
        self.stats.battery_sent += 1;
        Some(b)
    }

    /// The next sensor reading to send, if any ([`crate::sensors`]): poll them before
    /// [`Session::poll_transmit`], whose measurement goes out after them.
    pub fn poll_sensor(&mut self) -> Option<Reading> {
        self.sensors.as_mut()?.poll()
    }

    /// Whether ODOMETRY is sent (no `[sensors]`, or `ideal_pose` on); otherwise the
    /// sensors' HIL_SENSOR is the lockstep message.
    pub fn ideal_pose(&self) -> bool {
        self.sensors.as_ref().is_none_or(Rig::ideal_pose)
    }

    /// The sensor suite, if the scenario has one.
    pub fn sensors(&self) -> Option<&Rig> {
        self.sensors.as_ref()
    }

    /// Ground truth of each instant simulated since the last call (t = 0 first).
    pub fn poll_truth(&mut self) -> Option<TruthRow> {
        self.truth.pop_front()
    }

    /// The earliest wall-time deadline at which [`Session::handle_timeout`] must run.
    pub fn poll_timeout(&self) -> Option<Duration> {
        let resend = match self.resend_after {
            Some(after) if self.awaiting => Some(self.sent_at + after),
            _ => None,
        };
        [self.release_at, self.next_tick, resend]
            .into_iter()
            .flatten()
            .min()
    }

    /// True once the scenario's duration has been simulated.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// Whether a measurement is out and its answer not yet in (lockstep).
    pub fn is_awaiting_answer(&self) -> bool {
        self.awaiting && self.outbox.is_none()
    }

    /// Whether a client is connected and has sent its first HEARTBEAT.
    pub fn is_running(&self) -> bool {
        self.started
    }

    /// Simulated sensor periods.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.plant.time()
    }

    /// The battery now.
    pub fn battery(&self) -> BatteryState {
        self.battery.state()
    }

    /// The plant (for the summary).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Counters.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }
}
