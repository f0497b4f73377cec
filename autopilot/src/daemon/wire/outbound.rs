//! MAVLink out: an [`Actuation`] into HIL_ACTUATOR_CONTROLS for the plant, an [`Out`]
//! into the messages ground stations receive (the mission ones through
//! [`super::mission`]).
// MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT and PROTOCOL_VERSION are deprecated, still what
// older ground stations and QGroundControl read.
#![allow(deprecated)]

use mavlink::dialects::common::{
    self as mav, HilActuatorControlsFlags, MavAutopilot, MavCmd, MavFrame, MavMessage, MavModeFlag,
    MavParamError, MavParamType, MavProtocolCapability, MavResult, MavSeverity, MavState,
    MavSysStatusSensor, MavType, PositionTargetTypemask,
};
use num_traits::FromPrimitive;

use super::super::commands::{AckResult, CommandId};
use super::super::io::{Actuation, Out, Severity, SystemState};
use super::super::modes::FlightMode;
use super::super::params::{ParamErrorCode, ParamType};
use super::station::{
    battery_status, cdeg, centiamps, cm_s, e7, millivolts, mm, percent, standard_mode,
};
use super::{mission, raw, station};

/// The autopilot type in every HEARTBEAT: ArduPilot's, so that QGroundControl picks its
/// ArduSub firmware plugin (mode names and setting, mission start) and MAVSDK its
/// ArduPilot conventions (parameters C-cast, mode numbers); pymavlink and MAVProxy name
/// the modes by ArduSub's numbers for any autopilot type. docs/ground-stations.md gives
/// the evidence from each client's source.
pub const IDENTITY: MavAutopilot = MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA;

/// The MAV_CMD of a command id: ids come from decoded commands, so rust-mavlink knows
/// them.
fn mav_cmd(id: CommandId) -> MavCmd {
    MavCmd::from_u16(id.0).unwrap_or_default()
}

/// The HIL_ACTUATOR_CONTROLS of an actuation.
pub fn actuator_controls(a: &Actuation) -> MavMessage {
    let mut controls = [0.0f32; 16];
    for (c, v) in controls.iter_mut().zip(a.commands) {
        *c = v as f32;
    }
    let mut mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if a.armed {
        mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HIL_ACTUATOR_CONTROLS(mav::HIL_ACTUATOR_CONTROLS_DATA {
        time_usec: a.time_usec,
        controls,
        mode,
        flags: if a.lockstep {
            HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
        } else {
            HilActuatorControlsFlags::empty()
        },
    })
}

/// One message to frame: a `MavMessage`, or a COMMAND_ACK of a command number
/// rust-mavlink does not name (which a `MavMessage` cannot carry).
// Short-lived (framed at once), so the small variant's padding costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Frame {
    /// Any message rust-mavlink represents.
    Message(MavMessage),
    /// COMMAND_ACK of an unknown command number.
    Ack(raw::CommandAck),
}

/// The messages of an output, ready to frame.
pub fn frames(out: &Out) -> Vec<Frame> {
    match raw_ack(out) {
        Some(ack) => vec![Frame::Ack(ack)],
        None => encode(out).into_iter().map(Frame::Message).collect(),
    }
}

/// A COMMAND_ACK of a command number rust-mavlink does not name (`encode` cannot
/// carry it in a `MavMessage`), else `None`.
fn raw_ack(out: &Out) -> Option<raw::CommandAck> {
    let Out::CommandAck {
        cmd,
        result,
        target,
    } = out
    else {
        return None;
    };
    MavCmd::from_u16(cmd.0).is_none().then(|| raw::CommandAck {
        command: cmd.0,
        result: mav_result(*result) as u8,
        target_system: target.0,
        target_component: target.1,
    })
}

fn mav_result(r: AckResult) -> MavResult {
    match r {
        AckResult::Accepted => MavResult::MAV_RESULT_ACCEPTED,
        AckResult::Denied => MavResult::MAV_RESULT_DENIED,
        AckResult::Unsupported => MavResult::MAV_RESULT_UNSUPPORTED,
        AckResult::Failed => MavResult::MAV_RESULT_FAILED,
    }
}

