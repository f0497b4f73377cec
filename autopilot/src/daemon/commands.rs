//! Ground-station commands as the daemon's own types: what the core handles
//! ([`Command`], already checked for its encoding by `wire::inbound`), what the
//! acknowledgement needs ([`CommandRequest`], [`AckResult`]), and the last result kept
//! for retransmissions ([`CachedAck`]). Range checks that depend on the vehicle's state
//! (speeds, depths, items) are `gcs.rs`'s.

use std::fmt;
use std::time::Duration;

use super::modes::FlightMode;
use super::telemetry::Stream;

/// The number of a command as the ground station sent it, echoed in its COMMAND_ACK:
/// the core compares it (retransmissions) and passes it back, without reading it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CommandId(pub u16);

/// A command parameter that does not decode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BadParam {
    /// Parameter number (1..=7).
    pub param: u8,
    /// The value received.
    pub value: f32,
    /// What the parameter must be.
    pub expected: &'static str,
}

impl fmt::Display for BadParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "param{} = {} is not {}",
            self.param, self.value, self.expected
        )
    }
}

/// A message a ground station names by its id (MAV_CMD_REQUEST_MESSAGE,
/// MAV_CMD_SET_MESSAGE_INTERVAL) that the daemon sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Message {
    /// A telemetry stream's message.
    Stream(Stream),
    /// AUTOPILOT_VERSION.
    Version,
    /// GPS_GLOBAL_ORIGIN.
    Origin,
    /// PROTOCOL_VERSION.
    ProtocolVersion,
}

/// A ground-station command, decoded.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// MAV_CMD_COMPONENT_ARM_DISARM.
    ArmDisarm {
        /// param1 = 1: arm; param1 = 0: disarm.
        arm: bool,
        /// param2 = 21196: skip the checks (any other finite value: not forced).
        force: bool,
    },
    /// MAV_CMD_DO_SET_MODE: the ArduSub custom mode, if the custom flag is set.
    SetMode {
        /// Custom mode number.
        custom_mode: Option<u32>,
    },
    /// MAV_CMD_REQUEST_MESSAGE.
    RequestMessage {
        /// The message asked for (None: one the daemon does not send).
        message: Option<Message>,
    },
    /// MAV_CMD_SET_MESSAGE_INTERVAL.
    SetMessageInterval {
        /// The message id as received (for texts).
        id: u32,
        /// The stream of that message (None: not a stream).
        stream: Option<Stream>,
        /// Interval (us): -1 off, 0 default.
        interval_us: f64,
    },
    /// MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES.
    RequestCapabilities,
    /// MAV_CMD_REQUEST_PROTOCOL_VERSION.
    RequestProtocolVersion,
    /// MAV_CMD_REQUEST_MESSAGE of AVAILABLE_MODES: mode `index` (1-based), 0 = all.
    RequestModes {
        /// param2.
        index: u8,
    },
    /// MAV_CMD_DO_SET_STANDARD_MODE: the mode of that standard mode, if the vehicle
    /// has one.
    SetStandardMode {
        /// The mode.
        mode: Option<FlightMode>,
        /// The MAV_STANDARD_MODE number, for texts.
        number: u8,
    },
    /// MAV_CMD_DO_SET_HOME.
    SetHome {
        /// param1 = 1: home is where the vehicle is; else the place below.
        current: bool,
        /// Latitude (deg; param5, or COMMAND_INT's x exactly).
        lat: f64,
        /// Longitude (deg; param6, or COMMAND_INT's y exactly).
        lon: f64,
        /// Altitude (m above sea level; param7).
        alt: f64,
    },
    /// MAV_CMD_CONDITION_YAW.
    ConditionYaw {
        /// Target angle (deg): 0..360 absolute (0 = north), -360..360 relative.
        angle_deg: f64,
        /// Direction for relative turns: -1 ccw, 1 cw, 0 shortest.
        direction: f64,
        /// Relative to the current heading.
        relative: bool,
    },
    /// MAV_CMD_DO_CHANGE_SPEED.
    ChangeSpeed {
        /// 0 airspeed, 1 ground speed (horizontal), 2 climb, 3 descent.
        kind: u32,
        /// m/s; -1 = no change.
        speed: f64,
    },
    /// MAV_CMD_NAV_LAND: surface (mode SURFACE, as ArduSub; its place is not used).
    Land,
    /// MAV_CMD_NAV_LOITER_UNLIM: hold position (mode POSHOLD, as ArduSub; its place
    /// is not used).
    LoiterUnlim,
    /// MAV_CMD_DO_REPOSITION: GUIDED's target becomes a place, as ArduSub takes it
    /// (param1 speed and param4 yaw are not used: ArduSub's and ArduCopter's handlers
    /// pass neither on).
    Reposition {
        /// param2 has MAV_DO_REPOSITION_FLAGS_CHANGE_MODE: switch to GUIDED first.
        change_mode: bool,
        /// The MAV_FRAME number when it is not one the daemon reads (COMMAND_INT's
        /// frame; a COMMAND_LONG's is MAV_FRAME_GLOBAL_RELATIVE_ALT, as ArduPilot
        /// converts it).
        unsupported_frame: Option<u8>,
        /// Latitude (deg; param5, or COMMAND_INT's x exactly).
        lat: f64,
        /// Longitude (deg; param6, or COMMAND_INT's y exactly).
        lon: f64,
        /// Altitude (m; param7), negative below the surface.
        alt: f64,
    },
    /// MAV_CMD_NAV_RETURN_TO_LAUNCH: mode RTL, as ArduPilot takes it (no parameters).
    ReturnToLaunch,
    /// MAV_CMD_MISSION_START: AUTO from item `first` (param1; 0 = the current item).
    MissionStart {
        /// First item.
        first: u16,
    },
    /// MAV_CMD_DO_SET_MISSION_CURRENT.
    SetMissionCurrent {
        /// Item (param1 = -1: no change).
        seq: Option<u16>,
        /// param2 = 1: reset the mission (jump counters) as well.
        reset: bool,
    },
    /// A supported command with a parameter that does not decode: denied with the
    /// reason, nothing changes.
    Malformed {
        /// The command's name for the text (e.g. `ARM_DISARM`).
        command: String,
        /// The parameter.
        bad: BadParam,
    },
    /// Anything else.
    Unsupported,
}

