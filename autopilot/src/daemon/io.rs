//! The daemon's own vocabulary, without MAVLink: what the core takes in (a
//! [`Measurement`] from the plant, a [`GcsInput`] from a ground station) and gives out
//! (an [`Actuation`] for the plant, an [`Out`] for ground stations, with its [`Dest`]).
//! `wire` converts MAVLink messages to and from these types; commands are in
//! [`super::commands`].

use guidance::Reference;
use mission::Origin;
use mission::executor::State;

pub use super::battery::BatteryReading;
use super::commands::{AckResult, CommandId, CommandRequest};
use super::modes::FlightMode;
use super::params::{ParamErrorCode, ParamType};
pub use super::sensing::input::{DvlInput, FixInput, SensorTick};
pub use super::sensing::status::{EstimatorReport, SuiteHealth};
pub use super::setpoint_input::{GlobalSetpoint, Setpoint, SetpointUse};

/// Identifies a ground-station link (assigned by the I/O layer).
pub type LinkId = u32;

/// Where an output goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dest {
    /// Every ground-station link.
    AllGcs,
    /// The link a request came from.
    Link(LinkId),
}

/// A measurement from the plant (ODOMETRY, or the fused estimate at a HIL_SENSOR
/// tick), checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Sensor time (us): the plant's simulation time in lockstep.
    pub time_usec: u64,
    /// x, y, z (m, NED).
    pub pos: [f64; 3],
    /// Yaw (rad) from the quaternion.
    pub yaw: f64,
}

/// Why an ODOMETRY was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BadMeasurement {
    /// Not MAV_FRAME_LOCAL_NED.
    Frame,
    /// A position or quaternion component is NaN or infinite, or the quaternion is null.
    NotFinite,
}

/// Controls for the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// The measurement answered (us).
    pub time_usec: u64,
    /// Normalized thruster commands in [-1, 1].
    pub commands: [f64; 6],
    /// Armed.
    pub armed: bool,
    /// The plant is in lockstep.
    pub lockstep: bool,
}

/// MANUAL_CONTROL, normalized: surge, sway, heave (positive down), yaw in [-1, 1];
/// `None` for an axis marked invalid (INT16_MAX). A message with an axis outside its
/// range (x, y, r -1000..1000, z 0..1000) decodes as [`GcsInput::Malformed`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sticks {
    /// Surge (x).
    pub x: Option<f64>,
    /// Sway (y).
    pub y: Option<f64>,
    /// Heave, positive down. ArduSub's z: 0..1000 with 500 neutral, 1000 = up.
    pub z: Option<f64>,
    /// Yaw (r).
    pub r: Option<f64>,
}

/// A message from a ground station addressed to us, decoded.
#[derive(Debug, Clone, PartialEq)]
pub enum GcsInput {
    /// HEARTBEAT; `gcs` when the sender is a ground station.
    Heartbeat {
        /// MAV_TYPE_GCS.
        gcs: bool,
    },
    /// COMMAND_LONG or COMMAND_INT.
    Command(CommandRequest),
    /// SET_MODE.
    SetMode {
        /// Custom mode number.
        custom_mode: u32,
        /// MAV_MODE_FLAG_CUSTOM_MODE_ENABLED was set.
        custom: bool,
        /// The command its COMMAND_ACK echoes (MAV_CMD_DO_SET_MODE).
        ack: CommandId,
    },
    /// SET_POSITION_TARGET_LOCAL_NED.
    Setpoint(Setpoint),
    /// SET_POSITION_TARGET_GLOBAL_INT.
    GlobalSetpoint(GlobalSetpoint),
    /// MANUAL_CONTROL.
    Sticks(Sticks),
    /// PARAM_REQUEST_LIST.
    ParamRequestList,
    /// PARAM_REQUEST_READ: by id, or by index when the id is empty.
    ParamRequestRead {
        /// Id, if given.
        id: Option<String>,
        /// Index (-1 = use the id).
        index: i16,
    },
    /// PARAM_SET.
    ParamSet {
        /// Id.
        id: String,
        /// Value (C-cast for INT32).
        value: f32,
    },
    /// A mission-protocol message (upload, download, clear).
    Mission(mission::protocol::In),
    /// MISSION_ITEM(_INT) with `current` 2: ArduPilot's guided item, a place for
    /// GUIDED (not part of any upload).
    GuidedItem(mission::Item),
    /// MISSION_SET_CURRENT.
    MissionSetCurrent {
        /// Item.
        seq: u16,
    },
    /// SET_GPS_GLOBAL_ORIGIN: the origin of global-frame mission items.
    SetOrigin(Origin),
    /// TIMESYNC: a request when `tc1` is 0, else an answer (ignored).
    Timesync {
        /// The responder's time (ns), 0 in a request.
        tc1: i64,
        /// The requester's time (ns).
        ts1: i64,
    },
    /// SET_HOME_POSITION.
    SetHome(Global),
    /// A MAVFTP request (FILE_TRANSFER_PROTOCOL) for us.
    FileTransfer {
        /// Sequence number.
        seq: u16,
        /// Session.
        session: u8,
        /// Opcode.
        opcode: u8,
    },
    /// A message with a field out of its range: refused with the reason, nothing changes.
    Malformed {
        /// Message name.
        message: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Any other message, by name.
    Other(&'static str),
}

/// HEARTBEAT system_status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SystemState {
    /// No measurement from a plant yet.
    Uninit,
    /// Disarmed, ready.
    Standby,
    /// Armed.
    Active,
    /// A failsafe is active.
    Critical,
    /// The plant link is lost.
    Emergency,
}

/// STATUSTEXT severity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// MAV_SEVERITY_CRITICAL.
    Critical,
    /// MAV_SEVERITY_ERROR.
    Error,
    /// MAV_SEVERITY_WARNING.
    Warning,
    /// MAV_SEVERITY_NOTICE.
    Notice,
    /// MAV_SEVERITY_INFO.
    Info,
}

