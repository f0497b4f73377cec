//! [`Missions`]: the stored mission and what flies it: the mission protocol (transfers
//! with ground stations, the stored mission), the executor of the stored mission, the
//! origin its global items refer to, and whether the mission or origin must be
//! persisted.
//!
//! * The executor exists exactly when a mission of at least one item is stored; a new
//!   mission (upload, clear, load, restore) or, for a mission with global items, a new
//!   origin rebuilds it from the first item.
//! * Uploads are checked against the configured limits with the current origin
//!   ([`upload_limits`]); the executor flies with [`path_limits`].
//! * A new mission or origin sets the dirty flag until `Missions::take_persist`.
//! * Item numbers in and out are wire sequences, ArduPilot's ([`mission::home`]): 0 is
//!   the home, the stored item `i` is `i + 1`. The stored and persisted mission holds
//!   the items only; the home comes from [`Missions::set_home`], and until one is set,
//!   downloads report the origin on the surface.
//!
//! The protocol's timers run on the wall clock, the executor on the vehicle clock.

use std::time::Duration;

use guidance::leg::LegLimits;
use mission::executor::{Event as ExecEvent, Executor, PathLimits, Reach, Target};
use mission::home::{stored_seq, wire_seq};
use mission::items::{Item, Limits, MissionResult};
use mission::protocol::{Event, In, Out, Peer, Protocol};
use mission::{HomeItem, Mission, Origin};

use super::denial::Denial;
use super::io::Progress;
use super::params::Settings;

/// What is persisted: the mission and the origin its global items refer to.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Stored {
    /// The mission.
    pub mission: Mission,
    /// The origin of global frames when it was stored.
    pub origin: Option<Origin>,
}

/// What uploads are checked against with `settings`, `origin` and `reach`: the deepest
/// point is min(MIS_MAX_DEPTH, DEPTH_MAX) (m), the farthest MIS_MAX_DIST (m), and no
/// leg goes where the vehicle cannot move.
pub fn upload_limits(settings: &Settings, origin: Option<Origin>, reach: Reach) -> Limits {
    Limits {
        max_depth: settings.mission.max_depth.min(settings.limits.max_depth),
        max_distance: settings.mission.max_distance,
        origin,
        reach,
    }
}

/// What missions are flown with: WP_SPEED (m/s) horizontally, the reference limits
/// otherwise, WP_RADIUS (m) to reach an item that gives no radius, WP_TURN_FIRST (deg)
/// the largest heading change flown while translating, each leg's speeds within
/// `reach`, what the thrust the vehicle has now holds ([`super::limits::reach`]).
pub fn path_limits(settings: &Settings, reach: Reach) -> PathLimits {
    let r = &settings.reference;
    PathLimits {
        leg: LegLimits {
            speed_xy: settings.mission.speed,
            speed_z: r.max_speed_z,
            accel_xy: r.max_accel_xy,
            accel_z: r.max_accel_z,
            jerk: r.max_jerk,
            bandwidth: r.bandwidth,
        },
        radius: settings.mission.acceptance_radius,
        turn_first: settings.mission.turn_first.to_radians(),
        yaw_rate: r.max_yaw_rate,
        yaw_accel: r.max_yaw_accel,
        reach,
    }
}

/// The protocol, the executor, the origin, the home and the dirty flag.
#[derive(Debug)]
pub struct Missions {
    protocol: Protocol,
    exec: Option<Executor>,
    origin: Option<Origin>,
    /// As last given to [`Missions::set_home`], for a restore's new protocol.
    home: Option<HomeItem>,
    /// The mission or the origin changed since the last [`Missions::take_persist`].
    dirty: bool,
    /// A write taken by [`Missions::take_persist`] is not reported yet.
    writing: bool,
    /// What the disk holds (as last written or restored): a failed write goes back to it.
    durable: Stored,
    /// ACCEPTED MISSION_ACKs held until the change they confirm is on disk.
    held: Vec<(Peer, Out)>,
    /// Held answers released by the write's outcome, sent before anything new.
    released: std::collections::VecDeque<(Peer, Out)>,
    /// What the thrust holds: every leg's speeds stay within it.
    reach: Reach,
}

