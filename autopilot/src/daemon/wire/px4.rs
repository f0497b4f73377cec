//! PX4's convention, on a link configured `convention=px4`: the vehicle and its
//! behaviour are the same; what a PX4 ground station reads and writes differently is
//! translated here, so the core keeps ArduSub's numbers.
//!
//! * HEARTBEAT says MAV_AUTOPILOT_PX4 and carries PX4's custom mode, the union
//!   `main_mode << 16 | sub_mode << 24` (PX4 `px4_custom_mode.h`); CURRENT_MODE and
//!   AVAILABLE_MODES carry it too. The modes ([`px4_mode`]): MANUAL, STABILIZED, ALTCTL,
//!   AUTO.LOITER for POSHOLD (PX4's hold: the mode a mission ends in and MAVSDK's
//!   `hold()`), AUTO.MISSION, AUTO.RTL, AUTO.LAND for SURFACE, OFFBOARD for GUIDED.
//!   POSCTL is taken as POSHOLD too. DO_SET_MODE(base, main, sub) and SET_MODE decode
//!   that way; a PX4 mode the vehicle does not fly (AUTO.TAKEOFF, ACRO, ...) is refused
//!   with the list of those it does.
//! * Integer parameters are bytewise (PX4's MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
//!   which AUTOPILOT_VERSION then says): the integer's bytes in the float's place.
//! * Missions are numbered from 0 with no home item (`mission::home::Numbering::FromZero`
//!   for the transfers this link starts); MISSION_CURRENT, MISSION_ITEM_REACHED,
//!   MISSION_SET_CURRENT, MAV_CMD_DO_SET_MISSION_CURRENT and MAV_CMD_MISSION_START are
//!   shifted by one from ArduSub's numbering. Status texts keep ArduSub's numbers.
//!
//! MAVSDK reads PX4 for any vehicle type (`SystemImpl::make_command_px4_mode`), which
//! its ArduPilot path does not (no submarine mode table): this is the convention that
//! lets MAVSDK start missions, hold and return (docs/ground-stations.md).
// SET_MODE is deprecated in the spec, still what older PX4 tools send.
#![allow(deprecated)]

use mavlink::dialects::common::{
    self as mav, MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavParamType, MavProtocolCapability,
};
use mission::home::Numbering;
use mission::protocol::In;

use super::super::commands::{BadParam, Command, CommandRequest};
use super::super::io::GcsInput;
use super::super::modes::FlightMode;
use super::inbound::{self, for_us};

/// PX4's main modes (`PX4_CUSTOM_MAIN_MODE_*`) and AUTO sub modes
/// (`PX4_CUSTOM_SUB_MODE_AUTO_*`) that the vehicle flies.
mod number {
    pub const MANUAL: u8 = 1;
    pub const ALTCTL: u8 = 2;
    pub const POSCTL: u8 = 3;
    pub const AUTO: u8 = 4;
    pub const OFFBOARD: u8 = 6;
    pub const STABILIZED: u8 = 7;
    pub const LOITER: u8 = 3;
    pub const MISSION: u8 = 4;
    pub const RTL: u8 = 5;
    pub const LAND: u8 = 6;
}

/// What a refused PX4 mode is told.
const MODES: &str = "a PX4 mode this vehicle flies: MANUAL 1, ALTCTL 2, POSCTL 3, \
                     AUTO 4 with LOITER 3 / MISSION 4 / RTL 5 / LAND 6, OFFBOARD 6, STABILIZED 7";

/// PX4's (main mode, sub mode) of a mode.
pub fn px4_mode(mode: FlightMode) -> (u8, u8) {
    use number::*;
    match mode {
        FlightMode::Manual => (MANUAL, 0),
        FlightMode::Stabilize => (STABILIZED, 0),
        FlightMode::AltHold => (ALTCTL, 0),
        FlightMode::PosHold => (AUTO, LOITER),
        FlightMode::Auto => (AUTO, MISSION),
        FlightMode::Guided => (OFFBOARD, 0),
        FlightMode::Surface => (AUTO, LAND),
        FlightMode::Rtl => (AUTO, RTL),
    }
}

