//! MAVLink at the wire: messages to and from the daemon's own types
//! ([`super::io`], [`super::commands`], the mission crate's protocol types). The core
//! never sees a MAVLink type; the I/O edge (`run.rs`, `links.rs`) reads and writes the
//! frames.
//!
//! * [`inbound`]: ODOMETRY into a [`super::io::Measurement`], ground-station messages
//!   into a [`super::io::GcsInput`] (command parameters checked for their encoding);
//! * [`outbound`]: an [`super::io::Actuation`] into HIL_ACTUATOR_CONTROLS, an
//!   [`super::io::Out`] into its messages;
//! * [`mission`]: the MISSION_* and GPS origin messages, both ways;
//! * [`sensors`]: HIL_SENSOR, VISION_SPEED_ESTIMATE, GPS_INPUT in (the sensor suite),
//!   ESTIMATOR_STATUS and SYS_STATUS's sensor bits out;
//! * [`px4`]: what differs on a link configured in PX4's convention ([`Convention`]);
//! * here: the id of each message a ground station can name (MAV_CMD_REQUEST_MESSAGE,
//!   MAV_CMD_SET_MESSAGE_INTERVAL), taken from rust-mavlink.

use mavlink::MessageData;
use mavlink::dialects::common as mav;

use mavlink::dialects::common::MavMessage;

use super::commands::Message;
use super::io::GcsInput;
use super::telemetry::Stream;
use outbound::Frame;

pub mod inbound;
pub mod mission;
pub mod outbound;
pub mod px4;
pub mod raw;
pub mod sensors;
pub mod station;

/// The conventions a ground-station link speaks (`ADDRESS,convention=NAME` in
/// `[links] gcs` and `--gcs`). Both carry the same vehicle; they differ in how modes,
/// integer parameters and mission items are numbered on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Convention {
    /// ArduSub's (the default): HEARTBEAT autopilot ARDUPILOTMEGA, ArduSub's mode
    /// numbers, parameters C-cast, mission item 0 the home. QGroundControl's ArduSub
    /// plugin, MAVProxy, pymavlink and MAVSDK's ArduPilot path read it.
    #[default]
    ArduSub,
    /// PX4's, as PX4 speaks it for an underwater vehicle: HEARTBEAT autopilot PX4,
    /// PX4's main and sub modes, integer parameters bytewise, missions numbered from
    /// 0 with no home item. For MAVSDK, which can set no mode on an ArduPilot
    /// submarine (its ArduPilot mode table has no Sub entry); see [`px4`].
    Px4,
}

impl Convention {
    /// Its name in configuration.
    pub fn name(self) -> &'static str {
        match self {
            Convention::ArduSub => "ardusub",
            Convention::Px4 => "px4",
        }
    }
}

impl std::str::FromStr for Convention {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        [Convention::ArduSub, Convention::Px4]
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| format!("unknown convention {s:?}: expected ardusub or px4"))
    }
}

/// Decodes a ground-station message from a link speaking `conv`, addressed to system
/// `sys`, component `comp` (or broadcast); `None` when it is for another system.
pub fn decode(conv: Convention, msg: &MavMessage, sys: u8, comp: u8) -> Option<GcsInput> {
    match conv {
        Convention::ArduSub => inbound::decode(msg, sys, comp),
        Convention::Px4 => px4::decode(msg, sys, comp),
    }
}

/// The messages of an output for a link speaking `conv`, ready to frame.
pub fn frames(conv: Convention, out: &super::io::Out) -> Vec<Frame> {
    let mut frames = outbound::frames(out);
    if conv == Convention::Px4 {
        for f in &mut frames {
            if let Frame::Message(m) = f {
                px4::adapt(m);
            }
        }
    }
    frames
}

/// The messages sent on request only.
const ON_REQUEST: [Message; 3] = [Message::Version, Message::Origin, Message::ProtocolVersion];

/// The MAVLink message id of `m`.
pub fn message_id(m: Message) -> u32 {
    match m {
        Message::Stream(s) => match s {
            Stream::Heartbeat => mav::HEARTBEAT_DATA::ID,
            Stream::SysStatus => mav::SYS_STATUS_DATA::ID,
            Stream::Attitude => mav::ATTITUDE_DATA::ID,
            Stream::LocalPosition => mav::LOCAL_POSITION_NED_DATA::ID,
            Stream::ServoOutput => mav::SERVO_OUTPUT_RAW_DATA::ID,
            Stream::VfrHud => mav::VFR_HUD_DATA::ID,
            Stream::PositionTarget => mav::POSITION_TARGET_LOCAL_NED_DATA::ID,
            Stream::Named => mav::NAMED_VALUE_FLOAT_DATA::ID,
            Stream::MissionCurrent => mav::MISSION_CURRENT_DATA::ID,
            Stream::GlobalPosition => mav::GLOBAL_POSITION_INT_DATA::ID,
            Stream::ExtendedSysState => mav::EXTENDED_SYS_STATE_DATA::ID,
            Stream::SystemTime => mav::SYSTEM_TIME_DATA::ID,
            Stream::Battery => mav::BATTERY_STATUS_DATA::ID,
            Stream::Home => mav::HOME_POSITION_DATA::ID,
            Stream::EstimatorStatus => mav::ESTIMATOR_STATUS_DATA::ID,
        },
        Message::Version => mav::AUTOPILOT_VERSION_DATA::ID,
        Message::Origin => mav::GPS_GLOBAL_ORIGIN_DATA::ID,
        // Deprecated in the spec (2025-11), still what QGroundControl asks for before it
        // speaks MAVLink 2.
        #[allow(deprecated)]
        Message::ProtocolVersion => mav::PROTOCOL_VERSION_DATA::ID,
    }
}