impl Missions {
    /// No mission, the configured `origin`, legs flown within `reach`.
    pub(super) fn new(settings: &Settings, origin: Option<Origin>, reach: Reach) -> Self {
        Missions {
            protocol: Protocol::new(Mission::default(), upload_limits(settings, origin, reach)),
            exec: None,
            origin,
            home: None,
            dirty: false,
            writing: false,
            durable: Stored {
                mission: Mission::default(),
                origin,
            },
            held: Vec::new(),
            released: Default::default(),
            reach,
        }
    }

    /// The home position downloads report as item 0 (`None`: the origin on the
    /// surface). It is not persisted with the mission: the home is the vehicle's.
    pub fn set_home(&mut self, home: Option<HomeItem>) {
        self.home = home;
        self.protocol.set_home(home);
    }

    /// The stored mission.
    pub(super) fn mission(&self) -> &Mission {
        self.protocol.mission()
    }

    /// The origin of global frames.
    pub(super) fn origin(&self) -> Option<Origin> {
        self.origin
    }

    /// Whether a mission of at least one item is stored.
    pub(super) fn has_mission(&self) -> bool {
        self.exec.is_some()
    }

    /// New settings or a new `reach` (a fault declared or cleared): new upload and
    /// path limits, the leg in progress's included.
    pub(super) fn set_limits(&mut self, settings: &Settings, reach: Reach) {
        self.reach = reach;
        self.protocol
            .set_limits(upload_limits(settings, self.origin, self.reach));
        if let Some(e) = &mut self.exec {
            e.set_limits(path_limits(settings, self.reach));
        }
    }

    /// A mission-protocol message from `peer` at wall time `now`.
    pub(super) fn handle(&mut self, peer: Peer, msg: In, now: Duration) {
        self.protocol.handle(peer, msg, now);
    }

    /// The protocol's next deadline (wall time).
    pub(super) fn poll_timeout(&self) -> Option<Duration> {
        self.protocol.poll_timeout()
    }

    /// Runs the protocol's timers when due at wall time `now`; returns whether they ran.
    pub(super) fn handle_timeout(&mut self, now: Duration) -> bool {
        let due = self.protocol.poll_timeout().is_some_and(|d| now >= d);
        if due {
            self.protocol.handle_timeout(now);
        }
        due
    }

    /// The protocol's next event (a mission replaced or cleared, an upload refused).
    pub(super) fn poll_event(&mut self) -> Option<Event> {
        self.protocol.poll_event()
    }

    /// The protocol's next message to a ground station. An ACCEPTED MISSION_ACK (an
    /// upload or a clear) waits until its change is on disk ([`Missions::persisted`]).
    pub(super) fn poll_transmit(&mut self) -> Option<(Peer, Out)> {
        if let Some(m) = self.released.pop_front() {
            return Some(m);
        }
        loop {
            let (peer, out) = self.protocol.poll_transmit()?;
            let accepted = matches!(
                out,
                Out::Ack {
                    result: MissionResult::Accepted,
                    ..
                }
            );
            if accepted && (self.dirty || self.writing) {
                self.held.push((peer, out));
                continue;
            }
            return Some((peer, out));
        }
    }

    /// The outcome of the write [`Missions::take_persist`] gave: `written`, the held ACKs
    /// go out; not, the mission and origin go back to what the disk holds and the held
    /// ACKs become MAV_MISSION_ERROR. Returns whether it went back.
    pub(super) fn persisted(&mut self, written: bool, settings: &Settings) -> bool {
        self.writing = false;
        let held = std::mem::take(&mut self.held);
        let failed = !written;
        if failed {
            let durable = self.durable.clone();
            self.origin = durable.origin;
            // What was on disk passed these checks when it was stored.
            if self.restore(durable, settings).is_err() {
                self.protocol = Protocol::new(
                    Mission::default(),
                    upload_limits(settings, self.origin, self.reach),
                );
                self.protocol.set_home(self.home);
                self.exec = None;
            }
            self.dirty = false;
        } else {
            self.durable = Stored {
                mission: self.protocol.mission().clone(),
                origin: self.origin,
            };
        }
        for (peer, mut out) in held {
            if failed && let Out::Ack { result, .. } = &mut out {
                *result = MissionResult::Error;
            }
            self.released.push_back((peer, out));
        }
        failed
    }

