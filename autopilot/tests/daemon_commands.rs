//! Command and setpoint validation in the core: a refused input is denied (COMMAND_ACK
//! DENIED where the message has an ACK) with a STATUSTEXT reason, and changes nothing.
//! Commands go through `wire::inbound::decode` as a ground station's MAVLink would, so the
//! decoding of every parameter is under test too.
#![allow(deprecated)] // SET_GPS_GLOBAL_ORIGIN: what ground stations still send

use autopilot::daemon::AutopilotConfig;
use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::{GcsInput, Out, Setpoint, SetpointUse};
use autopilot::daemon::modes::FlightMode;
use mavlink::dialects::common::{self as mav, MavCmd, MavMessage};

mod common;

use common::commands::{decode, param, said, send, set_param};
use common::{Rig, config_dir};

/// Armed in `mode`, holding 2 m deep.
fn at_two_metres(mode: FlightMode) -> Rig {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    assert_eq!(r.arm(), AckResult::Accepted);
    assert_eq!(r.mode(mode), AckResult::Accepted);
    let used = SetpointUse {
        pos: [mode == FlightMode::Guided, mode == FlightMode::Guided, true],
        ..Default::default()
    };
    // Streamed: a GUIDED stream that stops holds where the reference is.
    for _ in 0..30 {
        r.setpoint([0.0, 0.0, 2.0], 0.0, used);
        r.run(0.5);
    }
    assert!((r.plant.state().eta[2] - 2.0).abs() < 0.1);
    r
}

fn z_only() -> SetpointUse {
    SetpointUse {
        pos: [false, false, true],
        ..Default::default()
    }
}

#[test]
fn arm_disarm_takes_exactly_0_or_1() {
    let mut r = at_two_metres(FlightMode::AltHold);
    let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
    for p in [[f32::NAN, 0.0], [0.5, 0.0], [-1.0, 0.0], [0.0, f32::NAN]] {
        assert_eq!(send(&mut r, arm, &p), AckResult::Denied, "{p:?}");
        assert!(r.ap.is_armed(), "{p:?} left the vehicle armed");
        assert!(said(&r, "ARM_DISARM denied: param"), "{:?}", r.texts());
    }
    assert_eq!(r.ap.mode(), FlightMode::AltHold);
    // Any finite param2 other than 21196 is "not forced".
    assert_eq!(send(&mut r, arm, &[0.0, 5.0]), AckResult::Accepted);
    assert!(!r.ap.is_armed());
    assert_eq!(send(&mut r, arm, &[1.0, 5.0]), AckResult::Accepted);
    assert!(r.ap.is_armed());
    assert_eq!(send(&mut r, arm, &[0.0, 21196.0]), AckResult::Accepted);
    assert!(!r.ap.is_armed());
    // Forced arming skips the checks only with exactly 21196.
    let mut r = Rig::new("dive.toml");
    assert_eq!(send(&mut r, arm, &[1.0, 21196.5]), AckResult::Denied);
    assert_eq!(send(&mut r, arm, &[1.0, 21196.0]), AckResult::Accepted);
    assert!(r.ap.is_armed());
}

#[test]
fn depth_setpoints_stay_within_depth_max_in_every_mode() {
    for mode in [FlightMode::AltHold, FlightMode::Guided] {
        let mut r = at_two_metres(mode);
        let before = r.ap.debug_reference();
        for z in [1e38, 500.0, 100.5, -0.5, f64::NAN] {
            r.outs.clear();
            r.setpoint([0.0, 0.0, z], 0.0, z_only());
            assert!(
                said(&r, "Setpoint refused"),
                "{mode:?} z {z}: {:?}",
                r.texts()
            );
            r.run(0.5);
        }
        assert!(
            (r.ap.debug_reference().pos[2] - before.pos[2]).abs() < 0.01,
            "{mode:?}: reference moved to {}",
            r.ap.debug_reference().pos[2]
        );
        assert!((r.plant.state().eta[2] - 2.0).abs() < 0.1, "{mode:?}");
        // DEPTH_MAX is a parameter, range-checked, and lowers the limit.
        assert_eq!(set_param(&mut r, "DEPTH_MAX", f32::NAN), 100.0);
        assert_eq!(set_param(&mut r, "DEPTH_MAX", 1e9), 100.0);
        assert_eq!(set_param(&mut r, "DEPTH_MAX", 3.0), 3.0);
        r.outs.clear();
        r.setpoint([0.0, 0.0, 3.5], 0.0, z_only());
        assert!(said(&r, "DEPTH_MAX"), "{:?}", r.texts());
        r.outs.clear();
        r.setpoint([0.0, 0.0, 2.5], 0.0, z_only());
        assert!(r.texts().is_empty(), "{:?}", r.texts());
    }
}

