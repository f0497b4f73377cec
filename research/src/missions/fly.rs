//! One random mission flown in process through the daemon's core: the `Autopilot` of a
//! configuration against `plant_sim::Plant` and its noisy sensor, lockstep (one control
//! step answering each measurement, the plant integrating the answer until the next),
//! wall time = simulated time. The ground station uploads the mission through the
//! mission protocol, sends a heartbeat every second, arms once the estimate has
//! converged and switches to AUTO; the flight ends when the vehicle leaves AUTO (today:
//! "Mission complete", then POSHOLD) or at the time limit.
//!
//! Measured from the plant's ground truth at every step from AUTO on: the cross-track
//! error from the leg being flown ([`Legs`]), split into the time spent turning at a
//! waypoint (the reference standing still in x, y, z while its heading moves: today's
//! executor never does that, it turns while it moves along the leg) and the rest; the
//! time with a thruster at its limit.

use std::time::Duration;

use autopilot::daemon::DaemonConfig;
use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::Measurement;
use autopilot::daemon::modes::FlightMode;
use autopilot::daemon::{Autopilot, io::Actuation};
use mission::items::MissionResult;
use model::Vector6;
use plant_sim::{Plant, Scenario, Sensor};

use super::generate::RandomMission;
use super::geometry::Legs;
use super::station::Station;

/// Simulated time disarmed before arming (s): the estimate converges in
/// `[arming] converge_time` (1 s by default).
pub const ARM_AT: f64 = 1.5;
/// Arming refused until this time (s) fails the run.
pub const ARM_BY: f64 = 10.0;
/// Reference speed (m/s) and heading rate (rad/s) under which the reference stands still.
const STILL: f64 = 1e-3;
/// A flight this far off its leg (m) has lost it: ended there, its largest error at
/// least this (a vehicle blown away by a current it cannot stem would otherwise fly
/// until the time limit).
pub const LOST: f64 = 10.0;
/// A command this close to +-1 is a thruster at its limit.
const SATURATED: f64 = 1.0 - 1e-9;

/// A water condition.
#[derive(Debug, Clone)]
pub struct Condition {
    /// Its name in the reports.
    pub name: String,
    /// The plant.
    pub scenario: Scenario,
    /// The largest cross-track error aimed at (m).
    pub target: f64,
}

/// How a flight ended.
#[derive(Debug, Clone, PartialEq)]
pub enum End {
    /// Refused at upload: the MISSION_ACK result and the STATUSTEXTs that came with it.
    Refused(String),
    /// Complete (MISSION_CURRENT's state; today then POSHOLD at the last point).
    Complete,
    /// Left AUTO otherwise (a failsafe): the mode and the last texts.
    Left(String),
    /// Still flying at the time limit.
    Timeout,
    /// More than [`LOST`] off the leg.
    Lost,
    /// Not started: arming or AUTO refused, or the plant not answered.
    NotStarted(String),
}

/// One leg's figures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegOutcome {
    /// Largest cross-track error while the leg was current (m).
    pub max: f64,
    /// Time the leg was current (s).
    pub time: f64,
}

/// One flight's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// How it ended.
    pub end: End,
    /// From AUTO to the end (s).
    pub time: f64,
    /// Largest cross-track error (m), every sample.
    pub max: f64,
    /// Its 95th percentile over the flight's samples (m).
    pub p95: f64,
    /// Largest cross-track error outside the turns at waypoints (m).
    pub max_moving: f64,
    /// Largest cross-track error while turning at a waypoint (m; 0 when none).
    pub max_turning: f64,
    /// Time spent turning at waypoints (s).
    pub turning_time: f64,
    /// Time with at least one thruster at its limit (s).
    pub saturated_time: f64,
    /// Time since AUTO of the largest error (s) and the leg then (0-based).
    pub worst_at: (f64, usize),
    /// Per leg.
    pub legs: Vec<LegOutcome>,
}

impl Outcome {
    fn empty(end: End) -> Outcome {
        Outcome {
            end,
            time: 0.0,
            max: 0.0,
            p95: 0.0,
            max_moving: 0.0,
            max_turning: 0.0,
            turning_time: 0.0,
            saturated_time: 0.0,
            worst_at: (0.0, 0),
            legs: Vec::new(),
        }
    }

    /// The executor accepted the mission.
    pub fn accepted(&self) -> bool {
        !matches!(self.end, End::Refused(_))
    }

    /// Flown to "Mission complete".
    pub fn completed(&self) -> bool {
        self.end == End::Complete
    }
}

/// The simulated time a mission may take (s): three times a slow estimate of its legs
/// (0.2 m/s at most, 10 s for each turn) and 60 s.
pub fn time_limit(m: &RandomMission) -> f64 {
    let legs: f64 = m
        .legs
        .iter()
        .map(|l| l.length / l.speed.min(0.2) + 10.0)
        .sum();
    60.0 + 3.0 * legs
}

/// The plant, its sensor and the core, stepped together.
struct Rig {
    station: Station,
    plant: Plant,
    sensor: Sensor,
    h: f64,
    k: u64,
}

impl Rig {
    fn t(&self) -> f64 {
        self.k as f64 * self.h
    }

    fn wall(&self) -> Duration {
        Duration::from_secs_f64(self.t())
    }

