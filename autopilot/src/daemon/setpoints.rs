//! SET_POSITION_TARGET_LOCAL_NED, SET_POSITION_TARGET_GLOBAL_INT, MAV_CMD_DO_REPOSITION
//! and MAV_CMD_DO_CHANGE_SPEED: what the ground station asks the reference to do,
//! checked against the vehicle's limits first.
//!
//! In GUIDED, a position target (positions, and a yaw, with no velocity, acceleration
//! or yaw rate) is flown along the straight line to it within the reference limits and
//! held until another target replaces it, as ArduSub keeps a position target; a target
//! with a velocity, an acceleration or a yaw rate is a stream, held after `SP_TIMEOUT`
//! without a new one, as ArduSub's velocity targets time out. A global target is put
//! about the origin (flat earth), altitude negative below the surface.

use model::wrap_angle;

use super::core::Autopilot;
use super::denial::Denial;
use super::io::{Dest, Global, GlobalSetpoint, LinkId, Out, Setpoint, Severity};
use super::modes::FlightMode;
use super::setpoint_check::{SetpointBounds, check_setpoint};
use guidance::shaper::Target;
use mission::items::{Frame, Item, MissionResult};
use mission::protocol::{MissionType, Out as MissionOut};

/// The horizontal distance (m) beyond which a GUIDED leg without a yaw turns to face
/// its end, as the mission's legs do (and ArduSub's default WP_YAW_BEHAVIOR).
const FACE_BEYOND: f64 = 0.5;

impl Autopilot {
    /// MAV_CMD_DO_CHANGE_SPEED, within the vehicle's top speed (above it: DENIED with
    /// the reason, nothing changes); -1 changes nothing. In AUTO it is the mission's
    /// speed, horizontal (types 0, 1) or vertical (2, 3), from the leg in progress on,
    /// each leg flown within what the thrust holds (the STATUSTEXT says when that is
    /// slower);
    /// in the other modes REF_VEL_XY or REF_VEL_Z, GUIDED's speeds (its leg in progress
    /// too), as ArduSub's one waypoint speed serves AUTO and GUIDED alike.
    pub(super) fn change_speed(&mut self, kind: u32, speed: f64) -> Result<(), Denial> {
        if speed == -1.0 {
            return Ok(());
        }
        let l = &self.settings.limits;
        let (axis, top) = match kind {
            0 | 1 => ("horizontal", l.top_speed_xy),
            2 | 3 => ("vertical", l.top_speed_z),
            k => return Err(Denial::UnknownSpeedType(k)),
        };
        if !(speed.is_finite() && speed >= 1e-3) {
            return Err(Denial::NotASpeed(speed));
        }
        let max = top.min(100.0);
        if speed > max {
            return Err(Denial::AboveTopSpeed { speed, axis, max });
        }
        if self.mode() == FlightMode::Auto {
            self.missions.set_speed(speed, kind >= 2);
            // As the parameter came, in f32 (0.8, not 0.800000011920929).
            let mut text = format!("Mission {axis} speed {} m/s", speed as f32);
            let reach = self.reach();
            let flown = if kind >= 2 {
                reach.up.min(reach.down)
            } else {
                reach.xy
            };
            if speed > flown {
                text += &format!(" (flown at up to {flown:.2}: thrust)");
            }
            self.say(Severity::Info, text);
            return Ok(());
        }
        match kind {
            0 | 1 => self.settings.reference.max_speed_xy = speed,
            _ => self.settings.reference.max_speed_z = speed,
        }
        self.apply_settings();
        Ok(())
    }

    /// What a setpoint is checked against in the current mode.
    fn setpoint_bounds(&self) -> SetpointBounds {
        let (r, l) = (&self.settings.reference, &self.settings.limits);
        SetpointBounds {
            depth: (l.min_depth, l.max_depth),
            max_distance: self.settings.mission.max_distance,
            speed: [r.max_speed_xy, r.max_speed_xy, r.max_speed_z],
            accel: [r.max_accel_xy, r.max_accel_xy, r.max_accel_z],
            yaw_rate: r.max_yaw_rate,
            horizon: (self.mode() == FlightMode::Guided).then_some(self.settings.setpoints.timeout),
        }
    }

    /// GUIDED, each control period at vehicle time `t` (s): the position target's leg
    /// into the reference.
    pub(super) fn guided_step(&mut self, t: f64) {
        self.guidance.leg_step(t);
    }

