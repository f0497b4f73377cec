//! COMMAND_LONG and COMMAND_INT parameters decoded into [`Command`], each field checked
//! for its encoding: a flag is exactly 0 or 1, a number meant as an integer is whole and
//! in range, and NaN or infinity is never read as a value. A parameter that fails
//! decodes as [`Command::Malformed`], which is denied with the reason and changes
//! nothing. Range checks that depend on the vehicle's state (speeds, depths, items)
//! are `gcs.rs`'s.
#![allow(deprecated)] // MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: see bridge.rs

use std::fmt;

use mavlink::dialects::common::{MavCmd, MavModeFlag};

/// param2 of MAV_CMD_COMPONENT_ARM_DISARM that skips the checks (MAVLink spec).
pub const FORCE_MAGIC: f32 = 21196.0;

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

/// A ground-station command, decoded.
#[derive(Debug, Clone, Copy, PartialEq)]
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
        /// Message id.
        id: u32,
    },
    /// MAV_CMD_SET_MESSAGE_INTERVAL.
    SetMessageInterval {
        /// Message id.
        id: u32,
        /// Interval (us): -1 off, 0 default.
        interval_us: f64,
    },
    /// MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES.
    RequestCapabilities,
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
    /// MAV_CMD_NAV_LAND: surface.
    Land,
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
    /// A supported command with a parameter that does not decode: denied.
    Malformed(BadParam),
    /// Anything else.
    Unsupported,
}

/// A command with what its acknowledgement needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandRequest {
    /// Echoed in COMMAND_ACK.
    pub cmd: MavCmd,
    /// Decoded.
    pub command: Command,
    /// Raw parameters, for idempotency checks.
    pub params: [f32; 7],
    /// COMMAND_LONG confirmation (0 for COMMAND_INT).
    pub confirmation: u8,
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

/// Decodes the parameters of `cmd` (COMMAND_INT's x, y, z are params 5 to 7).
pub fn command(cmd: MavCmd, p: &[f32; 7]) -> Command {
    decode(cmd, p).unwrap_or_else(Command::Malformed)
}

fn decode(cmd: MavCmd, p: &[f32; 7]) -> Result<Command, BadParam> {
    const ID: &str = "a message id (whole, 0..16777215)";
    Ok(match cmd {
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
            let arm = flag(p, 0)?;
            if !p[1].is_finite() {
                return Err(bad(1, p, "a number (21196 = force)"));
            }
            Command::ArmDisarm {
                arm,
                force: p[1] == FORCE_MAGIC,
            }
        }
        MavCmd::MAV_CMD_DO_SET_MODE => {
            let base = whole(p, 0, 0.0, 255.0, "a base mode (whole, 0..255)")? as u32;
            let custom = (base & MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as u32) != 0;
            Command::SetMode {
                custom_mode: if custom {
                    Some(whole(p, 1, 0.0, f64::from(u32::MAX), "a custom mode (whole)")? as u32)
                } else {
                    None
                },
            }
        }
        MavCmd::MAV_CMD_REQUEST_MESSAGE => Command::RequestMessage {
            id: whole(p, 0, 0.0, 16_777_215.0, ID)? as u32,
        },
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => Command::SetMessageInterval {
            id: whole(p, 0, 0.0, 16_777_215.0, ID)? as u32,
            interval_us: finite(p, 1, "an interval (us; -1 off, 0 default)")?,
        },
        MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => Command::RequestCapabilities,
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
mod tests {
    use super::*;

    fn p(v: &[f32]) -> [f32; 7] {
        let mut p = [0.0; 7];
        p[..v.len()].copy_from_slice(v);
        p
    }

    #[test]
    fn flags_and_whole_numbers_are_exact() {
        let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
        assert!(matches!(command(arm, &p(&[f32::NAN])), Command::Malformed(b) if b.param == 1));
        assert!(matches!(command(arm, &p(&[0.5])), Command::Malformed(_)));
        assert!(
            matches!(command(arm, &p(&[1.0, f32::NAN])), Command::Malformed(b) if b.param == 2)
        );
        assert_eq!(
            command(arm, &p(&[1.0, 21196.0])),
            Command::ArmDisarm {
                arm: true,
                force: true
            }
        );
        assert_eq!(
            command(arm, &p(&[0.0, 21196.3])),
            Command::ArmDisarm {
                arm: false,
                force: false
            }
        );
        let interval = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;
        assert!(matches!(
            command(interval, &p(&[f32::NAN, 1e6])),
            Command::Malformed(_)
        ));
        assert!(matches!(
            command(interval, &p(&[0.5, 1e6])),
            Command::Malformed(_)
        ));
        let mode = MavCmd::MAV_CMD_DO_SET_MODE;
        assert!(matches!(
            command(mode, &p(&[1.0, f32::NAN])),
            Command::Malformed(_)
        ));
        assert!(matches!(
            command(mode, &p(&[1.0, 2.5])),
            Command::Malformed(_)
        ));
        assert_eq!(
            command(mode, &p(&[1.0, 2.0])),
            Command::SetMode {
                custom_mode: Some(2)
            }
        );
        let start = MavCmd::MAV_CMD_MISSION_START;
        assert!(matches!(command(start, &p(&[1.5])), Command::Malformed(_)));
        let current = MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT;
        assert!(matches!(
            command(current, &p(&[1.0, f32::NAN])),
            Command::Malformed(_)
        ));
        assert_eq!(
            command(current, &p(&[-1.0])),
            Command::SetMissionCurrent {
                seq: None,
                reset: false
            }
        );
        let yaw = MavCmd::MAV_CMD_CONDITION_YAW;
        assert!(matches!(command(yaw, &p(&[400.0])), Command::Malformed(_)));
        assert!(matches!(command(yaw, &p(&[-10.0])), Command::Malformed(_)));
        assert!(matches!(
            command(yaw, &p(&[-10.0, 0.0, 2.0, 1.0])),
            Command::Malformed(_)
        ));
        assert!(matches!(
            command(yaw, &p(&[90.0, 0.0, 0.0, f32::NAN])),
            Command::Malformed(_)
        ));
        let speed = MavCmd::MAV_CMD_DO_CHANGE_SPEED;
        assert!(matches!(
            command(speed, &p(&[f32::NAN, 0.3])),
            Command::Malformed(_)
        ));
        assert!(matches!(
            command(speed, &p(&[1.0, f32::INFINITY])),
            Command::Malformed(_)
        ));
    }
}