    /// One measurement in, the answer applied over one sensor period.
    fn step(&mut self) -> Option<Actuation> {
        let now = self.wall();
        if self.k % (1.0 / self.h).round() as u64 == 0 {
            self.station.heartbeat(now);
        }
        let y = self.sensor.measure(&self.plant.state().eta);
        let m = Measurement {
            time_usec: (self.t() * 1e6).round() as u64,
            // ODOMETRY carries f32 positions.
            pos: [y[0], y[1], y[2]].map(|v| v as f32 as f64),
            yaw: y[3],
        };
        let ap: &mut Autopilot = &mut self.station.ap;
        let act = ap.handle_measurement(&m, now);
        if ap.poll_timeout().is_some_and(|d| now >= d) {
            ap.handle_timeout(now);
        }
        self.station.drain();
        let frame = self.plant.frame();
        // HIL_ACTUATOR_CONTROLS carries f32 commands; disarmed means no thrust.
        let thrust = match act {
            Some(a) if a.armed => {
                Vector6::from_fn(|i, _| frame.thrust_of_command(i, f64::from(a.commands[i] as f32)))
            }
            _ => Vector6::zeros(),
        };
        self.plant.advance(self.h, &thrust);
        self.k += 1;
        act
    }
}

/// Flies `m` with the daemon's configuration `cfg` in `condition`, noise seeded by the
/// mission's seed.
pub fn fly(cfg: &DaemonConfig, condition: &Condition, m: &RandomMission) -> Outcome {
    let s = &condition.scenario;
    let mut rig = Rig {
        station: Station::new(Autopilot::new(cfg, Duration::ZERO)),
        plant: Plant::new(s),
        sensor: Sensor::new(&s.noise, m.seed),
        h: s.sensor_period,
        k: 0,
    };
    let origin = cfg
        .file
        .mission
        .origin
        .map_or(mission::Origin { lat: 0.0, lon: 0.0 }, |[lat, lon]| {
            mission::Origin { lat, lon }
        });
    rig.station.heartbeat(Duration::ZERO);
    let (result, texts) = rig.station.upload(&m.items, origin, Duration::ZERO);
    if result != MissionResult::Accepted {
        return Outcome::empty(End::Refused(format!("{result:?}: {}", texts.join("; "))));
    }
    // Disarmed until the estimate converges, then armed (retried until ARM_BY) and AUTO.
    while rig.t() < ARM_AT {
        if rig.step().is_none() {
            return Outcome::empty(End::NotStarted("the core answered no measurement".into()));
        }
    }
    loop {
        match rig.station.arm(rig.wall()) {
            Some(AckResult::Accepted) => break,
            _ if rig.t() >= ARM_BY => {
                let texts = rig.station.take().texts;
                return Outcome::empty(End::NotStarted(format!(
                    "arming refused: {}",
                    texts.join("; ")
                )));
            }
            _ => {
                for _ in 0..100 {
                    rig.step();
                }
            }
        }
    }
    if rig.station.set_mode(FlightMode::Auto, rig.wall()) != Some(AckResult::Accepted) {
        let texts = rig.station.take().texts;
        return Outcome::empty(End::NotStarted(format!(
            "AUTO refused: {}",
            texts.join("; ")
        )));
    }
    rig.station.take();
    // The executor starts the first leg from the reference position on entering AUTO.
    let r = rig.station.ap.debug_reference().pos;
    let mut legs = Legs::new([r[0], r[1], r[2]], m.waypoints.clone());
    measure(&mut rig, &mut legs, time_limit(m))
}

/// Steps from AUTO until the vehicle leaves it or `limit` s pass, measuring.
fn measure(rig: &mut Rig, legs: &mut Legs, limit: f64) -> Outcome {
    let t0 = rig.t();
    let h = rig.h;
    let mut o = Outcome::empty(End::Timeout);
    o.legs = vec![LegOutcome::default(); legs.len()];
    let mut errors: Vec<f32> = Vec::with_capacity((limit / h) as usize / 4);
    let mut last_texts = Vec::new();
    while rig.t() - t0 < limit {
        let eta = rig.plant.state().eta;
        let p = [eta[0], eta[1], eta[2]];
        let e = legs.error(&p);
        let leg = legs.current().unwrap_or(legs.len().saturating_sub(1));
        let r = rig.station.ap.debug_reference();
        let still = r.vel[0].hypot(r.vel[1]).hypot(r.vel[2]) < STILL;
        let turning = still && r.vel[3].abs() > STILL;
        errors.push(e as f32);
        if e > o.max {
            o.max = e;
            o.worst_at = (rig.t() - t0, leg);
        }
        if turning {
            o.max_turning = o.max_turning.max(e);
            o.turning_time += h;
        } else {
            o.max_moving = o.max_moving.max(e);
        }
        if let Some(l) = o.legs.get_mut(leg) {
            l.max = l.max.max(e);
            l.time += h;
        }
        if e > LOST {
            o.end = End::Lost;
            break;
        }
        let act = rig.step();
        if act.is_some_and(|a| a.armed && a.commands.iter().any(|c| c.abs() >= SATURATED)) {
            o.saturated_time += h;
        }
        let heard = rig.station.take();
        for seq in heard.reached {
            if let Some(index) = mission::home::stored_seq(seq) {
                legs.reached(index);
            }
        }
        let complete = heard.complete;
        last_texts.extend(heard.texts);
        if complete {
            o.end = End::Complete;
            break;
        }
        if rig.station.ap.mode() != FlightMode::Auto || !rig.station.ap.is_armed() {
            let n = last_texts.len().saturating_sub(3);
            o.end = End::Left(format!(
                "{} ({})",
                rig.station.ap.mode().name(),
                last_texts[n..].join("; ")
            ));
            break;
        }
    }
    o.time = rig.t() - t0;
    o.p95 = f64::from(crate::missions::quantile_f32(&mut errors, 0.95));
    o
}