    /// The protocol stored a new mission (or none): the executor restarts from it.
    /// Returns its number of items and its id.
    pub(super) fn replaced(&mut self, settings: &Settings) -> (usize, u32) {
        let m = self.protocol.mission();
        let (n, id) = (m.items.len(), m.opaque_id);
        self.exec =
            (n > 0).then(|| Executor::new(m, self.origin, path_limits(settings, self.reach)));
        self.dirty = true;
        (n, id)
    }

    /// Replaces the stored mission with `items` (stored form: no home), checked as an
    /// upload is, an error naming the item's wire sequence; `origin` replaces the current
    /// one when given (and is kept only when the mission is). The protocol reports the
    /// new mission as an event.
    pub(super) fn load(
        &mut self,
        items: Vec<Item>,
        origin: Option<Origin>,
        settings: &Settings,
    ) -> Result<(), Denial> {
        let keep = self.origin;
        if origin.is_some() {
            self.origin = origin;
        }
        self.protocol
            .set_limits(upload_limits(settings, self.origin, self.reach));
        if let Err((seq, result)) = self.protocol.load(items) {
            self.origin = keep;
            self.protocol
                .set_limits(upload_limits(settings, self.origin, self.reach));
            return Err(Denial::BadItem { seq, result });
        }
        Ok(())
    }

    /// Whether a change to `settings` and `origin` keeps the stored mission valid: the
    /// mission passes an upload's check with them, or it did not pass with the current
    /// ones either (then this change is not what breaks it). A change that breaks it is
    /// refused by the caller: the mission would be dropped at the next start. The error
    /// names the first item, in wire numbers.
    pub(super) fn still_valid(
        &self,
        settings: &Settings,
        origin: Option<Origin>,
        current: &Settings,
    ) -> Result<(), String> {
        let items = &self.protocol.mission().items;
        let now = upload_limits(current, self.origin, self.reach);
        if mission::items::check_mission(items, &now).is_err() {
            return Ok(());
        }
        let limits = upload_limits(settings, origin, self.reach);
        mission::items::check_mission(items, &limits).map_err(|(i, result)| {
            format!(
                "item {} of the stored mission would be {result:?}",
                wire_seq(i)
            )
        })
    }

    /// Restores a persisted mission with its id and origin (the current origin when it
    /// has none), checked as an upload is, an error naming the item's wire sequence.
    pub(super) fn restore(&mut self, stored: Stored, settings: &Settings) -> Result<(), Denial> {
        let limits = upload_limits(settings, stored.origin.or(self.origin), self.reach);
        mission::items::check_mission(&stored.mission.items, &limits).map_err(|(i, result)| {
            Denial::BadItem {
                seq: wire_seq(i),
                result,
            }
        })?;
        self.origin = limits.origin;
        self.durable = Stored {
            mission: stored.mission.clone(),
            origin: self.origin,
        };
        self.protocol = Protocol::new(stored.mission, limits);
        self.protocol.set_home(self.home);
        let m = self.protocol.mission();
        self.exec = (!m.items.is_empty())
            .then(|| Executor::new(m, self.origin, path_limits(settings, self.reach)));
        Ok(())
    }

    /// The stored mission and origin, when they changed since the last call; the
    /// caller writes them and reports with [`Missions::persisted`].
    pub(super) fn take_persist(&mut self) -> Option<Stored> {
        let stored = std::mem::take(&mut self.dirty).then(|| Stored {
            mission: self.protocol.mission().clone(),
            origin: self.origin,
        })?;
        self.writing = true;
        Some(stored)
    }

