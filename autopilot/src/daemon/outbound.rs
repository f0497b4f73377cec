//! What the daemon sends to ground stations, as its own types, and their MAVLink
//! encoding (the other half of [`super::bridge`]).
#![allow(deprecated)] // MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT is what the issue asks for

use guidance::Reference;
use mavlink::dialects::common::{
    self as mav, MavAutopilot, MavCmd, MavFrame, MavMessage, MavModeFlag, MavParamType,
    MavProtocolCapability, MavResult, MavSeverity, MavState, MavSysStatusSensor, MavType,
    PositionTargetTypemask,
};
use mission::Origin;

use super::mission_wire::{self, Progress};

use super::modes::FlightMode;
use super::params::ParamType;

/// HEARTBEAT system_status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SystemState {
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

/// COMMAND_ACK result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AckResult {
    /// MAV_RESULT_ACCEPTED.
    Accepted,
    /// MAV_RESULT_DENIED.
    Denied,
    /// MAV_RESULT_UNSUPPORTED.
    Unsupported,
    /// MAV_RESULT_FAILED.
    Failed,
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
    },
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
        /// The command.
        cmd: MavCmd,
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
}

/// The message id each telemetry kind is requested by.
pub fn message_id(name: &str) -> Option<u32> {
    use mavlink::Message;
    MavMessage::message_id_from_name(name)
}

/// Encodes an output (a STATUSTEXT may need several messages).
pub fn outbound(out: &Out) -> Vec<MavMessage> {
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
                autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
                base_mode,
                system_status: match state {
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
        } => {
            use MavSysStatusSensor as S;
            let present = S::MAV_SYS_STATUS_SENSOR_VISION_POSITION
                | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
                | S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
                | S::MAV_SYS_STATUS_SENSOR_YAW_POSITION;
            // Healthy geofence bit while no fence exists, as ArduPilot reports it (MAVProxy
            // announces a "fence breach" otherwise).
            let mut health = present | S::MAV_SYS_STATUS_GEOFENCE;
            if !sensor_ok {
                health.remove(S::MAV_SYS_STATUS_SENSOR_VISION_POSITION);
            }
            if !motors_ok {
                health.remove(S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS);
            }
            one(MavMessage::SYS_STATUS(mav::SYS_STATUS_DATA {
                onboard_control_sensors_present: present,
                onboard_control_sensors_enabled: present,
                onboard_control_sensors_health: health,
                load: *load,
                voltage_battery: u16::MAX,
                current_battery: -1,
                battery_remaining: -1,
                ..Default::default()
            }))
        }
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
            let chunks: Vec<&[u8]> = if bytes.is_empty() {
                vec![&[][..]]
            } else {
                bytes.chunks(50).collect()
            };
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
            command: *cmd,
            result: match result {
                AckResult::Accepted => MavResult::MAV_RESULT_ACCEPTED,
                AckResult::Denied => MavResult::MAV_RESULT_DENIED,
                AckResult::Unsupported => MavResult::MAV_RESULT_UNSUPPORTED,
                AckResult::Failed => MavResult::MAV_RESULT_FAILED,
            },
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
            let version = (v(env!("CARGO_PKG_VERSION_MAJOR")) << 24)
                | (v(env!("CARGO_PKG_VERSION_MINOR")) << 16)
                | (v(env!("CARGO_PKG_VERSION_PATCH")) << 8)
                | 0xff;
            one(MavMessage::AUTOPILOT_VERSION(mav::AUTOPILOT_VERSION_DATA {
                capabilities: C::MAV_PROTOCOL_CAPABILITY_MISSION_INT
                    | C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | C::MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                    | C::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                    | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                    | C::MAV_PROTOCOL_CAPABILITY_MAVLINK2,
                uid: 0x4155_5600_0000_0000 | u64::from(*system_id),
                flight_sw_version: version,
                ..Default::default()
            }))
        }
        Out::Mission { target, msg } => one(mission_wire::outbound(msg, *target)),
        Out::MissionCurrent(p) => one(mission_wire::mission_current(p)),
        Out::ItemReached { seq } => one(MavMessage::MISSION_ITEM_REACHED(
            mav::MISSION_ITEM_REACHED_DATA { seq: *seq },
        )),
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
