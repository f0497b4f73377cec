//! Ground-station input: commands, modes, setpoints, sticks, parameters, as the
//! daemon's own types ([`GcsInput`], [`Command`]); each command is acknowledged with
//! the id it came with, and a retransmission is answered from [`CachedAck`].

use std::time::Duration;

use model::wrap_angle;

use super::commands::{AckResult, CachedAck, Command, CommandId, CommandRequest, Message};
use super::core::Autopilot;
use super::denial::Denial;
use super::io::{Dest, FtpError, GcsInput, Global, LinkId, Out, Severity};
use super::modes::FlightMode;
use super::telemetry::{OnDemand, Stream};
use guidance::shaper::Target;

impl Autopilot {
    /// A decoded message from ground-station link `link`, sent by (system, component).
    pub fn handle_gcs(&mut self, link: LinkId, source: (u8, u8), input: GcsInput, now: Duration) {
        self.now = now;
        if source.0 == self.system_id && !matches!(input, GcsInput::Heartbeat { gcs: true }) {
            // Our own messages echoed back by a router.
            return;
        }
        if self.refused_not_owner(link, source, &input) {
            return;
        }
        match input {
            // Only the owner's heartbeat keeps the GCS failsafe off.
            GcsInput::Heartbeat { gcs: true } if u32::from(source.0) != self.settings.gcs.owner => {
            }
            GcsInput::Heartbeat { gcs: true } => {
                if self.failsafes.gcs_heard(now) {
                    self.say(Severity::Notice, "GCS heartbeat back: failsafe cleared");
                }
            }
            GcsInput::Heartbeat { gcs: false } => {}
            GcsInput::Command(req) => self.handle_command(link, source, &req, now),
            GcsInput::SetMode {
                custom_mode,
                custom,
                ack,
            } => {
                let result = if custom {
                    self.set_mode(custom_mode)
                } else {
                    Err(Denial::NotCustomMode)
                };
                let result = self.deny_with_reason("Mode change", result);
                self.ack(link, source, ack, result);
            }
            GcsInput::Setpoint(sp) => self.handle_setpoint(&sp),
            GcsInput::GlobalSetpoint(g) => self.handle_global_setpoint(&g),
            GcsInput::GuidedItem(item) => self.guided_item(link, source, &item),
            GcsInput::Sticks(s) => self.guidance.sticks(s, now),
            GcsInput::ParamRequestList => self.param_request_list(link, now),
            GcsInput::ParamRequestRead { id, index } => {
                self.param_request_read(link, source, id, index)
            }
            GcsInput::ParamSet { id, value } => self.param_set(link, source, id, value),
            GcsInput::Mission(msg) => self.handle_mission(link, source, msg, now),
            GcsInput::MissionSetCurrent { seq } => {
                if let Err(e) = self.set_mission_current(seq, false) {
                    self.say(
                        Severity::Warning,
                        format!("MISSION_SET_CURRENT refused: {e}"),
                    );
                    self.send_mission_current();
                }
            }
            GcsInput::SetOrigin(origin) => self.set_origin(origin),
            GcsInput::Timesync { tc1, ts1 } => self.timesync(link, source, tc1, ts1),
            GcsInput::FileTransfer {
                seq,
                session,
                opcode,
            } => {
                // ListDirectory, OpenFileRO, RemoveFile, RemoveDirectory, TruncateFile,
                // Rename, CalcFileCRC32 name a file; there are none.
                let error = if matches!(opcode, 3 | 4 | 8 | 10 | 12 | 13 | 14) {
                    FtpError::FileNotFound
                } else {
                    FtpError::UnknownCommand
                };
                self.send(
                    Dest::Link(link),
                    Out::FtpNak {
                        seq,
                        session,
                        opcode,
                        error,
                        target: source,
                    },
                );
            }
            GcsInput::SetHome(place) => {
                if let Err(e) = self.set_home(false, place) {
                    self.say(Severity::Warning, format!("SET_HOME_POSITION refused: {e}"));
                }
            }
            GcsInput::Malformed { message, reason } => {
                self.say(Severity::Warning, format!("{message} refused: {reason}"));
            }
            GcsInput::Other(name) => tracing::trace!("{name} ignored"),
        }
    }