/// The mode of PX4's (main mode, sub mode); sub mode 0 is "none" outside AUTO.
pub fn mode_of(main: u8, sub: u8) -> Option<FlightMode> {
    if main == number::POSCTL && sub == 0 {
        return Some(FlightMode::PosHold);
    }
    FlightMode::ALL
        .into_iter()
        .find(|m| px4_mode(*m) == (main, sub))
}

/// PX4's custom_mode union of a mode.
pub fn custom_mode(mode: FlightMode) -> u32 {
    let (main, sub) = px4_mode(mode);
    u32::from(main) << 16 | u32::from(sub) << 24
}

/// PX4's custom_mode of an ArduSub custom mode number (0 for none).
fn from_ardusub(n: u32) -> u32 {
    FlightMode::from_custom_mode(n).map_or(0, custom_mode)
}

/// Decodes a message from a PX4-convention link into the core's (ArduSub-numbered)
/// input; `None` when it is for another system.
pub fn decode(msg: &MavMessage, sys: u8, comp: u8) -> Option<GcsInput> {
    let command = match msg {
        MavMessage::COMMAND_LONG(c) if for_us(c.target_system, c.target_component, sys, comp) => {
            let p = [
                c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
            ];
            Some((c.command, p, c.confirmation))
        }
        MavMessage::COMMAND_INT(c) if for_us(c.target_system, c.target_component, sys, comp) => {
            let p = [
                c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
            ];
            Some((c.command, p, 0))
        }
        _ => None,
    };
    if let Some((cmd, mut p, confirmation)) = command {
        // PX4's tools send an unused parameter as NaN (MAVSDK's `maybe_reserved`): where
        // ArduSub's convention needs a number and NaN can only mean "not given", it is
        // the parameter's default (ARM_DISARM not forced, DO_SET_MISSION_CURRENT no
        // reset). On an ArduSub link NaN there stays refused.
        if matches!(
            cmd,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM | MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT
        ) && p[1].is_nan()
        {
            p[1] = 0.0;
            return Some(renumbered(inbound::request(cmd, p, confirmation)));
        }
        if cmd == MavCmd::MAV_CMD_DO_SET_MODE {
            return Some(GcsInput::Command(CommandRequest {
                cmd: cmd.into(),
                command: set_mode(&p).unwrap_or_else(|bad| Command::Malformed {
                    command: "DO_SET_MODE".into(),
                    bad,
                }),
                params: p,
                confirmation,
            }));
        }
    }
    if let MavMessage::SET_MODE(m) = msg
        && (m.target_system == sys || m.target_system == 0)
    {
        return Some(set_mode_message(m));
    }
    let input = inbound::decode(msg, sys, comp)?;
    Some(match (input, msg) {
        (GcsInput::ParamSet { id, .. }, MavMessage::PARAM_SET(p)) => GcsInput::ParamSet {
            id,
            value: from_bytewise(p.param_value, p.param_type),
        },
        (input, _) => renumbered(input),
    })
}

/// DO_SET_MODE(base, main, sub) in PX4's numbers.
fn set_mode(p: &[f32; 7]) -> Result<Command, BadParam> {
    let byte = |i: usize, expected| {
        let v = p[i];
        if v.is_finite() && v.fract() == 0.0 && (0.0..=255.0).contains(&v) {
            Ok(v as u8)
        } else {
            Err(BadParam {
                param: i as u8 + 1,
                value: v,
                expected,
            })
        }
    };
    let base = byte(0, "a base mode (whole, 0..255)")?;
    if base & MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() == 0 {
        return Ok(Command::SetMode { custom_mode: None });
    }
    let main = byte(1, MODES)?;
    // NaN is "not given" (MAVLink's convention for an unused parameter).
    let sub = if p[2].is_nan() { 0 } else { byte(2, MODES)? };
    match mode_of(main, sub) {
        Some(mode) => Ok(Command::SetMode {
            custom_mode: Some(mode.custom_mode()),
        }),
        None => Err(BadParam {
            param: if sub == 0 { 2 } else { 3 },
            value: p[if sub == 0 { 1 } else { 2 }],
            expected: MODES,
        }),
    }
}

