//! The one place where MAVLink messages become the daemon's own types and back: this
//! file decodes what comes in, [`super::outbound`] encodes what goes out.
//!
//! SET_MODE and MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES are deprecated in the MAVLink
//! spec but still what pymavlink, MAVProxy and QGroundControl send, so they are served.
#![allow(deprecated)]

use mavlink::dialects::common::{
    self as mav, HilActuatorControlsFlags, MavFrame, MavMessage, MavModeFlag, MavType,
    PositionTargetTypemask,
};
use mission::Origin;

/// A measurement from the plant (ODOMETRY), checked.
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

/// Which setpoint fields are used (the inverse of the type_mask's ignore bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SetpointUse {
    /// x, y, z position.
    pub pos: [bool; 3],
    /// x, y, z velocity.
    pub vel: [bool; 3],
    /// x, y, z acceleration.
    pub acc: [bool; 3],
    /// Yaw angle.
    pub yaw: bool,
    /// Yaw rate.
    pub yaw_rate: bool,
}

/// SET_POSITION_TARGET_LOCAL_NED, decoded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// The frame is MAV_FRAME_LOCAL_NED (the only one supported).
    pub local_ned: bool,
    /// Fields in use.
    pub used: SetpointUse,
    /// Position (m).
    pub pos: [f64; 3],
    /// Velocity (m/s).
    pub vel: [f64; 3],
    /// Acceleration (m/s^2).
    pub acc: [f64; 3],
    /// Yaw (rad).
    pub yaw: f64,
    /// Yaw rate (rad/s).
    pub yaw_rate: f64,
}

impl Setpoint {
    /// True when a field the mask enables is NaN or infinite.
    pub fn has_non_finite(&self) -> bool {
        let u = &self.used;
        (0..3).any(|i| {
            (u.pos[i] && !self.pos[i].is_finite())
                || (u.vel[i] && !self.vel[i].is_finite())
                || (u.acc[i] && !self.acc[i].is_finite())
        }) || (u.yaw && !self.yaw.is_finite())
            || (u.yaw_rate && !self.yaw_rate.is_finite())
    }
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

/// A message from a ground station, decoded; `None` from [`inbound`] when it is not for us.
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
    },
    /// SET_POSITION_TARGET_LOCAL_NED.
    Setpoint(Setpoint),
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
    /// MISSION_SET_CURRENT.
    MissionSetCurrent {
        /// Item.
        seq: u16,
    },
    /// SET_GPS_GLOBAL_ORIGIN: the origin of global-frame mission items.
    SetOrigin(Origin),
    /// A message with a field out of its range: refused with the reason, nothing changes.
    Malformed {
        /// Message name.
        message: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Any other message.
    Other(&'static str),
}

fn for_us(target_system: u8, target_component: u8, sys: u8, comp: u8) -> bool {
    (target_system == 0 || target_system == sys)
        && (target_component == 0 || target_component == comp)
}

fn param_id(c: &mavlink::types::CharArray<16>) -> String {
    c.to_str().unwrap_or("").to_string()
}

fn axis(v: i16) -> Option<f64> {
    (v != i16::MAX).then(|| f64::from(v) / 1000.0)
}

/// Decodes a ground-station message addressed to system `sys`, component `comp` (or
/// broadcast).
pub fn inbound(msg: &MavMessage, sys: u8, comp: u8) -> Option<GcsInput> {
    use mavlink::Message;
    if let Some(input) = super::mission_wire::inbound(msg) {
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
            let params = [
                c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
            ];
            GcsInput::Command(CommandRequest {
                cmd: c.command,
                command: command(c.command, &params),
                params,
                confirmation: c.confirmation,
            })
        }
        MavMessage::COMMAND_INT(c) if for_us(c.target_system, c.target_component, sys, comp) => {
            let params = [
                c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
            ];
            GcsInput::Command(CommandRequest {
                cmd: c.command,
                command: command(c.command, &params),
                params,
                confirmation: 0,
            })
        }
        MavMessage::SET_MODE(m) if m.target_system == sys || m.target_system == 0 => {
            GcsInput::SetMode {
                custom_mode: m.custom_mode,
                custom: m
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
            }
        }
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(s)
            if for_us(s.target_system, s.target_component, sys, comp) =>
        {
            let m = s.type_mask;
            let used = |f: PositionTargetTypemask| !m.contains(f);
            use PositionTargetTypemask as T;
            GcsInput::Setpoint(Setpoint {
                local_ned: s.coordinate_frame == MavFrame::MAV_FRAME_LOCAL_NED,
                used: SetpointUse {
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
                },
                pos: [s.x, s.y, s.z].map(f64::from),
                vel: [s.vx, s.vy, s.vz].map(f64::from),
                acc: [s.afx, s.afy, s.afz].map(f64::from),
                yaw: f64::from(s.yaw),
                yaw_rate: f64::from(s.yaw_rate),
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

pub use super::commands::{BadParam, Command, CommandRequest, command};
pub use super::outbound::{AckResult, Out, Severity, SystemState, outbound};
