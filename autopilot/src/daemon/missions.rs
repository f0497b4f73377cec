//! Missions in the daemon: the mission protocol's messages in and out, the stored
//! mission and its origin, AUTO (the executor's targets fed to the reference shaper),
//! MISSION_CURRENT and MISSION_ITEM_REACHED.
//!
//! The executor runs only while armed in AUTO, on the vehicle clock; the protocol's
//! timers run on the wall clock (a ground station lives in wall time).

use std::time::Duration;

use mission::executor::{Event as ExecEvent, Executor, PathLimits};
use mission::items::{Item, Limits};
use mission::protocol::{Event, In, Peer, Protocol};
use mission::{Mission, Origin};
use model::wrap_angle;

use super::core::Autopilot;
use super::io::{Dest, LinkId, Out, Progress, Severity};
use super::modes::FlightMode;
use super::params::Settings;
use guidance::shaper::Target;

/// What is persisted: the mission and the origin its global items refer to.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Stored {
    /// The mission.
    pub mission: Mission,
    /// The origin of global frames when it was stored.
    pub origin: Option<Origin>,
}

/// What uploads are checked against with `settings` and `origin`: the deepest point is
/// min(MIS_MAX_DEPTH, DEPTH_MAX).
pub(super) fn upload_limits(settings: &Settings, origin: Option<Origin>) -> Limits {
    Limits {
        max_depth: settings.mission.max_depth.min(settings.limits.max_depth),
        max_distance: settings.mission.max_distance,
        origin,
    }
}

impl Autopilot {
    /// What uploads are checked against.
    pub(super) fn mission_limits(&self) -> Limits {
        upload_limits(&self.settings, self.origin)
    }

    /// What missions are flown with.
    pub(super) fn path_limits(&self) -> PathLimits {
        let r = &self.settings.reference;
        PathLimits {
            speed_xy: self.settings.mission.speed,
            speed_z: r.max_speed_z,
            accel_xy: r.max_accel_xy,
            accel_z: r.max_accel_z,
            jerk: r.max_jerk,
            bandwidth: r.bandwidth,
            radius: self.settings.mission.acceptance_radius,
        }
    }

    /// A mission-protocol message from `link`, sent by (system, component).
    pub(super) fn handle_mission(
        &mut self,
        link: LinkId,
        source: (u8, u8),
        msg: In,
        now: Duration,
    ) {
        let peer = Peer {
            link,
            system: source.0,
            component: source.1,
        };
        self.missions.handle(peer, msg, now);
        self.flush_missions();
    }

    /// Routes what the protocol produced.
    pub(super) fn flush_missions(&mut self) {
        while let Some(ev) = self.missions.poll_event() {
            match ev {
                Event::Replaced | Event::Cleared => self.mission_changed(),
                Event::UploadFailed(result, seq) => self.say(
                    Severity::Warning,
                    format!(
                        "Mission upload refused at item {seq}: {result:?}; previous mission kept"
                    ),
                ),
            }
        }
        while let Some((peer, msg)) = self.missions.poll_transmit() {
            self.send(
                Dest::Link(peer.link),
                Out::Mission {
                    target: (peer.system, peer.component),
                    msg,
                },
            );
        }
    }

    fn mission_changed(&mut self) {
        let m = self.missions.mission();
        let (n, id) = (m.items.len(), m.opaque_id);
        self.exec = (n > 0).then(|| Executor::new(m, self.origin, self.path_limits()));
        self.mission_dirty = true;
        if n == 0 {
            self.say(Severity::Info, "Mission cleared");
        } else {
            self.say(
                Severity::Info,
                format!("Mission of {n} items stored (id {id})"),
            );
        }
        if self.mode == FlightMode::Auto {
            let t = self.vehicle_time();
            self.enter_mode(FlightMode::PosHold, t);
            self.say(
                Severity::Warning,
                "Mission changed during AUTO: holding position",
            );
        }
        self.send_mission_current();
    }