/// SET_MODE with PX4's custom_mode union.
fn set_mode_message(m: &mav::SET_MODE_DATA) -> GcsInput {
    let custom = m
        .base_mode
        .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED);
    let (main, sub) = ((m.custom_mode >> 16) as u8, (m.custom_mode >> 24) as u8);
    let mode = mode_of(main, sub);
    if custom && (m.custom_mode & 0xffff != 0 || mode.is_none()) {
        return GcsInput::Malformed {
            message: "SET_MODE",
            reason: format!(
                "custom_mode {:#x} (main {main}, sub {sub}) is not {MODES}",
                m.custom_mode
            ),
        };
    }
    GcsInput::SetMode {
        custom_mode: mode.map_or(0, FlightMode::custom_mode),
        custom,
        ack: MavCmd::MAV_CMD_DO_SET_MODE.into(),
    }
}

/// Mission numbers from PX4's (from 0, no home) to ArduSub's (home at 0).
fn renumbered(input: GcsInput) -> GcsInput {
    let up = |seq: u16| seq.saturating_add(1);
    match input {
        GcsInput::Mission(In::Count {
            count,
            mission_type,
            ..
        }) => GcsInput::Mission(In::Count {
            count,
            mission_type,
            numbering: Numbering::FromZero,
        }),
        GcsInput::Mission(In::RequestList { mission_type, .. }) => {
            GcsInput::Mission(In::RequestList {
                mission_type,
                numbering: Numbering::FromZero,
            })
        }
        GcsInput::MissionSetCurrent { seq } => GcsInput::MissionSetCurrent { seq: up(seq) },
        GcsInput::Command(mut c) => {
            match &mut c.command {
                Command::SetMissionCurrent { seq: Some(s), .. } => *s = up(*s),
                Command::MissionStart { first } => *first = up(*first),
                _ => {}
            }
            GcsInput::Command(c)
        }
        input => input,
    }
}

/// A PARAM_SET value in PX4's bytewise encoding, as the number it carries.
fn from_bytewise(v: f32, ty: MavParamType) -> f32 {
    let b = v.to_le_bytes();
    use MavParamType as T;
    match ty {
        T::MAV_PARAM_TYPE_UINT8 => f32::from(b[0]),
        T::MAV_PARAM_TYPE_INT8 => f32::from(b[0] as i8),
        T::MAV_PARAM_TYPE_UINT16 => f32::from(u16::from_le_bytes([b[0], b[1]])),
        T::MAV_PARAM_TYPE_INT16 => f32::from(i16::from_le_bytes([b[0], b[1]])),
        T::MAV_PARAM_TYPE_UINT32 => u32::from_le_bytes(b) as f32,
        T::MAV_PARAM_TYPE_INT32 => i32::from_le_bytes(b) as f32,
        _ => v,
    }
}

/// Turns a message the ArduSub convention encodes into PX4's.
pub fn adapt(msg: &mut MavMessage) {
    match msg {
        MavMessage::HEARTBEAT(h) => {
            h.autopilot = MavAutopilot::MAV_AUTOPILOT_PX4;
            h.custom_mode = from_ardusub(h.custom_mode);
        }
        MavMessage::CURRENT_MODE(m) => {
            m.custom_mode = from_ardusub(m.custom_mode);
            m.intended_custom_mode = from_ardusub(m.intended_custom_mode);
        }
        MavMessage::AVAILABLE_MODES(m) => m.custom_mode = from_ardusub(m.custom_mode),
        MavMessage::PARAM_VALUE(p) if p.param_type == MavParamType::MAV_PARAM_TYPE_INT32 => {
            // ArduSub's encoding is the C cast, so the value is the whole number.
            p.param_value = f32::from_le_bytes((p.param_value as i32).to_le_bytes());
        }
        MavMessage::AUTOPILOT_VERSION(v) => {
            use MavProtocolCapability as C;
            v.capabilities
                .remove(C::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST);
            v.capabilities
                .insert(C::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE);
        }
        MavMessage::MISSION_CURRENT(m) => {
            m.seq = m.seq.saturating_sub(1);
            if m.total != u16::MAX {
                m.total = m.total.saturating_sub(1);
            }
        }
        MavMessage::MISSION_ITEM_REACHED(m) => m.seq = m.seq.saturating_sub(1),
        _ => {}
    }
}

#[cfg(test)]
#[path = "px4_tests.rs"]
mod tests;
