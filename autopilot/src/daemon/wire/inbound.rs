//! MAVLink in: ODOMETRY from the plant into a [`Measurement`], ground-station messages
//! into a [`GcsInput`] (the mission ones through [`super::mission`]).
//!
//! COMMAND_LONG and COMMAND_INT parameters are decoded into [`Command`], each field
//! checked for its encoding: a flag is exactly 0 or 1, a number meant as an integer is
//! whole and in range, and NaN or infinity is never read as a value. A parameter that
//! fails decodes as [`Command::Malformed`]. A message id in a command becomes the
//! daemon's [`super::super::commands::Message`] ([`super::message`]).
//!
//! SET_MODE and MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES are deprecated in the MAVLink
//! spec but still what pymavlink, MAVProxy and QGroundControl send, so they are served.
#![allow(deprecated)]

use mavlink::MessageData;
use mavlink::dialects::common::{
    self as mav, MavCmd, MavFrame, MavMessage, MavModeFlag, MavType, PositionTargetTypemask,
};

use super::super::commands::{BadParam, Command, CommandId, CommandRequest, Message};
use super::super::io::{
    BadMeasurement, GcsInput, Global, GlobalSetpoint, Measurement, Setpoint, SetpointUse, Sticks,
};

/// param2 of MAV_CMD_COMPONENT_ARM_DISARM that skips the checks (MAVLink spec).
pub const FORCE_MAGIC: f32 = 21196.0;

/// param2 with which ArduPilot (and QGroundControl for it) force-arms.
pub const ARDUPILOT_FORCE_ARM: f32 = 2989.0;

impl From<MavCmd> for CommandId {
    fn from(c: MavCmd) -> Self {
        CommandId(c as u16)
    }
}

/// Parses an ODOMETRY from the plant.
pub fn measurement(o: &mav::ODOMETRY_DATA) -> Result<Measurement, BadMeasurement> {
    if o.frame_id != MavFrame::MAV_FRAME_LOCAL_NED {
        return Err(BadMeasurement::Frame);
    }
    let q = o.q.map(f64::from);
    let norm = q.iter().map(|x| x * x).sum::<f64>();
    if ![o.x, o.y, o.z].iter().all(|v| v.is_finite()) || !norm.is_finite() || norm < 1e-6 {
        return Err(BadMeasurement::NotFinite);
    }
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    Ok(Measurement {
        time_usec: o.time_usec,
        pos: [f64::from(o.x), f64::from(o.y), f64::from(o.z)],
        yaw: (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)),
    })
}

/// Whether a message for (target_system, target_component) is for system `sys`,
/// component `comp` (0 is broadcast).
pub(super) fn for_us(target_system: u8, target_component: u8, sys: u8, comp: u8) -> bool {
    (target_system == 0 || target_system == sys)
        && (target_component == 0 || target_component == comp)
}

fn param_id(c: &mavlink::types::CharArray<16>) -> String {
    c.to_str().unwrap_or("").to_string()
}

fn axis(v: i16) -> Option<f64> {
    (v != i16::MAX).then(|| f64::from(v) / 1000.0)
}

/// A command's request: `cmd` with its parameters decoded.
pub(super) fn request(cmd: MavCmd, params: [f32; 7], confirmation: u8) -> GcsInput {
    GcsInput::Command(CommandRequest {
        cmd: cmd.into(),
        command: command(cmd, &params),
        params,
        confirmation,
    })
}

