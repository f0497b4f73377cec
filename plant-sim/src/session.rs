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

use std::collections::VecDeque;
use std::time::Duration;

use model::Vector6;
use serde::Serialize;

use crate::glitch::{Glitches, SensorGlitch};
pub use crate::measurement::Measurement;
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

/// What the session counted.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Stats {
    /// Client connections accepted.
    pub connections: u64,
    /// Client disconnections.
    pub disconnections: u64,
    /// Measurements sent (resends included).
    pub measurements_sent: u64,
    /// Measurements sent again (reconnection or lost datagram).
    pub resends: u64,
    /// Controls that answered a measurement (lockstep) or were applied (realtime).
    pub controls_applied: u64,
    /// Controls older than the latest measurement, ignored.
    pub controls_stale: u64,
    /// Controls received while no measurement was awaiting an answer, ignored.
    pub controls_unsolicited: u64,
    /// Controls received before the client's first HEARTBEAT, ignored.
    pub controls_before_heartbeat: u64,
    /// Controls without the lockstep flag while in lockstep (applied anyway).
    pub controls_without_lockstep_flag: u64,
    /// Realtime: sensor periods skipped because the process fell behind the wall clock.
    pub periods_skipped: u64,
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
    last_release: Option<Duration>,
    next_tick: Option<Duration>,
    truth: VecDeque<Truth>,
    stats: Stats,
    finished: bool,
}

/// In realtime, at most this many periods are simulated in one catch-up.
const MAX_CATCH_UP: u64 = 100;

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
        let mut truth = VecDeque::new();
        truth.push_back(plant.truth());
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
            last_release: None,
            next_tick: None,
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
        self.release_at = None;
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
        self.release(now);
        if self.mode == Mode::Realtime {
            self.next_tick = Some(now + self.period);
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
                match speed {
                    None => self.release(now),
                    Some(x) => {
                        let due = self
                            .last_release
                            .map_or(now, |t| t + self.period.div_f64(x))
                            .max(now);
                        if due <= now {
                            self.release(now);
                        } else {
                            self.release_at = Some(due);
                        }
                    }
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
                self.release(now);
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
                self.release(now);
            }
        }
        if let Some(after) = self.resend_after {
            if self.awaiting && self.outbox.is_none() && now >= self.sent_at + after {
                self.stats.resends += 1;
                self.release(now);
            }
        }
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
        self.plant.advance(self.period.as_secs_f64(), &cmd);
        self.step += 1;
        self.truth.push_back(self.plant.truth());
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

    fn release(&mut self, now: Duration) {
        if self.released_step != Some(self.step) {
            self.emitted = self.glitches.apply(&self.latest);
            self.released_step = Some(self.step);
        }
        self.outbox = Some(self.emitted);
        self.last_release = Some(now);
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

    /// Ground truth of each instant simulated since the last call (t = 0 first).
    pub fn poll_truth(&mut self) -> Option<Truth> {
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