    fn deny_with_reason(&mut self, what: &str, r: Result<(), Denial>) -> AckResult {
        match r {
            Ok(()) => AckResult::Accepted,
            Err(reason) => {
                self.say(Severity::Warning, format!("{what} denied: {reason}"));
                AckResult::Denied
            }
        }
    }

    fn handle_command(
        &mut self,
        link: LinkId,
        source: (u8, u8),
        req: &CommandRequest,
        now: Duration,
    ) {
        let cached = self.last_command.as_ref();
        if let Some(result) = cached.and_then(|c| c.retransmitted(source, req, now)) {
            self.ack(link, source, req.cmd, result);
            return;
        }
        let result = match req.command {
            Command::ArmDisarm { arm: true, force } => {
                let r = self.arm(force, now);
                self.deny_with_reason("Arming", r)
            }
            Command::ArmDisarm { arm: false, .. } => {
                if self.failsafes.disarm() {
                    self.say(Severity::Info, "Disarmed");
                }
                AckResult::Accepted
            }
            Command::SetMode { custom_mode } => {
                let r = match custom_mode {
                    Some(n) => self.set_mode(n),
                    None => Err(Denial::NotCustomMode),
                };
                self.deny_with_reason("Mode change", r)
            }
            Command::Land => {
                let r = self.set_mode(FlightMode::Surface.custom_mode());
                self.deny_with_reason("Surfacing", r)
            }
            Command::LoiterUnlim => {
                let r = self.set_mode(FlightMode::PosHold.custom_mode());
                self.deny_with_reason("Loiter", r)
            }
            Command::Reposition {
                change_mode,
                unsupported_frame,
                lat,
                lon,
                alt,
            } => {
                let place = Global { lat, lon, alt };
                let r = self.reposition(change_mode, unsupported_frame, place);
                self.deny_with_reason("DO_REPOSITION", r)
            }
            Command::ReturnToLaunch => {
                let r = self.set_mode(FlightMode::Rtl.custom_mode());
                self.deny_with_reason("Return to launch", r)
            }
            Command::MissionStart { first } => {
                let r = self.mission_start(first);
                self.deny_with_reason("Mission start", r)
            }
            Command::SetMissionCurrent { seq, reset } => {
                let r = match seq {
                    None => Ok(()),
                    Some(seq) => self.set_mission_current(seq, reset),
                };
                self.deny_with_reason("Set mission current", r)
            }
            Command::RequestMessage {
                message: Some(Message::Stream(Stream::Home)),
            } if self.services.home().is_none() => {
                // FAILED (valid, cannot be done yet), which stops MAVSDK's retries;
                // the reason is said once, not at every poll.
                if self.services.first_no_home() {
                    self.say(Severity::Info, format!("HOME_POSITION: {}", Denial::NoHome));
                }
                AckResult::Failed
            }
            Command::RequestMessage { message } => {
                let what = match message {
                    Some(Message::Stream(s)) => Some(OnDemand::Stream(s)),
                    Some(Message::Origin) if self.missions.origin().is_some() => {
                        Some(OnDemand::Origin)
                    }
                    Some(Message::Version) => Some(OnDemand::Version),
                    Some(Message::ProtocolVersion) => Some(OnDemand::ProtocolVersion),
                    _ => None,
                };
                match what {
                    Some(what) => self.send_on_demand(link, what, now),
                    None => AckResult::Unsupported,
                }
            }
            Command::RequestCapabilities => self.send_on_demand(link, OnDemand::Version, now),
            Command::RequestModes { index } => self.send_modes(link, index),
            Command::SetStandardMode { mode, number } => match mode {
                Some(m) => {
                    let r = self.set_mode(m.custom_mode());
                    self.deny_with_reason("Mode change", r)
                }
                None => {
                    self.say(
                        Severity::Warning,
                        format!("Standard mode {number} is not offered (AVAILABLE_MODES lists the modes)"),
                    );
                    AckResult::Failed
                }
            },
            Command::RequestProtocolVersion => {
                self.send_on_demand(link, OnDemand::ProtocolVersion, now)
            }
            Command::SetHome {
                current,
                lat,
                lon,
                alt,
            } => {
                let r = self.set_home(current, Global { lat, lon, alt });
                self.deny_with_reason("Set home", r)
            }
            Command::SetMessageInterval {
                id,
                stream,
                interval_us,
            } => match stream {
                Some(s) => {
                    let r = self
                        .telemetry
                        .set_interval(s, interval_us, now)
                        .map_err(|e| Denial::Interval { id, reason: e.0 });
                    self.deny_with_reason("Message interval", r)
                }
                None => AckResult::Unsupported,
            },
            Command::ConditionYaw {
                angle_deg,
                direction,
                relative,
            } => {
                let r = self.condition_yaw(angle_deg, direction, relative);
                self.deny_with_reason("CONDITION_YAW", r)
            }
            Command::ChangeSpeed { kind, speed } => {
                let r = self.change_speed(kind, speed);
                self.deny_with_reason("DO_CHANGE_SPEED", r)
            }
            Command::Malformed { ref command, bad } => {
                self.deny_with_reason(command, Err(Denial::BadParam(bad)))
            }
            Command::Unsupported => AckResult::Unsupported,
        };
        self.last_command = Some(CachedAck::new(source, req, result, now));
        self.ack(link, source, req.cmd, result);
    }