/// Decodes a ground-station message addressed to system `sys`, component `comp` (or
/// broadcast); `None` when it is for another system.
pub fn decode(msg: &MavMessage, sys: u8, comp: u8) -> Option<GcsInput> {
    use mavlink::Message;
    if let Some(input) = super::mission::inbound(msg) {
        let (ts, tc) = (
            msg.target_system_id().unwrap_or(0),
            msg.target_component_id().unwrap_or(0),
        );
        return for_us(ts, tc, sys, comp).then_some(input);
    }
    Some(match msg {
        MavMessage::HEARTBEAT(h) => GcsInput::Heartbeat {
            gcs: h.mavtype == MavType::MAV_TYPE_GCS,
        },
        MavMessage::COMMAND_LONG(c) if for_us(c.target_system, c.target_component, sys, comp) => {
            let p = [
                c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
            ];
            request(c.command, p, c.confirmation)
        }
        MavMessage::COMMAND_INT(c) if for_us(c.target_system, c.target_component, sys, comp) => {
            let p = [
                c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
            ];
            let mut input = request(c.command, p, 0);
            // A place in COMMAND_INT is exact in 1e-7 deg; its f32 copy is not.
            let exact = (f64::from(c.x) * 1e-7, f64::from(c.y) * 1e-7);
            match &mut input {
                GcsInput::Command(CommandRequest {
                    command: Command::SetHome { lat, lon, .. },
                    ..
                }) => (*lat, *lon) = exact,
                GcsInput::Command(CommandRequest {
                    command:
                        Command::Reposition {
                            lat,
                            lon,
                            unsupported_frame,
                            ..
                        },
                    ..
                }) => {
                    (*lat, *lon) = exact;
                    *unsupported_frame = unsupported_global(c.frame);
                }
                _ => {}
            }
            input
        }
        MavMessage::FILE_TRANSFER_PROTOCOL(f)
            if for_us(f.target_system, f.target_component, sys, comp) =>
        {
            GcsInput::FileTransfer {
                seq: u16::from_le_bytes([f.payload[0], f.payload[1]]),
                session: f.payload[2],
                opcode: f.payload[3],
            }
        }
        MavMessage::TIMESYNC(t) => GcsInput::Timesync {
            tc1: t.tc1,
            ts1: t.ts1,
        },
        MavMessage::SET_HOME_POSITION(h) if h.target_system == sys || h.target_system == 0 => {
            GcsInput::SetHome(Global {
                lat: f64::from(h.latitude) * 1e-7,
                lon: f64::from(h.longitude) * 1e-7,
                alt: f64::from(h.altitude) * 1e-3,
            })
        }
        MavMessage::SET_MODE(m) if m.target_system == sys || m.target_system == 0 => {
            GcsInput::SetMode {
                custom_mode: m.custom_mode,
                custom: m
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
                ack: MavCmd::MAV_CMD_DO_SET_MODE.into(),
            }
        }
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(s)
            if for_us(s.target_system, s.target_component, sys, comp) =>
        {
            GcsInput::Setpoint(Setpoint {
                local_ned: s.coordinate_frame == MavFrame::MAV_FRAME_LOCAL_NED,
                used: setpoint_use(s.type_mask),
                pos: [s.x, s.y, s.z].map(f64::from),
                vel: [s.vx, s.vy, s.vz].map(f64::from),
                acc: [s.afx, s.afy, s.afz].map(f64::from),
                yaw: f64::from(s.yaw),
                yaw_rate: f64::from(s.yaw_rate),
            })
        }
        MavMessage::SET_POSITION_TARGET_GLOBAL_INT(s)
            if for_us(s.target_system, s.target_component, sys, comp) =>
        {
            GcsInput::GlobalSetpoint(GlobalSetpoint {
                unsupported_frame: unsupported_global(s.coordinate_frame),
                lat: f64::from(s.lat_int) * 1e-7,
                lon: f64::from(s.lon_int) * 1e-7,
                alt: f64::from(s.alt),
                setpoint: Setpoint {
                    local_ned: true,
                    used: setpoint_use(s.type_mask),
                    pos: [0.0; 3],
                    vel: [s.vx, s.vy, s.vz].map(f64::from),
                    acc: [s.afx, s.afy, s.afz].map(f64::from),
                    yaw: f64::from(s.yaw),
                    yaw_rate: f64::from(s.yaw_rate),
                },
            })
        }
        MavMessage::MANUAL_CONTROL(m) if m.target == sys || m.target == 0 => {
            let ok = |v: i16, lo: i16| v == i16::MAX || (lo..=1000).contains(&v);
            if !(ok(m.x, -1000) && ok(m.y, -1000) && ok(m.z, 0) && ok(m.r, -1000)) {
                return Some(GcsInput::Malformed {
                    message: "MANUAL_CONTROL",
                    reason: format!(
                        "x {} y {} z {} r {}: x, y, r are -1000..1000, z 0..1000",
                        m.x, m.y, m.z, m.r
                    ),
                });
            }
            GcsInput::Sticks(Sticks {
                x: axis(m.x),
                y: axis(m.y),
                // ArduSub: 0..1000, 500 neutral, 1000 up; body z is positive down.
                z: (m.z != i16::MAX).then(|| -(f64::from(m.z) - 500.0) / 500.0),
                r: axis(m.r),
            })
        }
        MavMessage::PARAM_REQUEST_LIST(p)
            if for_us(p.target_system, p.target_component, sys, comp) =>
        {
            GcsInput::ParamRequestList
        }
        MavMessage::PARAM_REQUEST_READ(p)
            if for_us(p.target_system, p.target_component, sys, comp) =>
        {
            let id = param_id(&p.param_id);
            GcsInput::ParamRequestRead {
                id: (!id.is_empty()).then_some(id),
                index: p.param_index,
            }
        }
        MavMessage::PARAM_SET(p) if for_us(p.target_system, p.target_component, sys, comp) => {
            GcsInput::ParamSet {
                id: param_id(&p.param_id),
                value: p.param_value,
            }
        }
        m if m.target_system_id().is_some_and(|t| t != 0 && t != sys) => return None,
        m => GcsInput::Other(m.message_name()),
    })
}