/// What MISSION_CURRENT reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Current item.
    pub seq: u16,
    /// Items stored (0 = none).
    pub total: u16,
    /// Executor state (None: no mission).
    pub state: Option<State>,
    /// The vehicle is in AUTO and armed.
    pub flying: bool,
    /// The stored mission's id.
    pub mission_id: u32,
}

/// Something the daemon sends to ground stations.
#[derive(Debug, Clone, PartialEq)]
pub enum Out {
    /// HEARTBEAT.
    Heartbeat {
        /// Mode.
        mode: FlightMode,
        /// Armed.
        armed: bool,
        /// Status.
        state: SystemState,
    },
    /// SYS_STATUS.
    SysStatus {
        /// Position sensor (the plant link) healthy.
        sensor_ok: bool,
        /// Motors healthy.
        motors_ok: bool,
        /// Share of the control period spent computing (per mille).
        load: u16,
        /// The pre-arm checks pass (QGroundControl greys its arm button otherwise).
        prearm_ok: bool,
        /// The plant's battery, once reported, and whether it is healthy.
        battery: Option<(BatteryReading, bool)>,
        /// The sensor suite's bits (none present without one).
        sensors: SuiteHealth,
    },
    /// ESTIMATOR_STATUS: the navigator's state.
    EstimatorStatus(EstimatorReport),
    /// ATTITUDE (roll = pitch = 0).
    Attitude {
        /// Vehicle time (ms).
        t_ms: u32,
        /// Estimated yaw (rad).
        yaw: f64,
        /// Estimated yaw rate (rad/s).
        yaw_rate: f64,
    },
    /// LOCAL_POSITION_NED: the observer's estimate.
    LocalPosition {
        /// Vehicle time (ms).
        t_ms: u32,
        /// Position (m).
        pos: [f64; 3],
        /// Velocity (m/s).
        vel: [f64; 3],
    },
    /// VFR_HUD.
    VfrHud {
        /// Horizontal speed (m/s).
        speed: f64,
        /// Depth (m, positive down).
        depth: f64,
        /// Climb rate (m/s, positive up).
        climb: f64,
        /// Heading (rad).
        yaw: f64,
        /// Largest thruster command (0..100 %).
        throttle: u16,
    },
    /// SERVO_OUTPUT_RAW: thrusters as 1100..1900 us.
    ServoOutput {
        /// Vehicle time (us).
        t_us: u64,
        /// Commands in [-1, 1].
        commands: [f64; 6],
    },
    /// POSITION_TARGET_LOCAL_NED: the current reference.
    PositionTarget {
        /// Vehicle time (ms).
        t_ms: u32,
        /// Reference.
        reference: Reference,
    },
    /// NAMED_VALUE_FLOAT.
    Named {
        /// Vehicle time (ms).
        t_ms: u32,
        /// Name (at most 10 characters).
        name: &'static str,
        /// Value.
        value: f64,
    },
    /// STATUSTEXT (split into chunks when longer than 50 characters).
    StatusText {
        /// Severity.
        severity: Severity,
        /// Text.
        text: String,
        /// Chunk id.
        id: u16,
    },
    /// COMMAND_ACK.
    CommandAck {
        /// The command, as received.
        cmd: CommandId,
        /// Result.
        result: AckResult,
        /// Requester (system, component).
        target: (u8, u8),
    },
    /// PARAM_VALUE.
    ParamValue {
        /// Id.
        id: String,
        /// Value.
        value: f64,
        /// Type.
        kind: ParamType,
        /// Index.
        index: u16,
        /// Count.
        count: u16,
    },
    /// AUTOPILOT_VERSION.
    AutopilotVersion {
        /// Our system id (for the uid).
        system_id: u8,
    },
    /// A mission-protocol message for a ground station (system, component).
    Mission {
        /// Peer.
        target: (u8, u8),
        /// Message.
        msg: mission::protocol::Out,
    },
    /// MISSION_CURRENT.
    MissionCurrent(Progress),
    /// MISSION_ITEM_REACHED.
    ItemReached {
        /// Item.
        seq: u16,
    },
    /// GPS_GLOBAL_ORIGIN.
    Origin {
        /// Origin.
        origin: Origin,
        /// Vehicle time (us).
        t_us: u64,
    },
    /// GLOBAL_POSITION_INT: the estimate about the origin, whose surface is sea level.
    GlobalPosition {
        /// Vehicle time (ms).
        t_ms: u32,
        /// The estimate's place (deg).
        global: Global,
        /// Velocity (m/s, NED).
        vel: [f64; 3],
        /// Heading (rad).
        yaw: f64,
        /// Height above home (m; above the surface while no home is set).
        above_home: f64,
    },
    /// HOME_POSITION.
    Home {
        /// Home (deg and m).
        global: Global,
        /// Home in the local frame (m, NED).
        pos: [f64; 3],
        /// Vehicle time (us).
        t_us: u64,
    },
    /// EXTENDED_SYS_STATE: on the ground while disarmed, in the air (the water) armed.
    ExtendedSysState {
        /// Armed.
        armed: bool,
    },
    /// SYSTEM_TIME.
    SystemTime {
        /// Unix time (us; 0 = unknown).
        unix_us: u64,
        /// Time since start (ms).
        boot_ms: u32,
    },
    /// TIMESYNC, answering a request.
    Timesync {
        /// Our time (ns).
        tc1: i64,
        /// The request's ts1, echoed.
        ts1: i64,
        /// Requester (system, component).
        target: (u8, u8),
    },
    /// PROTOCOL_VERSION: MAVLink 2.
    ProtocolVersion,
    /// PARAM_ERROR: why a PARAM_SET or PARAM_REQUEST_READ failed.
    ParamError {
        /// Id as received.
        id: String,
        /// Index as received (-1 when by id).
        index: i16,
        /// Why.
        error: ParamErrorCode,
        /// Requester (system, component).
        target: (u8, u8),
    },
    /// BATTERY_STATUS, as the plant reported it.
    Battery(BatteryReading),
    /// AVAILABLE_MODES: one of the modes.
    AvailableMode {
        /// 1-based.
        index: u8,
        /// How many.
        count: u8,
        /// The mode.
        mode: FlightMode,
    },
    /// CURRENT_MODE.
    CurrentMode {
        /// The mode flown.
        mode: FlightMode,
        /// The mode a ground station last asked for (it differs after a failsafe), if
        /// known (None: unknown, sent as 0).
        intended: Option<FlightMode>,
    },
    /// A MAVFTP NAK: the daemon serves no files (ground stations then fall back to the
    /// message protocols at once).
    FtpNak {
        /// The request's sequence number (the NAK carries the next).
        seq: u16,
        /// The request's session.
        session: u8,
        /// The request's opcode.
        opcode: u8,
        /// Why.
        error: FtpError,
        /// Requester (system, component).
        target: (u8, u8),
    },
}

/// MAVFTP error codes the daemon answers with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FtpError {
    /// A file or directory asked for does not exist (there are none).
    FileNotFound,
    /// Any other operation.
    UnknownCommand,
}

/// A place: latitude and longitude (deg), altitude (m above sea level).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Global {
    /// Latitude (deg).
    pub lat: f64,
    /// Longitude (deg).
    pub lon: f64,
    /// Altitude (m; negative below the surface).
    pub alt: f64,
}
