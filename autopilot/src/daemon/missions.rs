//! Missions in the daemon: the mission protocol's messages in and out, the stored
//! mission and its origin, AUTO (the executor's targets fed to the reference),
//! MISSION_CURRENT and MISSION_ITEM_REACHED. What is stored and flown is
//! [`Missions`](super::mission_state::Missions)'s; this file routes its events. RTL's
//! return ([`Rtl`](super::rtl::Rtl)) is fed to the reference here the same way; it
//! leaves the mission alone.
//!
//! * A new mission (upload, clear, load) during AUTO, or a new origin during AUTO for a
//!   mission with global items, becomes POSHOLD where the vehicle is.
//! * The executor runs only while armed in AUTO, on the vehicle clock; at the end of the
//!   mission the vehicle holds the last point in POSHOLD.
//! * The return runs only while armed in RTL; at its end the vehicle holds the surface
//!   at home, still in RTL.
//! * The protocol's timers run on the wall clock (a ground station lives in wall time).
//! * Item numbers in messages and texts are wire sequences (home 0, the items from 1),
//!   as ArduPilot numbers them; the executor's are stored indices, converted here.

use std::time::Duration;

use mission::executor::Event as ExecEvent;
use mission::home::wire_seq;
use mission::items::Item;
use mission::protocol::{Event, In, Peer};
use mission::{Mission, Origin};
use model::wrap_angle;

use super::core::Autopilot;
use super::denial::Denial;
use super::io::{Dest, LinkId, Out, Progress, Severity};
use super::mission_state::{Stored, path_limits};
use super::modes::FlightMode;
use guidance::shaper::Target;
use mission::executor::Target as PathTarget;