/// The fields a SET_POSITION_TARGET_* type_mask uses (its ignore bits clear).
fn setpoint_use(m: PositionTargetTypemask) -> SetpointUse {
    use PositionTargetTypemask as T;
    let used = |f: T| !m.contains(f);
    SetpointUse {
        pos: [
            used(T::POSITION_TARGET_TYPEMASK_X_IGNORE),
            used(T::POSITION_TARGET_TYPEMASK_Y_IGNORE),
            used(T::POSITION_TARGET_TYPEMASK_Z_IGNORE),
        ],
        vel: [
            used(T::POSITION_TARGET_TYPEMASK_VX_IGNORE),
            used(T::POSITION_TARGET_TYPEMASK_VY_IGNORE),
            used(T::POSITION_TARGET_TYPEMASK_VZ_IGNORE),
        ],
        acc: [
            used(T::POSITION_TARGET_TYPEMASK_AX_IGNORE),
            used(T::POSITION_TARGET_TYPEMASK_AY_IGNORE),
            used(T::POSITION_TARGET_TYPEMASK_AZ_IGNORE),
        ],
        yaw: used(T::POSITION_TARGET_TYPEMASK_YAW_IGNORE),
        yaw_rate: used(T::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE),
    }
}

/// `None` for a global frame the daemon reads (GLOBAL, GLOBAL_RELATIVE_ALT and their
/// _INT forms: altitude negative below the surface), else the frame's number. Terrain
/// frames are not read: the daemon knows no seabed.
fn unsupported_global(f: MavFrame) -> Option<u8> {
    use MavFrame as F;
    match f {
        F::MAV_FRAME_GLOBAL
        | F::MAV_FRAME_GLOBAL_INT
        | F::MAV_FRAME_GLOBAL_RELATIVE_ALT
        | F::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => None,
        other => Some(other as u8),
    }
}

fn bad(i: usize, p: &[f32; 7], expected: &'static str) -> BadParam {
    BadParam {
        param: i as u8 + 1,
        value: p[i],
        expected,
    }
}

/// param `i` as a flag: exactly 0 or 1.
fn flag(p: &[f32; 7], i: usize) -> Result<bool, BadParam> {
    match p[i] {
        0.0 => Ok(false),
        1.0 => Ok(true),
        _ => Err(bad(i, p, "0 or 1")),
    }
}

/// param `i` as a whole number in [lo, hi].
fn whole(
    p: &[f32; 7],
    i: usize,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<f64, BadParam> {
    let v = f64::from(p[i]);
    if v.is_finite() && v.fract() == 0.0 && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(bad(i, p, expected))
    }
}

/// param `i` finite.
fn finite(p: &[f32; 7], i: usize, expected: &'static str) -> Result<f64, BadParam> {
    let v = f64::from(p[i]);
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad(i, p, expected))
    }
}

/// The command's name in texts: `MAV_CMD_COMPONENT_ARM_DISARM` is `ARM_DISARM`.
fn name(cmd: MavCmd) -> String {
    let name = format!("{cmd:?}");
    let name = name.trim_start_matches("MAV_CMD_");
    name.trim_start_matches("COMPONENT_").to_string()
}

/// Decodes the parameters of `cmd` (COMMAND_INT's x, y, z are params 5 to 7).
pub fn command(cmd: MavCmd, p: &[f32; 7]) -> Command {
    decode_command(cmd, p).unwrap_or_else(|bad| Command::Malformed {
        command: name(cmd),
        bad,
    })
}

