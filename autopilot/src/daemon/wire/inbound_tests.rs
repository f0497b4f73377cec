//! Tests of `inbound`: the encoding checks of command parameters, message ids.

use super::*;

fn p(v: &[f32]) -> [f32; 7] {
    let mut p = [0.0; 7];
    p[..v.len()].copy_from_slice(v);
    p
}

fn malformed(c: &Command) -> Option<(&str, u8)> {
    match c {
        Command::Malformed { command, bad } => Some((command.as_str(), bad.param)),
        _ => None,
    }
}

#[test]
fn flags_and_whole_numbers_are_exact() {
    let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
    assert_eq!(
        malformed(&command(arm, &p(&[f32::NAN]))),
        Some(("ARM_DISARM", 1))
    );
    assert!(malformed(&command(arm, &p(&[0.5]))).is_some());
    assert_eq!(
        malformed(&command(arm, &p(&[1.0, f32::NAN]))),
        Some(("ARM_DISARM", 2))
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
    assert_eq!(
        malformed(&command(interval, &p(&[f32::NAN, 1e6]))),
        Some(("SET_MESSAGE_INTERVAL", 1))
    );
    assert!(malformed(&command(interval, &p(&[0.5, 1e6]))).is_some());
    let mode = MavCmd::MAV_CMD_DO_SET_MODE;
    assert_eq!(
        malformed(&command(mode, &p(&[1.0, f32::NAN]))),
        Some(("DO_SET_MODE", 2))
    );
    assert!(malformed(&command(mode, &p(&[1.0, 2.5]))).is_some());
    assert_eq!(
        command(mode, &p(&[1.0, 2.0])),
        Command::SetMode {
            custom_mode: Some(2)
        }
    );
    let start = MavCmd::MAV_CMD_MISSION_START;
    assert!(malformed(&command(start, &p(&[1.5]))).is_some());
    let current = MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT;
    assert!(malformed(&command(current, &p(&[1.0, f32::NAN]))).is_some());
    assert_eq!(
        command(current, &p(&[-1.0])),
        Command::SetMissionCurrent {
            seq: None,
            reset: false
        }
    );
    let yaw = MavCmd::MAV_CMD_CONDITION_YAW;
    assert!(malformed(&command(yaw, &p(&[400.0]))).is_some());
    assert!(malformed(&command(yaw, &p(&[-10.0]))).is_some());
    assert!(malformed(&command(yaw, &p(&[-10.0, 0.0, 2.0, 1.0]))).is_some());
    assert!(malformed(&command(yaw, &p(&[90.0, 0.0, 0.0, f32::NAN]))).is_some());
    let speed = MavCmd::MAV_CMD_DO_CHANGE_SPEED;
    assert!(malformed(&command(speed, &p(&[f32::NAN, 0.3]))).is_some());
    assert!(malformed(&command(speed, &p(&[1.0, f32::INFINITY]))).is_some());
}

#[test]
fn message_ids_become_the_daemons_messages() {
    use super::super::super::telemetry::Stream;
    use mavlink::MessageData;
    let request = MavCmd::MAV_CMD_REQUEST_MESSAGE;
    let id = |m: u32| p(&[m as f32]);
    assert_eq!(
        command(request, &id(mav::AUTOPILOT_VERSION_DATA::ID)),
        Command::RequestMessage {
            message: Some(Message::Version)
        }
    );
    assert_eq!(
        command(request, &id(mav::COMMAND_LONG_DATA::ID)),
        Command::RequestMessage { message: None }
    );
    let interval = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;
    let attitude = mav::ATTITUDE_DATA::ID;
    assert_eq!(
        command(interval, &p(&[attitude as f32, 5e3])),
        Command::SetMessageInterval {
            id: attitude,
            stream: Some(Stream::Attitude),
            interval_us: 5e3
        }
    );
    let origin = mav::GPS_GLOBAL_ORIGIN_DATA::ID;
    assert_eq!(
        command(interval, &p(&[origin as f32, 5e3])),
        Command::SetMessageInterval {
            id: origin,
            stream: None,
            interval_us: 5e3
        }
    );
}

#[test]
fn reposition_and_global_targets_keep_their_place_exactly() {
    let (x, y) = (432_950_271, 53_700_123);
    let int = MavMessage::COMMAND_INT(mav::COMMAND_INT_DATA {
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL,
        command: MavCmd::MAV_CMD_DO_REPOSITION,
        param1: -1.0,
        param2: 1.0,
        param4: f32::NAN,
        x,
        y,
        z: -1.5,
        ..Default::default()
    });
    let Some(GcsInput::Command(req)) = decode(&int, 1, 1) else {
        panic!("a command");
    };
    assert_eq!(
        req.command,
        Command::Reposition {
            change_mode: true,
            unsupported_frame: None,
            lat: f64::from(x) * 1e-7,
            lon: f64::from(y) * 1e-7,
            alt: -1.5
        }
    );
    // A terrain frame is named, for the refusal; COMMAND_LONG's is ArduPilot's
    // GLOBAL_RELATIVE_ALT, its place in f32 degrees; param2 NaN: no mode change.
    let terrain = match int {
        MavMessage::COMMAND_INT(mut c) => {
            c.frame = MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT;
            MavMessage::COMMAND_INT(c)
        }
        _ => unreachable!(),
    };
    let Some(GcsInput::Command(req)) = decode(&terrain, 1, 1) else {
        panic!("a command");
    };
    assert!(matches!(
        req.command,
        Command::Reposition {
            unsupported_frame: Some(10),
            ..
        }
    ));
    let long = command(
        MavCmd::MAV_CMD_DO_REPOSITION,
        &p(&[-1.0, f32::NAN, 0.0, f32::NAN, 43.295, 5.37, -2.0]),
    );
    assert_eq!(
        long,
        Command::Reposition {
            change_mode: false,
            unsupported_frame: None,
            lat: f64::from(43.295f32),
            lon: f64::from(5.37f32),
            alt: -2.0
        }
    );
    assert!(malformed(&command(MavCmd::MAV_CMD_DO_REPOSITION, &p(&[-1.0, 0.5]))).is_some());
    assert_eq!(
        command(MavCmd::MAV_CMD_NAV_LOITER_UNLIM, &p(&[])),
        Command::LoiterUnlim
    );
    let global =
        MavMessage::SET_POSITION_TARGET_GLOBAL_INT(mav::SET_POSITION_TARGET_GLOBAL_INT_DATA {
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            type_mask: PositionTargetTypemask::from_bits_truncate(0b0000_1101_1111_1000),
            lat_int: x,
            lon_int: y,
            alt: -2.5,
            ..Default::default()
        });
    let Some(GcsInput::GlobalSetpoint(g)) = decode(&global, 1, 1) else {
        panic!("a global setpoint");
    };
    assert_eq!(g.unsupported_frame, None);
    assert_eq!(g.lat, f64::from(x) * 1e-7);
    assert_eq!(g.alt, -2.5);
    assert_eq!(g.setpoint.used.pos, [true; 3]);
    assert_eq!(g.setpoint.used.vel, [false; 3]);
}