impl Autopilot {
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
                Event::UploadFailed(result, seq) => {
                    let home = if seq == 0 { " (home)" } else { "" };
                    self.say(
                        Severity::Warning,
                        format!(
                            "Mission upload refused at item {seq}{home}: {result:?}; previous mission kept"
                        ),
                    );
                }
                Event::Unflyable(why, seq) => {
                    self.say(
                        Severity::Warning,
                        format!("Mission refused: item {seq}: {why}; previous mission kept"),
                    );
                }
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
        let (n, id) = self.missions.replaced(&self.settings);
        if n == 0 {
            self.say(Severity::Info, "Mission cleared");
        } else {
            self.say(
                Severity::Info,
                format!("Mission of {n} items stored (id {id})"),
            );
        }
        if self.mode() == FlightMode::Auto {
            let t = self.vehicle_time();
            self.enter_mode(FlightMode::PosHold, t);
            self.say(
                Severity::Warning,
                "Mission changed during AUTO: holding position",
            );
        }
        self.send_mission_current();
    }

    /// Replaces the stored mission with `items` (a file at start; stored form, no home),
    /// checked as an upload is; `origin` replaces the configured one when given.
    pub fn load_mission(&mut self, items: Vec<Item>, origin: Option<Origin>) -> Result<(), Denial> {
        self.missions.load(items, origin, &self.settings)?;
        self.flush_missions();
        Ok(())
    }

    /// Restores a persisted mission with its id and origin, checked as an upload is.
    pub fn restore_mission(&mut self, stored: Stored) -> Result<(), Denial> {
        self.missions.restore(stored, &self.settings)
    }

    /// The stored mission and origin, when they changed since the last call: the I/O
    /// layer writes them and reports with [`Autopilot::handle_mission_persisted`]; the
    /// upload's (or clear's) MISSION_ACK waits for that.
    pub fn poll_persist_mission(&mut self) -> Option<Stored> {
        self.missions.take_persist()
    }

    /// The outcome of writing what [`Autopilot::poll_persist_mission`] gave: the held
    /// MISSION_ACK goes out ACCEPTED, or (an error) MAV_MISSION_ERROR with the mission
    /// and origin back to what the disk holds and a STATUSTEXT with the reason.
    pub fn handle_mission_persisted(&mut self, result: Result<(), String>) {
        if self.missions.persisted(result.is_ok(), &self.settings) {
            let why = result.err().unwrap_or_default();
            self.say(
                Severity::Error,
                format!("Mission not saved ({why}): the stored one kept"),
            );
            self.send_mission_current();
        }
        self.flush_missions();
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
        // An origin that puts a global item of the stored mission out of bounds would
        // drop it at the next start: refused.
        if let Err(why) = self
            .missions
            .still_valid(&self.settings, Some(origin), &self.settings)
        {
            self.say(
                Severity::Warning,
                format!("Origin refused: {why}: clear or change the mission first"),
            );
            return;
        }
        let moved = self.missions.set_origin(origin, &self.settings);
        // Home stays where it is in the local frame; its latitude and longitude move.
        self.sync_home_item();
        if let Some(restarted) = moved {
            // Global items now mean other places: fly them from the new origin.
            if restarted && self.mode() == FlightMode::Auto {
                let t = self.vehicle_time();
                self.enter_mode(FlightMode::PosHold, t);
                self.say(
                    Severity::Warning,
                    "Origin changed during AUTO: holding position",
                );
            }
            self.say(
                Severity::Info,
                format!("Origin set to {:.7} {:.7}", origin.lat, origin.lon),
            );
        }
        self.send_origin(Dest::AllGcs);
    }

    pub(super) fn send_origin(&mut self, dest: Dest) {
        if let Some(origin) = self.missions.origin() {
            let t_us = self.nav.time_usec();
            self.send(dest, Out::Origin { origin, t_us });
        }
    }

    /// Armed in AUTO.
    fn flying_mission(&self) -> bool {
        self.mode() == FlightMode::Auto && self.failsafes.armed()
    }

    /// MISSION_CURRENT's content.
    pub(super) fn mission_progress(&self) -> Progress {
        self.missions.progress(self.flying_mission())
    }

    pub(super) fn send_mission_current(&mut self) {
        let p = self.mission_progress();
        self.send(Dest::AllGcs, Out::MissionCurrent(p));
    }

    /// The reference position (m).
    fn reference_position(&self) -> [f64; 3] {
        let r = self.debug_reference();
        [r.pos[0], r.pos[1], r.pos[2]]
    }

    /// MISSION_SET_CURRENT and MAV_CMD_DO_SET_MISSION_CURRENT, `seq` a wire sequence
    /// (0 restarts from the first item; with `reset`, the jump counters start over).
    pub(super) fn set_mission_current(&mut self, seq: u16, reset: bool) -> Result<(), Denial> {
        let t = self.vehicle_time();
        let pos = self.reference_position();
        let flying = self.flying_mission();
        self.missions
            .set_current(seq, reset, t, pos, flying, &self.settings)?;
        self.drain_mission_events();
        Ok(())
    }

    /// Starts or resumes the mission at vehicle time `t` (s) (entering AUTO, or arming
    /// in AUTO).
    pub(super) fn resume_mission(&mut self, t: f64) {
        if !self.failsafes.armed() {
            return;
        }
        let pos = self.reference_position();
        // The heading the first leg turns from: the reference's (else the estimate's).
        let heading = self
            .guidance
            .target(3, t)
            .map_or(self.nav.estimate().pos[3], |[h, ..]| h);
        self.missions.start(t, pos, heading);
        self.drain_mission_events();
    }

    /// Leaving AUTO: the current item is kept for a resume.
    pub(super) fn pause_mission(&mut self) {
        self.missions.pause();
        self.send_mission_current();
    }

    /// One control period in AUTO at vehicle time `t` (s): the executor's target into
    /// the reference.
    pub(super) fn mission_step(&mut self, t: f64) {
        if !self.guidance.has_reference() {
            return;
        }
        let est = self.nav.estimate().pos;
        if let Some(target) = self.missions.step(t, &[est[0], est[1], est[2]]) {
            self.follow(t, &target);
        }
        self.drain_mission_events();
    }

    /// Starts RTL's return at vehicle time `t` (s) from the reference position, when
    /// armed (entering RTL, or arming in RTL) and home is set (`set_mode` refuses RTL
    /// without one).
    pub(super) fn start_return(&mut self, t: f64) {
        let Some(home) = self.services.home() else {
            return;
        };
        if self.failsafes.armed() {
            let pos = self.reference_position();
            let limits = path_limits(&self.settings, self.reach());
            self.rtl.start(t, pos, home, limits);
        }
    }

    /// One control period in RTL at vehicle time `t` (s): the return's target into the
    /// reference, and a STATUSTEXT when it reaches the surface at home.
    pub(super) fn rtl_step(&mut self, t: f64) {
        if !self.guidance.has_reference() {
            return;
        }
        let est = self.nav.estimate().pos;
        if let Some((target, arrived)) = self.rtl.step(t, &[est[0], est[1], est[2]]) {
            self.follow(t, &target);
            if arrived {
                self.say(Severity::Info, "RTL: home reached, on the surface");
            }
        }
    }

    /// A path's target at `t` (s) into the reference: x, y, z with their velocity and
    /// acceleration, and the heading when the path sets one (turned the shortest way).
    fn follow(&mut self, t: f64, target: &PathTarget) {
        for i in 0..3 {
            self.guidance.set_target(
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
        if let (Some(yaw), Some([current, ..])) = (target.yaw, self.guidance.target(3, t)) {
            let wanted = current + wrap_angle(yaw - current);
            if wanted != current {
                self.guidance.set_target(3, t, Target::hold(wanted, t));
            }
        }
    }

    fn drain_mission_events(&mut self) {
        while let Some(ev) = self.missions.poll_exec_event() {
            match ev {
                ExecEvent::Reached(index) => {
                    let seq = wire_seq(index);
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
        let hold = self.guidance.target_positions(t);
        self.enter_mode(FlightMode::PosHold, t);
        if let Some(hold) = hold {
            self.guidance.hold_at(t, hold);
        }
        self.say(
            Severity::Info,
            "Mission complete: holding the last point (POSHOLD)",
        );
        self.send_mission_current();
    }
}