fn decode_command(cmd: MavCmd, p: &[f32; 7]) -> Result<Command, BadParam> {
    const ID: &str = "a message id (whole, 0..16777215)";
    let id = |p: &[f32; 7]| whole(p, 0, 0.0, 16_777_215.0, ID).map(|id| id as u32);
    Ok(match cmd {
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
            let arm = flag(p, 0)?;
            if !p[1].is_finite() {
                return Err(bad(1, p, "a number (21196 = force)"));
            }
            Command::ArmDisarm {
                arm,
                force: p[1] == FORCE_MAGIC || (arm && p[1] == ARDUPILOT_FORCE_ARM),
            }
        }
        MavCmd::MAV_CMD_DO_SET_MODE => {
            let base = whole(p, 0, 0.0, 255.0, "a base mode (whole, 0..255)")? as u32;
            // ArduSub's encoding has no sub mode; PX4's AUTO.MISSION is (4, 4), and 4
            // alone is GUIDED here: a sub mode is refused, never read as another mode.
            // NaN is "not given" (MAVLink's convention for an unused parameter).
            if !p[2].is_nan() {
                whole(
                    p,
                    2,
                    0.0,
                    0.0,
                    "0: ArduSub modes have no sub mode (PX4's have)",
                )?;
            }
            let custom = (base & MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as u32) != 0;
            Command::SetMode {
                custom_mode: if custom {
                    Some(whole(p, 1, 0.0, f64::from(u32::MAX), "a custom mode (whole)")? as u32)
                } else {
                    None
                },
            }
        }
        MavCmd::MAV_CMD_REQUEST_MESSAGE => match id(p)? {
            mav::AVAILABLE_MODES_DATA::ID => Command::RequestModes {
                index: whole(p, 1, 0.0, 255.0, "a mode index (whole, 0 = all)")? as u8,
            },
            id => Command::RequestMessage {
                message: super::message(id),
            },
        },
        MavCmd::MAV_CMD_DO_SET_STANDARD_MODE => {
            let number = whole(p, 0, 0.0, 255.0, "a MAV_STANDARD_MODE (whole)")? as u8;
            Command::SetStandardMode {
                mode: super::station::mode_of_standard(number),
                number,
            }
        }
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => {
            let id = id(p)?;
            Command::SetMessageInterval {
                id,
                stream: match super::message(id) {
                    Some(Message::Stream(s)) => Some(s),
                    _ => None,
                },
                interval_us: finite(p, 1, "an interval (us; -1 off, 0 default)")?,
            }
        }
        MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => Command::RequestCapabilities,
        MavCmd::MAV_CMD_REQUEST_PROTOCOL_VERSION => Command::RequestProtocolVersion,
        MavCmd::MAV_CMD_DO_SET_HOME => Command::SetHome {
            current: flag(p, 0)?,
            lat: f64::from(p[4]),
            lon: f64::from(p[5]),
            alt: f64::from(p[6]),
        },
        MavCmd::MAV_CMD_CONDITION_YAW => {
            let relative = flag(p, 3)?;
            let angle_deg = if relative {
                finite(p, 0, "an angle (deg, -360..360 relative)")
                    .ok()
                    .filter(|a| a.abs() <= 360.0)
                    .ok_or_else(|| bad(0, p, "an angle (deg, -360..360 relative)"))?
            } else {
                finite(p, 0, "an angle (deg, 0..360)")
                    .ok()
                    .filter(|a| (0.0..=360.0).contains(a))
                    .ok_or_else(|| bad(0, p, "an angle (deg, 0..360)"))?
            };
            Command::ConditionYaw {
                angle_deg,
                direction: whole(p, 2, -1.0, 1.0, "a direction (-1 ccw, 0 shortest, 1 cw)")?,
                relative,
            }
        }
        MavCmd::MAV_CMD_DO_CHANGE_SPEED => Command::ChangeSpeed {
            kind: whole(p, 0, 0.0, 3.0, "a speed type (0..3)")? as u32,
            speed: finite(p, 1, "a speed (m/s; -1 no change)")?,
        },
        MavCmd::MAV_CMD_NAV_LAND => Command::Land,
        MavCmd::MAV_CMD_NAV_LOITER_UNLIM => Command::LoiterUnlim,
        MavCmd::MAV_CMD_DO_REPOSITION => {
            // param2 is a bitmask (MAV_DO_REPOSITION_FLAGS); NaN is "not given".
            let flags = if p[1].is_nan() {
                0
            } else {
                whole(p, 1, 0.0, 255.0, "a MAV_DO_REPOSITION_FLAGS bitmask")? as u32
            };
            // A COMMAND_LONG's frame: ArduPilot converts it as GLOBAL_RELATIVE_ALT,
            // its latitude and longitude the f32 degrees of param5 and param6.
            Command::Reposition {
                change_mode: flags & 1 == 1,
                unsupported_frame: None,
                lat: f64::from(p[4]),
                lon: f64::from(p[5]),
                alt: f64::from(p[6]),
            }
        }
        MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => Command::ReturnToLaunch,
        MavCmd::MAV_CMD_MISSION_START => Command::MissionStart {
            first: whole(p, 0, 0.0, 65535.0, "an item number (whole, 0..65535)")? as u16,
        },
        MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT => {
            let seq = whole(p, 0, -1.0, 65535.0, "an item number (whole; -1 no change)")?;
            Command::SetMissionCurrent {
                seq: (seq >= 0.0).then_some(seq as u16),
                reset: flag(p, 1)?,
            }
        }
        _ => Command::Unsupported,
    })
}

#[cfg(test)]
#[path = "inbound_tests.rs"]
mod tests;
