//! GUIDED's global targets and the commands that move the vehicle, in the loop with the
//! in-process plant: MAV_CMD_DO_REPOSITION (refused with its reason, or switching to
//! GUIDED and flying to its place about the origin), SET_POSITION_TARGET_GLOBAL_INT,
//! NAV_LOITER_UNLIM (POSHOLD), DO_CHANGE_SPEED in AUTO (the mission's speed, not
//! REF_VEL_XY).

use autopilot::daemon::commands::{AckResult, Command};
use autopilot::daemon::io::{GcsInput, Global, GlobalSetpoint, Out, Setpoint, SetpointUse};
use autopilot::daemon::modes::FlightMode;
use mavlink::dialects::common::MavCmd;
use mission::items::Item;

mod common;

use common::Rig;
use common::missions::{ORIGIN, upload};

/// The place `north`, `east` (m) of the origin, at `alt` (m, negative below the surface).
fn place(north: f64, east: f64, alt: f64) -> Global {
    let o = ORIGIN.unwrap();
    let (lat, lon) = o.to_global(north, east);
    Global { lat, lon, alt }
}

fn reposition(r: &mut Rig, change_mode: bool, frame: Option<u8>, at: Global) -> AckResult {
    let command = Command::Reposition {
        change_mode,
        unsupported_frame: frame,
        lat: at.lat,
        lon: at.lon,
        alt: at.alt,
    };
    r.command(command, MavCmd::MAV_CMD_DO_REPOSITION, 0)
}

fn near(r: &Rig, to: [f64; 3]) -> f64 {
    let p = r.ap.debug_reference().pos;
    (0..3).map(|i| (p[i] - to[i]).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn do_reposition_is_refused_with_its_reason_or_flies_to_the_place() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    let to = place(2.0, -3.0, -1.5);
    assert_eq!(reposition(&mut r, true, None, to), AckResult::Denied);
    assert!(
        r.texts().iter().any(|t| t.contains("disarmed")),
        "{:?}",
        r.texts()
    );
    r.arm();
    r.mode(FlightMode::PosHold);
    let refusals: [(bool, Option<u8>, Global, &str); 4] = [
        (false, None, to, "not in GUIDED"),
        (true, Some(10), to, "frame 10 is not read"),
        (
            true,
            None,
            Global {
                lat: 0.0,
                lon: 0.0,
                alt: -1.0,
            },
            "no place given",
        ),
        (true, None, place(2000.0, 0.0, -1.0), "beyond MIS_MAX_DIST"),
    ];
    for (change, frame, at, why) in refusals {
        r.later(2.0);
        assert_eq!(
            reposition(&mut r, change, frame, at),
            AckResult::Denied,
            "{why}"
        );
        assert!(
            r.texts().iter().any(|t| t.contains(why)),
            "{why}: {:?}",
            r.texts()
        );
        assert_eq!(r.ap.mode(), FlightMode::PosHold);
    }
    assert_eq!(reposition(&mut r, true, None, to), AckResult::Accepted);
    assert_eq!(r.ap.mode(), FlightMode::Guided);
    r.run(20.0);
    assert!(
        near(&r, [2.0, -3.0, 1.5]) < 1e-3,
        "{:?}",
        r.ap.debug_reference()
    );
    // Without an origin, a place means nothing.
    let mut cfg =
        autopilot::daemon::AutopilotConfig::load(&common::config_dir().join("autopilot.toml"))
            .unwrap();
    cfg.file.mission.origin = None;
    let s = plant_sim::Scenario::load(&common::config_dir().join("scenarios/dive.toml")).unwrap();
    let mut r = Rig::with(&cfg, &s);
    r.run(1.5);
    r.arm();
    assert_eq!(reposition(&mut r, true, None, to), AckResult::Denied);
    assert!(
        r.texts().iter().any(|t| t.contains("no origin")),
        "{:?}",
        r.texts()
    );
}

#[test]
fn a_global_position_target_is_flown_about_the_origin_and_held() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    r.arm();
    r.mode(FlightMode::Guided);
    let goal = place(-1.0, 2.0, -2.0);
    let target = GlobalSetpoint {
        unsupported_frame: None,
        lat: goal.lat,
        lon: goal.lon,
        alt: goal.alt,
        setpoint: Setpoint {
            local_ned: true,
            used: SetpointUse {
                pos: [true; 3],
                ..Default::default()
            },
            pos: [0.0; 3],
            vel: [0.0; 3],
            acc: [0.0; 3],
            yaw: 0.0,
            yaw_rate: 0.0,
        },
    };
    r.gcs(GcsInput::GlobalSetpoint(target));
    r.run(20.0);
    assert!(
        near(&r, [-1.0, 2.0, 2.0]) < 1e-3,
        "{:?}",
        r.ap.debug_reference()
    );
    assert!(!r.texts().iter().any(|t| t.contains("stale")));
    // In a mode that takes none, refused with the reason.
    r.mode(FlightMode::PosHold);
    r.later(2.0);
    r.outs.clear();
    r.gcs(GcsInput::GlobalSetpoint(target));
    assert!(
        r.texts().iter().any(|t| t.contains("POSHOLD takes none")),
        "{:?}",
        r.texts()
    );
}