    /// A new origin: `None` when it is the current one; otherwise whether the executor
    /// restarted (the mission has global items, which now mean other places).
    pub(super) fn set_origin(&mut self, origin: Origin, settings: &Settings) -> Option<bool> {
        if self.origin == Some(origin) {
            return None;
        }
        self.origin = Some(origin);
        self.protocol
            .set_limits(upload_limits(settings, self.origin, self.reach));
        self.dirty = true;
        let global = self
            .protocol
            .mission()
            .items
            .iter()
            .any(|it| mission::items::Frame::from_id(it.frame).is_some_and(|f| f.is_global()));
        if global {
            let m = self.protocol.mission();
            self.exec = Some(Executor::new(
                m,
                self.origin,
                path_limits(settings, self.reach),
            ));
        }
        Some(global)
    }

    /// MISSION_CURRENT's content, the current item as a wire sequence (ArduPilot's
    /// `total` is the stored items, home not counted); `flying` when armed in AUTO.
    pub(super) fn progress(&self, flying: bool) -> Progress {
        let mission_id = self.protocol.mission().opaque_id;
        match &self.exec {
            None => Progress {
                seq: 0,
                total: 0,
                state: None,
                flying: false,
                mission_id,
            },
            Some(e) => Progress {
                seq: wire_seq(e.current().min(e.total().saturating_sub(1))),
                total: e.total(),
                state: Some(e.state()),
                flying,
                mission_id,
            },
        }
    }

    /// Makes the item of wire sequence `seq` current at `t` (s) from the reference
    /// position `pos` (m); with `reset` the executor starts over first (jump counters
    /// too), started again when `flying`. Sequence 0, the home, is the first item with
    /// `reset`, as ArduPilot's AP_Mission::set_current_cmd(0) restarts the mission.
    pub(super) fn set_current(
        &mut self,
        seq: u16,
        reset: bool,
        t: f64,
        pos: [f64; 3],
        flying: bool,
        settings: &Settings,
    ) -> Result<(), Denial> {
        let exec = self.exec.as_mut().ok_or(Denial::NoMission)?;
        if seq > exec.total() {
            return Err(Denial::NoSuchItem {
                seq,
                total: exec.total(),
            });
        }
        let (index, reset) = match stored_seq(seq) {
            None => (0, true),
            Some(i) => (i, reset),
        };
        if reset {
            *exec = Executor::new(
                self.protocol.mission(),
                self.origin,
                path_limits(settings, self.reach),
            );
            if flying {
                exec.start(t, pos);
            }
        }
        exec.set_current(index, t, pos);
        Ok(())
    }

    /// Starts or resumes the executor at `t` (s) from the reference position `pos` (m)
    /// and heading `heading` (rad).
    pub(super) fn start(&mut self, t: f64, pos: [f64; 3], heading: f64) {
        if let Some(e) = &mut self.exec {
            e.set_heading(heading);
            e.start(t, pos);
        }
    }

    /// Pauses the executor (the current item is kept for a resume).
    pub(super) fn pause(&mut self) {
        if let Some(e) = &mut self.exec {
            e.pause();
        }
    }

    /// The executor's target at `t` (s) for the estimated position `est` (m).
    pub(super) fn step(&mut self, t: f64, est: &[f64; 3]) -> Option<Target> {
        self.exec.as_mut()?.step(t, est)
    }

    /// MAV_CMD_DO_CHANGE_SPEED in AUTO: the mission's horizontal speed (m/s), or its
    /// vertical one with `vertical`, from the leg in progress on.
    pub(super) fn set_speed(&mut self, speed: f64, vertical: bool) {
        if let Some(e) = &mut self.exec {
            e.set_speed(speed, vertical);
        }
    }

    /// The executor's next event.
    pub(super) fn poll_exec_event(&mut self) -> Option<ExecEvent> {
        self.exec.as_mut().and_then(Executor::poll_event)
    }
}