#[test]
fn a_refused_setpoint_changes_no_axis() {
    let mut r = at_two_metres(FlightMode::Guided);
    r.run(0.5);
    let before = r.ap.debug_reference();
    let all = SetpointUse {
        pos: [true; 3],
        vel: [true; 3],
        acc: [true; 3],
        yaw: true,
        yaw_rate: true,
    };
    let good = Setpoint {
        local_ned: true,
        used: all,
        pos: [1.0, 1.0, 3.0],
        vel: [0.0; 3],
        acc: [0.0; 3],
        yaw: 1.0,
        yaw_rate: 0.0,
    };
    let bad = [
        Setpoint {
            pos: [1e6, 1.0, 3.0],
            ..good
        },
        Setpoint {
            vel: [0.0, 0.0, 5.0],
            ..good
        },
        Setpoint {
            vel: [0.6, 0.0, 0.0],
            ..good
        },
        Setpoint {
            acc: [0.0, 50.0, 0.0],
            ..good
        },
        Setpoint { yaw: 100.0, ..good },
        Setpoint {
            yaw_rate: 5.0,
            ..good
        },
        // Going down at 0.25 m/s from 99.9 m passes DEPTH_MAX within SP_TIMEOUT.
        Setpoint {
            pos: [1.0, 1.0, 99.9],
            vel: [0.0, 0.0, 0.25],
            ..good
        },
    ];
    for sp in bad {
        r.outs.clear();
        r.later(0.25);
        r.gcs(GcsInput::Setpoint(sp));
        assert!(said(&r, "Setpoint refused"), "{sp:?}: {:?}", r.texts());
        let now = r.ap.debug_reference();
        assert_eq!(now.pos, before.pos, "{sp:?} moved the reference");
        assert_eq!(now.vel, before.vel);
    }
    // ALT_HOLD has no setpoint timeout: a climb rate would run without end.
    let mut r = at_two_metres(FlightMode::AltHold);
    r.outs.clear();
    r.later(0.25);
    r.gcs(GcsInput::Setpoint(Setpoint {
        local_ned: true,
        used: SetpointUse {
            vel: [false, false, true],
            ..Default::default()
        },
        pos: [0.0; 3],
        vel: [0.0, 0.0, -0.2],
        acc: [0.0; 3],
        yaw: 0.0,
        yaw_rate: 0.0,
    }));
    assert!(said(&r, "without end"), "{:?}", r.texts());
}

#[test]
fn speeds_stop_at_the_vehicles_top_speed() {
    let mut r = Rig::new("dive.toml");
    let speed = MavCmd::MAV_CMD_DO_CHANGE_SPEED;
    for (kind, v) in [
        (1.0, 100.0),
        (1.0, 5.0),
        (2.0, 1.0),
        (1.0, 0.0),
        (1.0, -2.0),
    ] {
        assert_eq!(send(&mut r, speed, &[kind, v]), AckResult::Denied, "{v}");
        assert!(said(&r, "DO_CHANGE_SPEED denied"), "{:?}", r.texts());
    }
    for p in [[f32::NAN, 0.3], [1.5, 0.3], [4.0, 0.3], [1.0, f32::NAN]] {
        assert_eq!(send(&mut r, speed, &p), AckResult::Denied, "{p:?}");
    }
    assert_eq!(param(&mut r, "REF_VEL_XY"), 0.5, "unchanged");
    assert_eq!(param(&mut r, "REF_VEL_Z"), 0.3, "unchanged");
    // vectored6 on the paper's hull: 0.917 m/s in surge, 0.301 m/s in heave (down).
    assert_eq!(send(&mut r, speed, &[1.0, 0.8]), AckResult::Accepted);
    assert!((param(&mut r, "REF_VEL_XY") - 0.8).abs() < 1e-6);
    assert_eq!(send(&mut r, speed, &[1.0, -1.0]), AckResult::Accepted);
    assert!((param(&mut r, "REF_VEL_XY") - 0.8).abs() < 1e-6);
    for (id, v) in [
        ("REF_VEL_XY", 0.95),
        ("REF_VEL_Z", 0.4),
        ("WP_SPEED", 2.0),
        ("REF_YAW_RATE", 3.0),
    ] {
        let was = param(&mut r, id);
        assert_eq!(set_param(&mut r, id, v), was, "{id} {v}");
        assert!(said(&r, "out of range"), "{:?}", r.texts());
    }
    assert_eq!(set_param(&mut r, "REF_VEL_Z", 0.25), 0.25);
}

