//! Ground-station commands and parameters as MAVLink would bring them (shared by the
//! core-level command tests).

use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::{GcsInput, Out};
use autopilot::daemon::wire::inbound;
use mavlink::dialects::common::{self as mav, MavCmd, MavMessage};

use super::Rig;

/// The decoded form of a MAVLink message from the ground station.
pub fn decode(msg: &MavMessage) -> GcsInput {
    inbound::decode(msg, 1, 1).expect("addressed to us")
}

pub fn command_long(cmd: MavCmd, p: [f32; 7]) -> MavMessage {
    MavMessage::COMMAND_LONG(mav::COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command: cmd,
        target_system: 1,
        target_component: 1,
        confirmation: 0,
    })
}

pub fn params(v: &[f32]) -> [f32; 7] {
    let mut p = [0.0; 7];
    p[..v.len()].copy_from_slice(v);
    p
}

/// Sends a COMMAND_LONG a quarter of a second after the previous input (past the rate
/// limit of STATUSTEXTs); returns its ACK result.
pub fn send(r: &mut Rig, cmd: MavCmd, p: &[f32]) -> AckResult {
    r.later(0.25);
    send_now(r, cmd, p)
}

/// Sends a COMMAND_LONG at once; returns its ACK result.
pub fn send_now(r: &mut Rig, cmd: MavCmd, p: &[f32]) -> AckResult {
    r.outs.clear();
    r.gcs(decode(&command_long(cmd, params(p))));
    r.outs
        .iter()
        .find_map(|o| match o {
            Out::CommandAck { cmd: c, result, .. } if *c == cmd.into() => Some(*result),
            _ => None,
        })
        .expect("every command is acknowledged")
}

pub fn param(r: &mut Rig, id: &str) -> f64 {
    r.outs.clear();
    r.gcs(GcsInput::ParamRequestRead {
        id: Some(id.into()),
        index: -1,
    });
    r.outs
        .iter()
        .find_map(|o| match o {
            Out::ParamValue { id: i, value, .. } if i == id => Some(*value),
            _ => None,
        })
        .expect("known parameter")
}

pub fn set_param(r: &mut Rig, id: &str, value: f32) -> f64 {
    r.later(0.25);
    r.outs.clear();
    r.gcs(GcsInput::ParamSet {
        id: id.into(),
        value,
    });
    r.outs
        .iter()
        .rev()
        .find_map(|o| match o {
            Out::ParamValue { id: i, value, .. } if i == id => Some(*value),
            _ => None,
        })
        .expect("every PARAM_SET is answered")
}

pub fn said(r: &Rig, what: &str) -> bool {
    r.texts().iter().any(|t| t.contains(what))
}
