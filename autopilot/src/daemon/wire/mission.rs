//! The mission messages: MISSION_* and the GPS origin to and from the mission crate's
//! own types ([`mission::protocol::In`] and [`mission::protocol::Out`]), and
//! MISSION_CURRENT of a [`Progress`].
//!
//! Items are kept in the MISSION_ITEM_INT form; a legacy float MISSION_ITEM is converted
//! on the way in (positions to 1e-7 degrees or 1e-4 m) and back on the way out when the
//! ground station asked with a legacy MISSION_REQUEST.
//!
//! Every `seq` here is a wire sequence, ArduPilot's numbering: 0 is the home, the
//! mission's items follow from 1 (the stored item `i` is `i + 1`). The messages pass
//! them through unchanged; the protocol and the daemon's `Missions` convert, with
//! [`wire_seq`] and [`stored_seq`].
#![allow(deprecated)] // MISSION_ITEM and MISSION_REQUEST are deprecated, still sent

use mavlink::dialects::common::{
    self as mav, MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MissionState,
};
use mission::executor::State;
use mission::files::{decode_xy, encode_xy};
use mission::items::{Item, MissionResult};
use mission::protocol::{In, MissionType, Out};
use mission::{Numbering, Origin};
use num_traits::FromPrimitive;

use super::super::io::{GcsInput, Progress};

/// The wire sequence of stored item `stored` (home is 0).
pub use mission::home::wire_seq;

/// The stored index of wire sequence `wire` (`None` for 0, the home).
pub use mission::home::stored_seq;

fn mission_type(t: MavMissionType) -> MissionType {
    match t {
        MavMissionType::MAV_MISSION_TYPE_MISSION => MissionType::Mission,
        other => MissionType::Other(other as u8),
    }
}

fn mav_mission_type(t: MissionType) -> MavMissionType {
    match t {
        MissionType::Mission => MavMissionType::MAV_MISSION_TYPE_MISSION,
        MissionType::Other(n) => MavMissionType::from_u8(n).unwrap_or_default(),
    }
}

/// Decodes a mission message (whether it is addressed to us is the caller's check).
/// An item of an upload, or, with `current` 2, ArduPilot's guided item: a place for
/// GUIDED, apart from any mission (what QGroundControl's "Go to location" sends an
/// ArduSub vehicle).
fn item_or_guided(seq: u16, item: Item, mission_type: MissionType) -> GcsInput {
    if item.current == 2 {
        GcsInput::GuidedItem(item)
    } else {
        GcsInput::Mission(In::Item {
            seq,
            item,
            mission_type,
        })
    }
}

pub fn inbound(msg: &MavMessage) -> Option<GcsInput> {
    Some(match msg {
        MavMessage::MISSION_COUNT(m) => GcsInput::Mission(In::Count {
            count: m.count,
            mission_type: mission_type(m.mission_type),
            numbering: Numbering::HomeAtZero,
        }),
        MavMessage::MISSION_ITEM_INT(m) => item_or_guided(
            m.seq,
            Item {
                frame: m.frame as u8,
                command: m.command as u16,
                current: m.current,
                autocontinue: m.autocontinue,
                params: [m.param1, m.param2, m.param3, m.param4],
                x: m.x,
                y: m.y,
                z: m.z,
            },
            mission_type(m.mission_type),
        ),
        MavMessage::MISSION_ITEM(m) => {
            let frame = m.frame as u8;
            let (x, y) = encode_xy(frame, f64::from(m.x), f64::from(m.y));
            item_or_guided(
                m.seq,
                Item {
                    frame,
                    command: m.command as u16,
                    current: m.current,
                    autocontinue: m.autocontinue,
                    params: [m.param1, m.param2, m.param3, m.param4],
                    x,
                    y,
                    z: m.z,
                },
                mission_type(m.mission_type),
            )
        }
        MavMessage::MISSION_REQUEST_INT(m) => GcsInput::Mission(In::Request {
            seq: m.seq,
            int: true,
            mission_type: mission_type(m.mission_type),
        }),
        MavMessage::MISSION_REQUEST(m) => GcsInput::Mission(In::Request {
            seq: m.seq,
            int: false,
            mission_type: mission_type(m.mission_type),
        }),
        MavMessage::MISSION_REQUEST_LIST(m) => GcsInput::Mission(In::RequestList {
            mission_type: mission_type(m.mission_type),
            numbering: Numbering::HomeAtZero,
        }),
        MavMessage::MISSION_ACK(m) => GcsInput::Mission(In::Ack {
            mission_type: mission_type(m.mission_type),
        }),
        MavMessage::MISSION_CLEAR_ALL(m) => GcsInput::Mission(In::ClearAll {
            mission_type: mission_type(m.mission_type),
        }),
        MavMessage::MISSION_SET_CURRENT(m) => GcsInput::MissionSetCurrent { seq: m.seq },
        MavMessage::SET_GPS_GLOBAL_ORIGIN(m) => GcsInput::SetOrigin(Origin {
            lat: f64::from(m.latitude) * 1e-7,
            lon: f64::from(m.longitude) * 1e-7,
        }),
        _ => return None,
    })
}