    /// The COMMAND_ACK of command `cmd` for `target` on `link`.
    pub(super) fn ack(
        &mut self,
        link: LinkId,
        target: (u8, u8),
        cmd: CommandId,
        result: AckResult,
    ) {
        self.send(
            Dest::Link(link),
            Out::CommandAck {
                cmd,
                result,
                target,
            },
        );
    }

    /// A message sent on request (MAV_CMD_REQUEST_MESSAGE), unless the same went out
    /// less than its gap ago.
    fn send_on_demand(&mut self, link: LinkId, what: OnDemand, now: Duration) -> AckResult {
        if let Err(since) = self.telemetry.on_demand(what, now) {
            return self.deny_with_reason(
                "REQUEST_MESSAGE",
                Err(Denial::TooSoon {
                    since,
                    gap: what.gap(),
                }),
            );
        }
        match what {
            OnDemand::Stream(s) => self.stream_now(s),
            OnDemand::Origin => self.send_origin(Dest::Link(link)),
            OnDemand::Version => self.send(
                Dest::Link(link),
                Out::AutopilotVersion {
                    system_id: self.system_id,
                },
            ),
            OnDemand::ProtocolVersion => self.send(Dest::Link(link), Out::ProtocolVersion),
            // PARAM_REQUEST_LIST is answered in `handle_gcs`.
            OnDemand::ParamList => {}
        }
        AckResult::Accepted
    }

    /// Arms at wall time `now` after the pre-arm checks (plant link alive, estimate
    /// converged), unless forced: the GCS failsafe and the EMERGENCY latch clear, the law
    /// restarts and the current mode is entered afresh.
    pub fn arm(&mut self, force: bool, now: Duration) -> Result<(), Denial> {
        if self.failsafes.armed() {
            return Ok(());
        }
        if !force {
            self.prearm_check()?;
        }
        self.failsafes.arm(now);
        self.home_at_arming();
        let t = self.vehicle_time();
        self.nav.restart_law(t);
        self.enter_mode(self.mode(), t);
        self.say(Severity::Info, "Armed");
        Ok(())
    }