#[test]
fn configured_speeds_and_limits_are_checked_against_the_vehicle() {
    let text = std::fs::read_to_string(config_dir().join("autopilot.toml")).unwrap();
    let dir = std::env::temp_dir().join(format!("commands-cfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = text.replace(
        "\"vehicle.toml\"",
        &format!("\"{}\"", config_dir().join("vehicle.toml").display()),
    );
    let text = ["frames/vectored6.toml", "controllers.toml", "fdi.toml"]
        .iter()
        .fold(text, |t, f| {
            t.replace(
                &format!("\"{f}\""),
                &format!("\"{}\"", config_dir().join(f).display()),
            )
        });
    for (old, new, field) in [
        (
            "max_speed_xy = 0.5",
            "max_speed_xy = 0.95",
            "reference.max_speed_xy",
        ),
        ("speed = 0.5 ", "speed = 0.95 ", "mission.speed"),
        (
            "max_depth = 100.0           # m: deeper",
            "max_depth = -1.0 # m: deeper",
            "limits.max_depth",
        ),
        ("min_depth = 0.0", "min_depth = 1.0", "limits.min_depth"),
        ("heartbeat = 1.0", "heartbeat = 0.0", "telemetry.heartbeat"),
        ("attitude = 10.0", "attitude = 500.0", "telemetry.attitude"),
    ] {
        assert!(text.contains(old), "{old}");
        let path = dir.join("autopilot.toml");
        std::fs::write(&path, text.replace(old, new)).unwrap();
        let e = AutopilotConfig::load(&path).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
}

#[test]
fn message_intervals_are_bounded() {
    let mut r = Rig::new("dive.toml");
    let interval = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;
    for p in [
        [0.0, 100.0],
        [0.0, -1.0],
        [0.0, 2e6],
        [0.0, 19_999.0],
        [f32::NAN, 1e6],
        [0.5, 1e6],
        [32.0, 1_000.0],
        [251.0, 50_000.0],
        [32.0, f32::INFINITY],
    ] {
        assert_eq!(send(&mut r, interval, &p), AckResult::Denied, "{p:?}");
        assert!(said(&r, "denied"), "{:?}", r.texts());
    }
    // Heartbeats still go out at 1 Hz (wall clock).
    r.outs.clear();
    r.run(5.0);
    let beats = r
        .outs
        .iter()
        .filter(|o| matches!(o, Out::Heartbeat { .. }))
        .count();
    assert!((4..=6).contains(&beats), "{beats} heartbeats in 5 s");
    assert_eq!(
        send(&mut r, interval, &[0.0, 200_000.0]),
        AckResult::Accepted
    );
    assert_eq!(
        send(&mut r, interval, &[32.0, 5_000.0]),
        AckResult::Accepted
    );
    assert_eq!(send(&mut r, interval, &[32.0, -1.0]), AckResult::Accepted);
}

#[test]
fn other_commands_and_messages_check_every_field() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    assert_eq!(r.arm(), AckResult::Accepted);
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
    let mode = MavCmd::MAV_CMD_DO_SET_MODE;
    for p in [[1.0, f32::NAN], [1.0, 2.5], [f32::NAN, 2.0], [300.0, 2.0]] {
        assert_eq!(send(&mut r, mode, &p), AckResult::Denied, "{p:?}");
        assert_eq!(r.ap.mode(), FlightMode::PosHold, "{p:?}");
    }
    let yaw = MavCmd::MAV_CMD_CONDITION_YAW;
    let before = r.ap.debug_reference();
    for p in [
        [400.0, 0.0, 0.0, 0.0],
        [-30.0, 0.0, 0.0, 0.0],
        [f32::NAN, 0.0, 0.0, 0.0],
        [30.0, 0.0, 0.5, 1.0],
        [30.0, 0.0, 0.0, f32::NAN],
    ] {
        assert_eq!(send(&mut r, yaw, &p), AckResult::Denied, "{p:?}");
    }
    assert_eq!(r.ap.debug_reference().pos, before.pos);
    assert_eq!(
        send(&mut r, yaw, &[30.0, 0.0, -1.0, 1.0]),
        AckResult::Accepted
    );
    for (cmd, p) in [
        (MavCmd::MAV_CMD_MISSION_START, [1.5, 0.0]),
        (MavCmd::MAV_CMD_MISSION_START, [f32::NAN, 0.0]),
        (MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT, [0.5, 0.0]),
        (MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT, [-1.0, f32::NAN]),
    ] {
        assert_eq!(send(&mut r, cmd, &p), AckResult::Denied, "{cmd:?} {p:?}");
    }
    assert_eq!(r.ap.mode(), FlightMode::PosHold);
    // MANUAL_CONTROL outside its range: refused, nothing applied.
    r.outs.clear();
    r.later(0.25);
    r.gcs(decode(&MavMessage::MANUAL_CONTROL(
        mav::MANUAL_CONTROL_DATA {
            target: 1,
            x: 30_000,
            z: 500,
            ..Default::default()
        },
    )));
    assert!(said(&r, "MANUAL_CONTROL refused"), "{:?}", r.texts());
    // PARAM_SET: non-finite values refused.
    for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(set_param(&mut r, "SP_TIMEOUT", v), 1.0);
    }
    assert_eq!(set_param(&mut r, "FS_GCS_ACTION", 1.5), 1.0, "INT32 whole");
    // SET_GPS_GLOBAL_ORIGIN outside latitude and longitude.
    r.outs.clear();
    r.later(0.25);
    r.gcs(decode(&MavMessage::SET_GPS_GLOBAL_ORIGIN(
        mav::SET_GPS_GLOBAL_ORIGIN_DATA {
            latitude: 1_000_000_000,
            longitude: 0,
            target_system: 1,
            ..Default::default()
        },
    )));
    assert!(said(&r, "Origin refused"), "{:?}", r.texts());
}