/// A command with what its acknowledgement needs.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandRequest {
    /// Echoed in COMMAND_ACK.
    pub cmd: CommandId,
    /// Decoded.
    pub command: Command,
    /// Raw parameters, for idempotency checks.
    pub params: [f32; 7],
    /// COMMAND_LONG confirmation (0 for COMMAND_INT).
    pub confirmation: u8,
}

/// COMMAND_ACK result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AckResult {
    /// MAV_RESULT_ACCEPTED.
    Accepted,
    /// MAV_RESULT_DENIED.
    Denied,
    /// MAV_RESULT_UNSUPPORTED.
    Unsupported,
    /// MAV_RESULT_FAILED (what MAV_CMD_DO_SET_STANDARD_MODE answers for a mode the
    /// vehicle lacks).
    Failed,
}

/// How long a command result is remembered for retransmissions (wall clock).
const RETRANSMIT_WINDOW: Duration = Duration::from_secs(3);

/// The last command executed, so that a retransmission (higher `confirmation`) is
/// answered with the same result instead of being executed twice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CachedAck {
    source: (u8, u8),
    cmd: CommandId,
    params: [f32; 7],
    result: AckResult,
    at: Duration,
}

impl CachedAck {
    /// The result of `req` from `source`, executed at `at`.
    pub fn new(source: (u8, u8), req: &CommandRequest, result: AckResult, at: Duration) -> Self {
        CachedAck {
            source,
            cmd: req.cmd,
            params: req.params,
            result,
            at,
        }
    }

    /// The result to answer again when `req` from `source` at `now` retransmits this
    /// command: a confirmation above 0, the same sender, command and parameters, within
    /// `RETRANSMIT_WINDOW`.
    pub fn retransmitted(
        &self,
        source: (u8, u8),
        req: &CommandRequest,
        now: Duration,
    ) -> Option<AckResult> {
        (req.confirmation > 0
            && self.source == source
            && self.cmd == req.cmd
            && self.params == req.params
            && now.saturating_sub(self.at) <= RETRANSMIT_WINDOW)
            .then_some(self.result)
    }
}