    /// AVAILABLE_MODES: mode `index` (1-based), or all of them for 0.
    fn send_modes(&mut self, link: LinkId, index: u8) -> AckResult {
        let count = FlightMode::ALL.len() as u8;
        if index > count {
            let r = Err(Denial::NoSuchMode { index, count });
            return self.deny_with_reason("AVAILABLE_MODES", r);
        }
        for (i, mode) in FlightMode::ALL.into_iter().enumerate() {
            let i = i as u8 + 1;
            if index == 0 || index == i {
                let out = Out::AvailableMode {
                    index: i,
                    count,
                    mode,
                };
                self.send(Dest::Link(link), out);
            }
        }
        AckResult::Accepted
    }

    /// The pre-arm checks: the plant link is alive and the estimate has converged.
    pub(super) fn prearm_check(&self) -> Result<(), Denial> {
        if !self.nav.has_measurement() || self.failsafes.plant_lost() {
            return Err(Denial::PlantLinkDown);
        }
        if let Some(why) = self.sensing.prearm_failure() {
            return Err(Denial::NavigationNotReady(why));
        }
        if !self.estimate_converged() {
            return Err(Denial::NotConverged);
        }
        self.services.battery_prearm()
    }

    /// Switches to ArduSub custom mode `n`: AUTO needs a stored mission, RTL a home,
    /// every mode but MANUAL a position estimate; a refusal changes nothing.
    pub fn set_mode(&mut self, n: u32) -> Result<(), Denial> {
        let mode = FlightMode::from_custom_mode(n).ok_or(Denial::UnknownMode(n))?;
        if mode == FlightMode::Auto && !self.missions.has_mission() {
            return Err(Denial::AutoWithoutMission);
        }
        if mode == FlightMode::Rtl && self.services.home().is_none() {
            return Err(Denial::NoHomeToReturn);
        }
        if mode != FlightMode::Manual && self.nav.last_output().is_none() {
            return Err(Denial::NeedsEstimate(mode));
        }
        let axes = self.sensing.axes();
        if mode.needs_position() && !axes.position {
            return Err(Denial::PositionLost(mode));
        }
        if mode.holds_depth() && mode != FlightMode::Surface && !axes.depth {
            return Err(Denial::DepthLost(mode));
        }
        if mode != self.mode() {
            let t = self.vehicle_time();
            self.enter_mode(mode, t);
        }
        self.set_intended(mode);
        Ok(())
    }

    /// MAV_CMD_MISSION_START: AUTO from item `first`, or from the current item when
    /// `first` is 0 (a finished mission starts over).
    fn mission_start(&mut self, first: u16) -> Result<(), Denial> {
        if !self.missions.has_mission() {
            return Err(Denial::NoMission);
        }
        if first >= 1 {
            self.set_mission_current(first, false)?;
        }
        if self.mode() == FlightMode::Auto {
            let t = self.vehicle_time();
            self.resume_mission(t);
            Ok(())
        } else {
            self.set_mode(FlightMode::Auto.custom_mode())
        }
    }

    /// MAV_CMD_CONDITION_YAW: the heading target turns to `angle_deg` (deg; absolute,
    /// the shortest way, or `relative` to the current target in `direction`).
    fn condition_yaw(
        &mut self,
        angle_deg: f64,
        direction: f64,
        relative: bool,
    ) -> Result<(), Denial> {
        if !angle_deg.is_finite() || !direction.is_finite() {
            return Err(Denial::AngleNotANumber);
        }
        if !self.mode().controlled()[3] {
            return Err(Denial::NoHeadingHold(self.mode()));
        }
        let t = self.vehicle_time();
        let [current, ..] = self.guidance.target(3, t).ok_or(Denial::NoReference)?;
        let a = angle_deg.to_radians();
        let target = if relative {
            current + if direction < 0.0 { -a.abs() } else { a.abs() }
        } else {
            current + wrap_angle(a - current)
        };
        self.guidance.set_target(3, t, Target::hold(target, t));
        Ok(())
    }
}