/// The message with MAVLink id `id`, if the daemon sends it.
pub fn message(id: u32) -> Option<Message> {
    Stream::ALL
        .into_iter()
        .map(Message::Stream)
        .chain(ON_REQUEST)
        .find(|m| message_id(*m) == id)
}

#[cfg(test)]
mod tests {
    use mavlink::Message as _;

    use super::super::io::{BatteryReading, Global, Out, Progress, SystemState};
    use super::super::modes::FlightMode;
    use super::super::telemetry::Stream;
    use super::*;

    /// What a message of each kind looks like as an output.
    fn sample(m: Message) -> Out {
        match m {
            Message::Stream(s) => match s {
                Stream::Heartbeat => Out::Heartbeat {
                    mode: FlightMode::Manual,
                    armed: false,
                    state: SystemState::Standby,
                },
                Stream::SysStatus => Out::SysStatus {
                    sensor_ok: true,
                    motors_ok: true,
                    load: 0,
                    prearm_ok: true,
                    battery: None,
                    sensors: Default::default(),
                },
                Stream::Attitude => Out::Attitude {
                    t_ms: 0,
                    yaw: 0.0,
                    yaw_rate: 0.0,
                },
                Stream::LocalPosition => Out::LocalPosition {
                    t_ms: 0,
                    pos: [0.0; 3],
                    vel: [0.0; 3],
                },
                Stream::ServoOutput => Out::ServoOutput {
                    t_us: 0,
                    commands: [0.0; 6],
                },
                Stream::VfrHud => Out::VfrHud {
                    speed: 0.0,
                    depth: 0.0,
                    climb: 0.0,
                    yaw: 0.0,
                    throttle: 0,
                },
                Stream::PositionTarget => Out::PositionTarget {
                    t_ms: 0,
                    reference: guidance::Reference::default(),
                },
                Stream::Named => Out::Named {
                    t_ms: 0,
                    name: "X",
                    value: 0.0,
                },
                Stream::MissionCurrent => Out::MissionCurrent(Progress {
                    seq: 0,
                    total: 0,
                    state: None,
                    flying: false,
                    mission_id: 0,
                }),
                Stream::GlobalPosition => Out::GlobalPosition {
                    t_ms: 0,
                    global: Global::default(),
                    vel: [0.0; 3],
                    yaw: 0.0,
                    above_home: 0.0,
                },
                Stream::ExtendedSysState => Out::ExtendedSysState { armed: false },
                Stream::SystemTime => Out::SystemTime {
                    unix_us: 0,
                    boot_ms: 0,
                },
                Stream::Battery => Out::Battery(BatteryReading {
                    voltage_v: 16.0,
                    current_a: None,
                    consumed_mah: None,
                    remaining_pct: None,
                }),
                Stream::Home => Out::Home {
                    global: Global::default(),
                    pos: [0.0; 3],
                    t_us: 0,
                },
                Stream::EstimatorStatus => Out::EstimatorStatus(Default::default()),
            },
            Message::Version => Out::AutopilotVersion { system_id: 1 },
            Message::Origin => Out::Origin {
                origin: ::mission::Origin { lat: 0.0, lon: 0.0 },
                t_us: 0,
            },
            Message::ProtocolVersion => Out::ProtocolVersion,
        }
    }

    #[test]
    fn each_message_is_named_by_the_id_it_goes_out_with() {
        for m in Stream::ALL
            .into_iter()
            .map(Message::Stream)
            .chain(ON_REQUEST)
        {
            let sent = outbound::encode(&sample(m));
            assert_eq!(sent[0].message_id(), message_id(m), "{m:?}");
            assert_eq!(message(message_id(m)), Some(m));
        }
        assert_eq!(
            message(mav::NAMED_VALUE_FLOAT_DATA::ID),
            Some(Message::Stream(Stream::Named))
        );
        assert_eq!(message(mav::COMMAND_LONG_DATA::ID), None);
    }
}