#[test]
fn nav_loiter_unlim_holds_position() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    r.arm();
    let ack = r.command(Command::LoiterUnlim, MavCmd::MAV_CMD_NAV_LOITER_UNLIM, 0);
    assert_eq!(ack, AckResult::Accepted);
    assert_eq!(r.ap.mode(), FlightMode::PosHold);
}

#[test]
fn do_change_speed_in_auto_is_the_missions_speed() {
    let mut r = Rig::new("dive.toml");
    let wp = |x: f64| Item {
        frame: 1,
        command: 16,
        autocontinue: 1,
        params: [0.0, 0.3, 0.0, f32::NAN],
        x: (x * 1e4) as i32,
        z: 1.0,
        ..Default::default()
    };
    assert_eq!(
        upload(&mut r, &[wp(0.0), wp(20.0)]),
        mission::MissionResult::Accepted
    );
    r.run(1.5);
    r.arm();
    r.mode(FlightMode::Auto);
    r.run(20.0);
    let speed = |r: &Rig| r.ap.debug_reference().vel[0];
    assert!((speed(&r) - 0.5).abs() < 1e-3, "WP_SPEED: {}", speed(&r));
    let change = Command::ChangeSpeed {
        kind: 1,
        speed: 0.8,
    };
    assert_eq!(
        r.command(change, MavCmd::MAV_CMD_DO_CHANGE_SPEED, 0),
        AckResult::Accepted
    );
    r.run(8.0);
    // Flown within what the thrust holds: the STATUSTEXT says at what.
    let text = r
        .texts()
        .into_iter()
        .find(|t| t.starts_with("Mission horizontal speed 0.8 m/s"))
        .expect("said");
    let flown: f64 = text
        .split("flown at up to ")
        .nth(1)
        .and_then(|s| s.split(':').next())
        .map_or(0.8, |s| s.parse().unwrap());
    assert!(flown > 0.55 && flown <= 0.8, "{text}");
    assert!(
        (speed(&r) - flown).abs() < 5e-3,
        "the leg in progress: {} ({text})",
        speed(&r)
    );
    // REF_VEL_XY, GUIDED's speed, is not what changed.
    let req = GcsInput::ParamRequestRead {
        id: Some("REF_VEL_XY".into()),
        index: -1,
    };
    r.outs.clear();
    r.gcs(req);
    let value = r.outs.iter().find_map(|o| match o {
        Out::ParamValue { value, .. } => Some(*value),
        _ => None,
    });
    assert_eq!(value, Some(0.5));
}

#[test]
fn a_guided_item_is_guideds_target_in_guided_only() {
    use mission::items::MissionResult;
    use mission::protocol::Out as MOut;
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    r.arm();
    let at = place(1.0, 1.0, -1.0);
    // QGroundControl's "Go to location": NAV_WAYPOINT, GLOBAL_RELATIVE_ALT, current 2.
    let item = Item {
        frame: 3,
        command: 16,
        current: 2,
        autocontinue: 1,
        x: (at.lat * 1e7).round() as i32,
        y: (at.lon * 1e7).round() as i32,
        z: -1.0,
        ..Default::default()
    };
    let ack = |r: &Rig| {
        r.outs.iter().find_map(|o| match o {
            Out::Mission {
                msg: MOut::Ack { result, .. },
                ..
            } => Some(*result),
            _ => None,
        })
    };
    r.outs.clear();
    r.gcs(GcsInput::GuidedItem(item));
    assert_eq!(ack(&r), Some(MissionResult::Error));
    assert!(
        r.texts().iter().any(|t| t.contains("not in GUIDED")),
        "{:?}",
        r.texts()
    );
    r.mode(FlightMode::Guided);
    r.outs.clear();
    r.gcs(GcsInput::GuidedItem(item));
    assert_eq!(ack(&r), Some(MissionResult::Accepted));
    r.run(15.0);
    assert!(
        near(&r, [1.0, 1.0, 1.0]) < 0.02,
        "{:?}",
        r.ap.debug_reference()
    );
    r.outs.clear();
    r.gcs(GcsInput::GuidedItem(Item {
        command: 17,
        ..item
    }));
    assert_eq!(ack(&r), Some(MissionResult::Error));
    assert!(
        r.texts().iter().any(|t| t.contains("not NAV_WAYPOINT")),
        "{:?}",
        r.texts()
    );
}