#[test]
fn missions_obey_depth_max() {
    let mut r = Rig::new("dive.toml");
    let item = |z: f32| mission::items::Item {
        frame: 1,
        command: 16,
        current: 0,
        autocontinue: 1,
        params: [0.0; 4],
        x: 0,
        y: 0,
        z,
    };
    assert!(r.ap.load_mission(vec![item(20.0)], None).is_ok());
    // A limit the stored mission would break is refused (it would be dropped at the
    // next start); with a shallower mission it is taken, and binds the next upload.
    assert_eq!(set_param(&mut r, "DEPTH_MAX", 10.0), 100.0);
    assert!(said(&r, "item 1 of the stored mission"), "{:?}", r.texts());
    assert!(r.ap.load_mission(vec![item(9.0)], None).is_ok());
    assert_eq!(set_param(&mut r, "DEPTH_MAX", 10.0), 10.0);
    assert!(r.ap.load_mission(vec![item(20.0)], None).is_err());
    assert!(r.ap.load_mission(vec![item(9.0)], None).is_ok());
}

#[test]
fn top_speeds_of_the_shipped_vehicle() {
    let cfg = AutopilotConfig::load(&config_dir().join("autopilot.toml")).unwrap();
    let s = autopilot::daemon::params::Settings::from_config(&cfg);
    let l = s.limits;
    eprintln!("{l:?}");
    assert_eq!(
        (l.top_speed_xy, l.top_speed_z),
        (0.917, 0.301),
        "surge forward, heave down"
    );
    assert!(l.top_yaw_rate > 1.0 && l.top_yaw_rate < 1.2);
}