/// MAV_MISSION_RESULT of a mission result.
fn mav_result(r: MissionResult) -> MavMissionResult {
    use MavMissionResult as M;
    match r {
        MissionResult::Accepted => M::MAV_MISSION_ACCEPTED,
        MissionResult::Error => M::MAV_MISSION_ERROR,
        MissionResult::UnsupportedFrame => M::MAV_MISSION_UNSUPPORTED_FRAME,
        MissionResult::Unsupported => M::MAV_MISSION_UNSUPPORTED,
        MissionResult::NoSpace => M::MAV_MISSION_NO_SPACE,
        MissionResult::InvalidParam1 => M::MAV_MISSION_INVALID_PARAM1,
        MissionResult::InvalidParam2 => M::MAV_MISSION_INVALID_PARAM2,
        MissionResult::InvalidParam3 => M::MAV_MISSION_INVALID_PARAM3,
        MissionResult::InvalidParam4 => M::MAV_MISSION_INVALID_PARAM4,
        MissionResult::InvalidParam5X => M::MAV_MISSION_INVALID_PARAM5_X,
        MissionResult::InvalidParam6Y => M::MAV_MISSION_INVALID_PARAM6_Y,
        MissionResult::InvalidParam7 => M::MAV_MISSION_INVALID_PARAM7,
        MissionResult::InvalidSequence => M::MAV_MISSION_INVALID_SEQUENCE,
        MissionResult::Denied => M::MAV_MISSION_DENIED,
        MissionResult::OperationCancelled => M::MAV_MISSION_OPERATION_CANCELLED,
    }
}

/// Encodes a mission-protocol message for `target` (system, component).
pub fn outbound(out: &Out, target: (u8, u8)) -> MavMessage {
    let (target_system, target_component) = target;
    let mission_type = MavMissionType::MAV_MISSION_TYPE_MISSION;
    match *out {
        Out::Request { seq } => MavMessage::MISSION_REQUEST_INT(mav::MISSION_REQUEST_INT_DATA {
            seq,
            target_system,
            target_component,
            mission_type,
        }),
        Out::Count { count, opaque_id } => MavMessage::MISSION_COUNT(mav::MISSION_COUNT_DATA {
            count,
            target_system,
            target_component,
            mission_type,
            opaque_id,
        }),
        Out::Item { seq, item, int } => {
            // Stored items passed the upload check, so their numbers are known to
            // rust-mavlink.
            let command = MavCmd::from_u16(item.command).unwrap_or_default();
            let frame = MavFrame::from_u8(item.frame).unwrap_or_default();
            let [param1, param2, param3, param4] = item.params;
            if int {
                MavMessage::MISSION_ITEM_INT(mav::MISSION_ITEM_INT_DATA {
                    param1,
                    param2,
                    param3,
                    param4,
                    x: item.x,
                    y: item.y,
                    z: item.z,
                    seq,
                    command,
                    target_system,
                    target_component,
                    frame,
                    current: item.current,
                    autocontinue: item.autocontinue,
                    mission_type,
                })
            } else {
                let (x, y) = decode_xy(item.frame, item.x, item.y);
                MavMessage::MISSION_ITEM(mav::MISSION_ITEM_DATA {
                    param1,
                    param2,
                    param3,
                    param4,
                    x: x as f32,
                    y: y as f32,
                    z: item.z,
                    seq,
                    command,
                    target_system,
                    target_component,
                    frame,
                    current: item.current,
                    autocontinue: item.autocontinue,
                    mission_type,
                })
            }
        }
        Out::Ack {
            result,
            opaque_id,
            mission_type,
        } => MavMessage::MISSION_ACK(mav::MISSION_ACK_DATA {
            target_system,
            target_component,
            mavtype: mav_result(result),
            mission_type: mav_mission_type(mission_type),
            opaque_id,
        }),
    }
}

/// MISSION_CURRENT of a mission's progress.
pub fn mission_current(p: &Progress) -> MavMessage {
    let state = match p.state {
        None => MissionState::MISSION_STATE_NO_MISSION,
        Some(State::NotStarted) => MissionState::MISSION_STATE_NOT_STARTED,
        Some(State::Active) if p.flying => MissionState::MISSION_STATE_ACTIVE,
        Some(State::Active | State::Paused) => MissionState::MISSION_STATE_PAUSED,
        Some(State::Complete) => MissionState::MISSION_STATE_COMPLETE,
    };
    MavMessage::MISSION_CURRENT(mav::MISSION_CURRENT_DATA {
        seq: p.seq,
        // The spec: UINT16_MAX when no mission is stored.
        total: if p.state.is_none() { u16::MAX } else { p.total },
        mission_state: state,
        // 1: in mission mode, 2: suspended (not in mission mode).
        mission_mode: if p.flying { 1 } else { 2 },
        mission_id: p.mission_id,
        ..Default::default()
    })
}