    /// Replaces the stored mission (a file at start, or the persisted one), checked as
    /// an upload is; `origin` replaces the configured one when given.
    pub fn load_mission(&mut self, items: Vec<Item>, origin: Option<Origin>) -> Result<(), String> {
        let keep = self.origin;
        if origin.is_some() {
            self.origin = origin;
        }
        self.missions.set_limits(self.mission_limits());
        if let Err((seq, e)) = self.missions.load(items) {
            self.origin = keep;
            self.missions.set_limits(self.mission_limits());
            return Err(format!("item {seq}: {e:?}"));
        }
        self.flush_missions();
        Ok(())
    }

    /// Restores a persisted mission with its id and origin, checked as an upload is.
    pub fn restore_mission(&mut self, stored: Stored) -> Result<(), String> {
        let limits = Limits {
            origin: stored.origin.or(self.origin),
            ..self.mission_limits()
        };
        mission::items::check_mission(&stored.mission.items, &limits)
            .map_err(|(seq, e)| format!("item {seq}: {e:?}"))?;
        self.origin = limits.origin;
        self.missions = Protocol::new(stored.mission, limits);
        let m = self.missions.mission();
        self.exec =
            (!m.items.is_empty()).then(|| Executor::new(m, self.origin, self.path_limits()));
        Ok(())
    }

    /// The stored mission and origin, when they changed since the last call (to be
    /// written before the next output goes out, so an accepted upload is on disk before
    /// its MISSION_ACK).
    pub fn poll_persist_mission(&mut self) -> Option<Stored> {
        std::mem::take(&mut self.mission_dirty).then(|| Stored {
            mission: self.missions.mission().clone(),
            origin: self.origin,
        })
    }

    /// The stored mission.
    pub fn mission(&self) -> &Mission {
        self.missions.mission()
    }

    /// SET_GPS_GLOBAL_ORIGIN.
    pub(super) fn set_origin(&mut self, origin: Origin) {
        if !((-90.0..=90.0).contains(&origin.lat) && (-180.0..=180.0).contains(&origin.lon)) {
            self.say(
                Severity::Warning,
                format!(
                    "Origin refused: {} {} is not a latitude and longitude",
                    origin.lat, origin.lon
                ),
            );
            return;
        }
        if self.origin != Some(origin) {
            self.origin = Some(origin);
            self.missions.set_limits(self.mission_limits());
            self.mission_dirty = true;
            let global =
                self.missions.mission().items.iter().any(|it| {
                    mission::items::Frame::from_id(it.frame).is_some_and(|f| f.is_global())
                });
            if global {
                // Global items now mean other places: fly them from the new origin.
                let m = self.missions.mission();
                self.exec = Some(Executor::new(m, self.origin, self.path_limits()));
                if self.mode == FlightMode::Auto {
                    let t = self.vehicle_time();
                    self.enter_mode(FlightMode::PosHold, t);
                    self.say(
                        Severity::Warning,
                        "Origin changed during AUTO: holding position",
                    );
                }
            }
            self.say(
                Severity::Info,
                format!("Origin set to {:.7} {:.7}", origin.lat, origin.lon),
            );
        }
        self.send_origin(Dest::AllGcs);
    }

    pub(super) fn send_origin(&mut self, dest: Dest) {
        if let Some(origin) = self.origin {
            let t_us = self.last.map_or(0, |l| l.time_usec);
            self.send(dest, Out::Origin { origin, t_us });
        }
    }

    /// MISSION_CURRENT's content.
    pub(super) fn mission_progress(&self) -> Progress {
        let mission_id = self.missions.mission().opaque_id;
        match &self.exec {
            None => Progress {
                seq: 0,
                total: 0,
                state: None,
                flying: false,
                mission_id,
            },
            Some(e) => Progress {
                seq: e.current().min(e.total().saturating_sub(1)),
                total: e.total(),
                state: Some(e.state()),
                flying: self.mode == FlightMode::Auto && self.armed,
                mission_id,
            },
        }
    }