/// Encodes an output (a STATUSTEXT may need several messages).
pub fn encode(out: &Out) -> Vec<MavMessage> {
    let one = |m| vec![m];
    match out {
        Out::Heartbeat { mode, armed, state } => {
            let mut base_mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
            if *armed {
                base_mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
            }
            if mode.controlled().iter().any(|c| *c) {
                base_mode |= MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
            }
            if matches!(mode, FlightMode::Guided | FlightMode::Auto) {
                base_mode |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
            }
            one(MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA {
                custom_mode: mode.custom_mode(),
                mavtype: MavType::MAV_TYPE_SUBMARINE,
                autopilot: IDENTITY,
                base_mode,
                system_status: match state {
                    SystemState::Uninit => MavState::MAV_STATE_UNINIT,
                    SystemState::Standby => MavState::MAV_STATE_STANDBY,
                    SystemState::Active => MavState::MAV_STATE_ACTIVE,
                    SystemState::Critical => MavState::MAV_STATE_CRITICAL,
                    SystemState::Emergency => MavState::MAV_STATE_EMERGENCY,
                },
                mavlink_version: 3,
            }))
        }
        Out::SysStatus {
            sensor_ok,
            motors_ok,
            load,
            prearm_ok,
            battery,
            sensors,
        } => {
            use MavSysStatusSensor as S;
            // The ideal position sensor is present unless the loop flies on the fused
            // estimate; the suite's own bits are `sensors::suite_bits`.
            let (suite, suite_health) = super::sensors::suite_bits(sensors);
            let mut present = suite
                | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
                | S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
                | S::MAV_SYS_STATUS_SENSOR_YAW_POSITION
                | S::MAV_SYS_STATUS_PREARM_CHECK;
            if !sensors.fused {
                present |= S::MAV_SYS_STATUS_SENSOR_VISION_POSITION;
            }
            if battery.is_some() {
                present |= S::MAV_SYS_STATUS_SENSOR_BATTERY;
            }
            // Healthy geofence bit while no fence exists, as ArduPilot reports it (MAVProxy
            // announces a "fence breach" otherwise).
            let mut health = (present - suite) | suite_health | S::MAV_SYS_STATUS_GEOFENCE;
            if !sensor_ok {
                health.remove(S::MAV_SYS_STATUS_SENSOR_VISION_POSITION);
            }
            if !motors_ok {
                health.remove(S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS);
            }
            if !prearm_ok {
                health.remove(S::MAV_SYS_STATUS_PREARM_CHECK);
            }
            if battery.is_some_and(|(_, healthy)| !healthy) {
                health.remove(S::MAV_SYS_STATUS_SENSOR_BATTERY);
            }
            let b = battery.map(|(b, _)| b);
            one(MavMessage::SYS_STATUS(mav::SYS_STATUS_DATA {
                onboard_control_sensors_present: present,
                onboard_control_sensors_enabled: present,
                onboard_control_sensors_health: health,
                load: *load,
                voltage_battery: b.map_or(u16::MAX, |b| millivolts(b.voltage_v)),
                current_battery: b.map_or(-1, |b| centiamps(b.current_a)),
                battery_remaining: b.map_or(-1, |b| percent(b.remaining_pct)),
                ..Default::default()
            }))
        }
        Out::EstimatorStatus(r) => one(super::sensors::estimator_status(r)),
        Out::Attitude {
            t_ms,
            yaw,
            yaw_rate,
        } => one(MavMessage::ATTITUDE(mav::ATTITUDE_DATA {
            time_boot_ms: *t_ms,
            yaw: model::wrap_angle(*yaw) as f32,
            yawspeed: *yaw_rate as f32,
            ..Default::default()
        })),
        Out::LocalPosition { t_ms, pos, vel } => one(MavMessage::LOCAL_POSITION_NED(
            mav::LOCAL_POSITION_NED_DATA {
                time_boot_ms: *t_ms,
                x: pos[0] as f32,
                y: pos[1] as f32,
                z: pos[2] as f32,
                vx: vel[0] as f32,
                vy: vel[1] as f32,
                vz: vel[2] as f32,
            },
        )),
        Out::VfrHud {
            speed,
            depth,
            climb,
            yaw,
            throttle,
        } => one(MavMessage::VFR_HUD(mav::VFR_HUD_DATA {
            airspeed: *speed as f32,
            groundspeed: *speed as f32,
            alt: -*depth as f32,
            climb: *climb as f32,
            heading: (model::wrap_angle(*yaw)
                .to_degrees()
                .rem_euclid(360.0)
                .round() as i16)
                % 360,
            throttle: *throttle,
        })),
        Out::ServoOutput { t_us, commands } => {
            let pwm = |k: usize| (1500.0 + 400.0 * commands[k].clamp(-1.0, 1.0)).round() as u16;
            one(MavMessage::SERVO_OUTPUT_RAW(mav::SERVO_OUTPUT_RAW_DATA {
                time_usec: *t_us as u32,
                servo1_raw: pwm(0),
                servo2_raw: pwm(1),
                servo3_raw: pwm(2),
                servo4_raw: pwm(3),
                servo5_raw: pwm(4),
                servo6_raw: pwm(5),
                port: 0,
                ..Default::default()
            }))
        }
        Out::PositionTarget { t_ms, reference: r } => one(MavMessage::POSITION_TARGET_LOCAL_NED(
            mav::POSITION_TARGET_LOCAL_NED_DATA {
                time_boot_ms: *t_ms,
                x: r.pos[0] as f32,
                y: r.pos[1] as f32,
                z: r.pos[2] as f32,
                vx: r.vel[0] as f32,
                vy: r.vel[1] as f32,
                vz: r.vel[2] as f32,
                afx: r.acc[0] as f32,
                afy: r.acc[1] as f32,
                afz: r.acc[2] as f32,
                yaw: model::wrap_angle(r.pos[3]) as f32,
                yaw_rate: r.vel[3] as f32,
                type_mask: PositionTargetTypemask::empty(),
                coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            },
        )),
        Out::Named { t_ms, name, value } => {
            one(MavMessage::NAMED_VALUE_FLOAT(mav::NAMED_VALUE_FLOAT_DATA {
                time_boot_ms: *t_ms,
                value: *value as f32,
                name: (*name).into(),
            }))
        }
        Out::StatusText { severity, text, id } => {
            let severity = match severity {
                Severity::Critical => MavSeverity::MAV_SEVERITY_CRITICAL,
                Severity::Error => MavSeverity::MAV_SEVERITY_ERROR,
                Severity::Warning => MavSeverity::MAV_SEVERITY_WARNING,
                Severity::Notice => MavSeverity::MAV_SEVERITY_NOTICE,
                Severity::Info => MavSeverity::MAV_SEVERITY_INFO,
            };
            let bytes = text.as_bytes();
            let mut chunks: Vec<&[u8]> = if bytes.is_empty() {
                vec![&[][..]]
            } else {
                bytes.chunks(50).collect()
            };
            // A chunked text ends with a chunk shorter than 50 characters (the spec's
            // terminator): one that fills its last chunk gets an empty one after it.
            if chunks.len() > 1 && chunks.last().is_some_and(|c| c.len() == 50) {
                chunks.push(&[][..]);
            }
            let n = chunks.len();
            chunks
                .into_iter()
                .enumerate()
                .map(|(k, c)| {
                    let mut data = [0u8; 50];
                    data[..c.len()].copy_from_slice(c);
                    MavMessage::STATUSTEXT(mav::STATUSTEXT_DATA {
                        severity,
                        text: data.into(),
                        id: if n > 1 { *id } else { 0 },
                        chunk_seq: k as u8,
                    })
                })
                .collect()
        }
        Out::CommandAck {
            cmd,
            result,
            target,
        } => one(MavMessage::COMMAND_ACK(mav::COMMAND_ACK_DATA {
            command: mav_cmd(*cmd),
            result: mav_result(*result),
            progress: 0,
            result_param2: 0,
            target_system: target.0,
            target_component: target.1,
        })),
        Out::ParamValue {
            id,
            value,
            kind,
            index,
            count,
        } => one(MavMessage::PARAM_VALUE(mav::PARAM_VALUE_DATA {
            param_value: *value as f32,
            param_count: *count,
            param_index: *index,
            param_id: id.as_str().into(),
            param_type: match kind {
                ParamType::Real32 => MavParamType::MAV_PARAM_TYPE_REAL32,
                ParamType::Int32 => MavParamType::MAV_PARAM_TYPE_INT32,
            },
        })),
        Out::AutopilotVersion { system_id } => {
            use MavProtocolCapability as C;
            let v = |s: &str| s.parse::<u32>().unwrap_or(0);
            // The type byte (lowest) is FIRMWARE_VERSION_TYPE_DEV (0): an OFFICIAL
            // type below ArduSub's stable version makes QGroundControl ask the user to
            // update the firmware.
            let version = (v(env!("CARGO_PKG_VERSION_MAJOR")) << 24)
                | (v(env!("CARGO_PKG_VERSION_MINOR")) << 16)
                | (v(env!("CARGO_PKG_VERSION_PATCH")) << 8);
            one(MavMessage::AUTOPILOT_VERSION(mav::AUTOPILOT_VERSION_DATA {
                capabilities: C::MAV_PROTOCOL_CAPABILITY_MISSION_INT
                    | C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | C::MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                    | C::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                    | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                    | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                    | C::MAV_PROTOCOL_CAPABILITY_MAVLINK2,
                uid: 0x4155_5600_0000_0000 | u64::from(*system_id),
                flight_sw_version: version,
                ..Default::default()
            }))
        }
        Out::Mission { target, msg } => one(mission::outbound(msg, *target)),
        Out::MissionCurrent(p) => one(mission::mission_current(p)),
        Out::ItemReached { seq } => one(MavMessage::MISSION_ITEM_REACHED(
            mav::MISSION_ITEM_REACHED_DATA { seq: *seq },
        )),
        Out::GlobalPosition {
            t_ms,
            global,
            vel,
            yaw,
            above_home,
        } => one(MavMessage::GLOBAL_POSITION_INT(
            mav::GLOBAL_POSITION_INT_DATA {
                time_boot_ms: *t_ms,
                lat: e7(global.lat),
                lon: e7(global.lon),
                alt: mm(global.alt),
                relative_alt: mm(*above_home),
                vx: cm_s(vel[0]),
                vy: cm_s(vel[1]),
                vz: cm_s(vel[2]),
                hdg: cdeg(*yaw),
            },
        )),
        Out::Home { global, pos, t_us } => {
            one(MavMessage::HOME_POSITION(mav::HOME_POSITION_DATA {
                latitude: e7(global.lat),
                longitude: e7(global.lon),
                altitude: mm(global.alt),
                x: pos[0] as f32,
                y: pos[1] as f32,
                z: pos[2] as f32,
                q: [1.0, 0.0, 0.0, 0.0],
                approach_x: 0.0,
                approach_y: 0.0,
                approach_z: 0.0,
                time_usec: *t_us,
            }))
        }
        Out::ExtendedSysState { armed } => one(MavMessage::EXTENDED_SYS_STATE(
            mav::EXTENDED_SYS_STATE_DATA {
                vtol_state: mav::MavVtolState::MAV_VTOL_STATE_UNDEFINED,
                landed_state: if *armed {
                    mav::MavLandedState::MAV_LANDED_STATE_IN_AIR
                } else {
                    mav::MavLandedState::MAV_LANDED_STATE_ON_GROUND
                },
            },
        )),
        Out::SystemTime { unix_us, boot_ms } => {
            one(MavMessage::SYSTEM_TIME(mav::SYSTEM_TIME_DATA {
                time_unix_usec: *unix_us,
                time_boot_ms: *boot_ms,
            }))
        }
        Out::Timesync { tc1, ts1, target } => one(MavMessage::TIMESYNC(mav::TIMESYNC_DATA {
            tc1: *tc1,
            ts1: *ts1,
            target_system: target.0,
            target_component: target.1,
        })),
        Out::ProtocolVersion => one(MavMessage::PROTOCOL_VERSION(mav::PROTOCOL_VERSION_DATA {
            version: 200,
            min_version: 100,
            max_version: 200,
            ..Default::default()
        })),
        Out::ParamError {
            id,
            index,
            error,
            target,
        } => one(MavMessage::PARAM_ERROR(mav::PARAM_ERROR_DATA {
            target_system: target.0,
            target_component: target.1,
            param_id: id.as_str().into(),
            param_index: *index,
            error: match error {
                ParamErrorCode::DoesNotExist => MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST,
                ParamErrorCode::ValueOutOfRange => {
                    MavParamError::MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
                }
                ParamErrorCode::PermissionDenied => {
                    MavParamError::MAV_PARAM_ERROR_PERMISSION_DENIED
                }
                ParamErrorCode::ReadOnly => MavParamError::MAV_PARAM_ERROR_READ_ONLY,
            },
        })),
        Out::Battery(b) => one(battery_status(b)),
        Out::AvailableMode { index, count, mode } => {
            one(MavMessage::AVAILABLE_MODES(mav::AVAILABLE_MODES_DATA {
                custom_mode: mode.custom_mode(),
                properties: mav::MavModeProperty::empty(),
                number_modes: *count,
                mode_index: *index,
                standard_mode: standard_mode(*mode),
                mode_name: mode.name().into(),
            }))
        }
        Out::CurrentMode { mode, intended } => {
            one(MavMessage::CURRENT_MODE(mav::CURRENT_MODE_DATA {
                custom_mode: mode.custom_mode(),
                intended_custom_mode: intended.map_or(0, |m| m.custom_mode()),
                standard_mode: standard_mode(*mode),
            }))
        }
        Out::FtpNak {
            seq,
            session,
            opcode,
            error,
            target,
        } => one(station::ftp_nak(*seq, *session, *opcode, *error, *target)),
        Out::Origin { origin, t_us } => {
            one(MavMessage::GPS_GLOBAL_ORIGIN(mav::GPS_GLOBAL_ORIGIN_DATA {
                latitude: (origin.lat * 1e7).round() as i32,
                longitude: (origin.lon * 1e7).round() as i32,
                altitude: 0,
                time_usec: *t_us,
            }))
        }
    }
}