    /// SET_POSITION_TARGET_LOCAL_NED in GUIDED (every axis) and ALT_HOLD (z and yaw):
    /// the whole message is checked ([`check_setpoint`]) before any axis changes.
    pub(super) fn handle_setpoint(&mut self, sp: &Setpoint) {
        let axes: [bool; 4] = match self.mode() {
            FlightMode::Guided => [true; 4],
            FlightMode::AltHold => [false, false, true, true],
            _ => return,
        };
        if !sp.local_ned {
            self.say(
                Severity::Warning,
                "Setpoint refused: only MAV_FRAME_LOCAL_NED is supported",
            );
            return;
        }
        let u = &sp.used;
        let guided = self.mode() == FlightMode::Guided;
        let streamed = u.vel.iter().chain(&u.acc).any(|v| *v) || u.yaw_rate;
        if guided && !streamed && u.pos.iter().any(|p| *p) {
            if let Err(e) = self.position_target(sp) {
                self.say(Severity::Warning, format!("Setpoint refused: {e}"));
            }
            return;
        }
        let t = self.vehicle_time();
        let targets: [Option<Target>; 3] = std::array::from_fn(|i| {
            let now_target = self.guidance.target(i, t)?;
            if !(axes[i] && (u.pos[i] || u.vel[i] || u.acc[i])) {
                return None;
            }
            Some(Target {
                pos: if u.pos[i] { sp.pos[i] } else { now_target[0] },
                vel: if u.vel[i] {
                    sp.vel[i]
                } else if u.pos[i] {
                    0.0
                } else {
                    now_target[1]
                },
                acc: if u.acc[i] { sp.acc[i] } else { 0.0 },
                t0: t,
            })
        });
        if let Err(e) = check_setpoint(sp, &self.setpoint_bounds(), &targets) {
            self.say(Severity::Warning, format!("Setpoint refused: {e}"));
            return;
        }
        if !self.guidance.has_reference() {
            return;
        }
        if guided && streamed {
            self.guidance.drop_leg(t);
        }
        for (i, target) in targets.into_iter().enumerate() {
            if let Some(target) = target {
                self.guidance.set_target(i, t, target);
            }
        }
        let turn = axes[3] && (u.yaw || u.yaw_rate);
        if let Some([current, ..]) = self.guidance.target(3, t).filter(|_| turn) {
            let target = Target {
                pos: if u.yaw {
                    current + wrap_angle(sp.yaw - current)
                } else {
                    current
                },
                vel: if u.yaw_rate { sp.yaw_rate } else { 0.0 },
                acc: 0.0,
                t0: t,
            };
            self.guidance.set_target(3, t, target);
        }
        if guided && streamed {
            self.guidance.setpoint_applied(t);
        }
    }

    /// A GUIDED position target: the positions `sp` gives (the others those of the
    /// target in force), checked, then flown as a straight leg from the reference and
    /// held; facing `sp`'s yaw, or the leg's end when it is farther than
    /// [`FACE_BEYOND`].
    fn position_target(&mut self, sp: &Setpoint) -> Result<(), Denial> {
        let t = self.vehicle_time();
        let reference = self.guidance.current().ok_or(Denial::NoReference)?;
        let goal = self.guidance.goal();
        let mut to = [0.0; 3];
        for (i, to) in to.iter_mut().enumerate() {
            *to = if sp.used.pos[i] {
                sp.pos[i]
            } else {
                match goal {
                    Some(g) => g[i],
                    None => self.guidance.target(i, t).ok_or(Denial::NoReference)?[0],
                }
            };
        }
        let targets = to.map(|p| Some(Target::hold(p, t)));
        check_setpoint(sp, &self.setpoint_bounds(), &targets).map_err(Denial::Target)?;
        let (dn, de) = (to[0] - reference.pos[0], to[1] - reference.pos[1]);
        let yaw = if sp.used.yaw {
            Some(sp.yaw)
        } else {
            (dn.hypot(de) > FACE_BEYOND).then(|| de.atan2(dn))
        };
        self.guidance.go_to(t, to, yaw);
        Ok(())
    }

    /// North, east and depth (m) of `place` about the origin, in a frame the daemon
    /// reads (`unsupported_frame` is `None`).
    fn place_about_origin(
        &self,
        place: Global,
        unsupported_frame: Option<u8>,
    ) -> Result<[f64; 3], Denial> {
        if let Some(f) = unsupported_frame {
            return Err(Denial::UnsupportedFrame(f));
        }
        let Global { lat, lon, alt } = place;
        if lat == 0.0 && lon == 0.0 {
            return Err(Denial::NoPlace);
        }
        if !((-90.0..=90.0).contains(&lat) && (-180.0..=180.0).contains(&lon) && alt.is_finite()) {
            return Err(Denial::NotAPlace { lat, lon, alt });
        }
        let origin = self.missions.origin().ok_or(Denial::NoOriginForTarget)?;
        let (north, east) = origin.to_local(lat, lon);
        Ok([north, east, -alt])
    }