    pub(super) fn send_mission_current(&mut self) {
        let p = self.mission_progress();
        self.send(Dest::AllGcs, Out::MissionCurrent(p));
    }

    fn reference_position(&self) -> [f64; 3] {
        let r = self.debug_reference();
        [r.pos[0], r.pos[1], r.pos[2]]
    }

    /// MISSION_SET_CURRENT and MAV_CMD_DO_SET_MISSION_CURRENT (with `reset`, the jump
    /// counters start over).
    pub(super) fn set_mission_current(&mut self, seq: u16, reset: bool) -> Result<(), String> {
        let t = self.vehicle_time();
        let pos = self.reference_position();
        let flying = self.mode == FlightMode::Auto && self.armed;
        let (origin, limits) = (self.origin, self.path_limits());
        let mission = self.missions.mission();
        let exec = self.exec.as_mut().ok_or("no mission stored")?;
        if seq >= exec.total() {
            return Err(format!(
                "item {seq} does not exist ({} items)",
                exec.total()
            ));
        }
        if reset {
            *exec = Executor::new(mission, origin, limits);
            if flying {
                exec.start(t, pos);
            }
        }
        exec.set_current(seq, t, pos);
        self.drain_mission_events();
        Ok(())
    }

    /// Starts or resumes the mission (entering AUTO, or arming in AUTO).
    pub(super) fn resume_mission(&mut self, t: f64) {
        if !self.armed {
            return;
        }
        let pos = self.reference_position();
        if let Some(e) = &mut self.exec {
            e.start(t, pos);
        }
        self.drain_mission_events();
    }

    /// Leaving AUTO: the current item is kept for a resume.
    pub(super) fn pause_mission(&mut self) {
        if let Some(e) = &mut self.exec {
            e.pause();
        }
        self.send_mission_current();
    }

    /// One control period in AUTO: the executor's target into the shaper.
    pub(super) fn mission_step(&mut self, t: f64) {
        let est = self.control.estimate().pos;
        let (Some(exec), Some(shaper)) = (self.exec.as_mut(), self.shaper.as_mut()) else {
            return;
        };
        if let Some(target) = exec.step(t, &[est[0], est[1], est[2]]) {
            for i in 0..3 {
                shaper.set_target(
                    i,
                    t,
                    Target {
                        pos: target.pos[i],
                        vel: target.vel[i],
                        acc: target.acc[i],
                        t0: t,
                    },
                );
            }
            if let Some(yaw) = target.yaw {
                let current = shaper.target(3).at(t)[0];
                let wanted = current + wrap_angle(yaw - current);
                if wanted != current {
                    shaper.set_target(3, t, Target::hold(wanted, t));
                }
            }
        }
        self.drain_mission_events();
    }

    fn drain_mission_events(&mut self) {
        while let Some(ev) = self.exec.as_mut().and_then(Executor::poll_event) {
            match ev {
                ExecEvent::Reached(seq) => {
                    tracing::info!("mission item {seq} reached");
                    self.send(Dest::AllGcs, Out::ItemReached { seq });
                }
                ExecEvent::Current(_) => self.send_mission_current(),
                ExecEvent::Finished => self.mission_finished(),
                ExecEvent::Text(text) => self.say(Severity::Info, text),
            }
        }
    }

    /// The end of the mission: POSHOLD at the last point.
    fn mission_finished(&mut self) {
        let t = self.vehicle_time();
        let hold: Option<[f64; 4]> = self
            .shaper
            .as_ref()
            .map(|s| std::array::from_fn(|i| s.target(i).at(t)[0]));
        self.enter_mode(FlightMode::PosHold, t);
        if let (Some(hold), Some(s)) = (hold, self.shaper.as_mut()) {
            for (i, p) in hold.into_iter().enumerate() {
                s.set_target(i, t, Target::hold(p, t));
            }
        }
        self.say(
            Severity::Info,
            "Mission complete: holding the last point (POSHOLD)",
        );
        self.send_mission_current();
    }
}