    /// SET_POSITION_TARGET_GLOBAL_INT: in GUIDED as a local target at the place about
    /// the origin; in ALT_HOLD its altitude alone sets the depth (as ArduSub takes it
    /// there); refused with a STATUSTEXT in the other modes.
    pub(super) fn handle_global_setpoint(&mut self, g: &GlobalSetpoint) {
        let mode = self.mode();
        if !matches!(mode, FlightMode::Guided | FlightMode::AltHold) {
            let text = format!(
                "Setpoint refused: {} takes none (GUIDED does; ALT_HOLD its depth)",
                mode.name()
            );
            self.say(Severity::Warning, text);
            return;
        }
        let mut sp = g.setpoint;
        if mode == FlightMode::AltHold {
            sp.used.pos[0] = false;
            sp.used.pos[1] = false;
            sp.pos[2] = -g.alt;
        } else if sp.used.pos.iter().any(|p| *p) {
            let place = Global {
                lat: g.lat,
                lon: g.lon,
                alt: g.alt,
            };
            match self.place_about_origin(place, g.unsupported_frame) {
                Ok(pos) => sp.pos = pos,
                Err(e) => {
                    self.say(Severity::Warning, format!("Setpoint refused: {e}"));
                    return;
                }
            }
        }
        self.handle_setpoint(&sp);
    }

    /// MAV_CMD_DO_REPOSITION, as ArduSub's handler takes it: in GUIDED, or with
    /// `change_mode` (switching to GUIDED once the place is known good); the place
    /// about the origin becomes GUIDED's position target. Armed only: disarmed, the
    /// target would be forgotten at arming.
    pub(super) fn reposition(
        &mut self,
        change_mode: bool,
        unsupported_frame: Option<u8>,
        place: Global,
    ) -> Result<(), Denial> {
        let guided = self.mode() == FlightMode::Guided;
        if !guided && !change_mode {
            return Err(Denial::RepositionNotGuided);
        }
        if !self.failsafes.armed() {
            return Err(Denial::NotArmed);
        }
        let pos = self.place_about_origin(place, unsupported_frame)?;
        let sp = Setpoint::position(pos);
        let t = self.vehicle_time();
        let targets = pos.map(|p| Some(Target::hold(p, t)));
        check_setpoint(&sp, &self.setpoint_bounds(), &targets).map_err(Denial::Target)?;
        if !guided {
            self.set_mode(FlightMode::Guided.custom_mode())?;
        }
        self.position_target(&sp)
    }

    /// A guided item (MISSION_ITEM or MISSION_ITEM_INT with `current` 2, what
    /// QGroundControl's "Go to location" sends an ArduSub vehicle once in GUIDED), as
    /// ArduPilot's `handle_guided_request` takes it: in GUIDED, a NAV_WAYPOINT's place
    /// becomes the position target; answered MISSION_ACK ACCEPTED, or ERROR with the
    /// reason in a STATUSTEXT. The stored mission does not change.
    pub(super) fn guided_item(&mut self, link: LinkId, source: (u8, u8), item: &Item) {
        let result = match self.guided_item_target(item) {
            Ok(()) => MissionResult::Accepted,
            Err(e) => {
                self.say(Severity::Warning, format!("Guided item refused: {e}"));
                MissionResult::Error
            }
        };
        let msg = MissionOut::Ack {
            result,
            opaque_id: self.missions.mission().opaque_id,
            mission_type: MissionType::Mission,
        };
        let out = Out::Mission {
            target: source,
            msg,
        };
        self.send(Dest::Link(link), out);
    }

    fn guided_item_target(&mut self, item: &Item) -> Result<(), Denial> {
        if self.mode() != FlightMode::Guided {
            return Err(Denial::GuidedItemNotGuided);
        }
        if !self.failsafes.armed() {
            return Err(Denial::NotArmed);
        }
        if item.command != mission::items::Command::Waypoint.id() {
            return Err(Denial::GuidedItemCommand(item.command));
        }
        let pos = match Frame::from_id(item.frame) {
            Some(Frame::LocalNed) => [
                f64::from(item.x) * 1e-4,
                f64::from(item.y) * 1e-4,
                f64::from(item.z),
            ],
            Some(f) if f.is_global() => {
                let place = Global {
                    lat: f64::from(item.x) * 1e-7,
                    lon: f64::from(item.y) * 1e-7,
                    alt: f64::from(item.z),
                };
                self.place_about_origin(place, None)?
            }
            _ => return Err(Denial::UnsupportedFrame(item.frame)),
        };
        let sp = Setpoint::position(pos);
        self.position_target(&sp)
    }
}
