//! RTL in the daemon's core, in the loop with the in-process plant: refused without a
//! home (by each way in), flown level to home at depth then up to the surface, the
//! stored mission and its current item untouched and resumed after, waiting while
//! disarmed, and stopped by another mode (the socket test is
//! `tests/acceptance/test_rtl.py`).

use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::{GcsInput, Global, Out};
use autopilot::daemon::modes::FlightMode;
use mavlink::dialects::common::MavCmd;
use mission::Origin;
use mission::files;

mod common;

use common::commands::{said, send};
use common::{Rig, config_dir};

/// MAV_STANDARD_MODE_SAFE_RECOVERY (RETURN_HOME in earlier MAVLink).
const SAFE_RECOVERY: f32 = 5.0;

/// The configured origin.
const ORIGIN: Origin = Origin {
    lat: 43.2950,
    lon: 5.3700,
};

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

fn reached(outs: &[Out]) -> Vec<u16> {
    outs.iter()
        .filter_map(|o| match o {
            Out::ItemReached { seq } => Some(*seq),
            _ => None,
        })
        .collect()
}

fn currents(outs: &[Out]) -> Vec<u16> {
    outs.iter()
        .filter_map(|o| match o {
            Out::MissionCurrent(p) => Some(p.seq),
            _ => None,
        })
        .collect()
}

/// The arrival texts among `outs`.
fn arrivals(outs: &[Out]) -> usize {
    outs.iter()
        .filter(|o| matches!(o, Out::StatusText { text, .. } if text == "RTL: home reached, on the surface"))
        .count()
}

#[test]
fn rtl_is_refused_without_a_home_by_every_way_in() {
    let mut r = Rig::new("dive.toml");
    // Before any measurement: the missing home is the reason given.
    assert_eq!(r.mode(FlightMode::Rtl), AckResult::Denied);
    assert!(
        said(&r, "Mode change denied: no home to return to"),
        "{:?}",
        r.texts()
    );
    r.run(1.0);
    let ways = [
        (
            MavCmd::MAV_CMD_DO_SET_MODE,
            vec![1.0, 6.0],
            "Mode change denied",
        ),
        (
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
            vec![],
            "Return to launch denied",
        ),
        (
            MavCmd::MAV_CMD_DO_SET_STANDARD_MODE,
            vec![SAFE_RECOVERY],
            "Mode change denied",
        ),
    ];
    for (cmd, p, what) in ways {
        assert_eq!(send(&mut r, cmd, &p), AckResult::Denied, "{cmd:?}");
        assert!(
            said(
                &r,
                &format!("{what}: no home to return to: it is set at arming")
            ),
            "{cmd:?}: {:?}",
            r.texts()
        );
        assert_eq!(r.ap.mode(), FlightMode::Manual, "nothing changed");
    }
}

#[test]
fn rtl_flies_level_to_home_then_surfaces_and_leaves_the_mission_alone() {
    let mut r = Rig::new("dive.toml");
    let survey = files::load(&config_dir().join("missions/survey6.waypoints")).unwrap();
    r.ap.load_mission(survey.items, None).unwrap();
    r.run(1.5);
    assert_eq!(r.arm(), AckResult::Accepted); // home here, on the surface
    assert_eq!(r.mode(FlightMode::Auto), AckResult::Accepted);
    r.outs.clear();
    r.run(30.0);
    let before = reached(&r.outs);
    assert!(!before.is_empty() && before.len() < 6, "{before:?}");
    let current = *currents(&r.outs).last().unwrap();
    let eta = r.plant.state().eta;
    let (start, depth) = ([eta[0], eta[1]], eta[2]);
    assert!(
        start[0].hypot(start[1]) > 3.0 && depth > 1.5,
        "away and deep: {eta:?}"
    );

    // MAVSDK's and ArduPilot's way in: MAV_CMD_NAV_RETURN_TO_LAUNCH.
    assert_eq!(
        send(&mut r, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, &[]),
        AckResult::Accepted
    );
    assert_eq!(r.ap.mode(), FlightMode::Rtl);
    let bearing = (-start[1]).atan2(-start[0]);
    let mut all = Vec::new();
    let mut worst_level: f64 = 0.0;
    let mut turned = false;
    for _ in 0..1500 {
        r.run(0.1);
        all.append(&mut r.outs);
        let eta = r.plant.state().eta;
        let away = eta[0].hypot(eta[1]);
        if away > 0.5 {
            worst_level = worst_level.max((eta[2] - depth).abs());
        }
        turned |= wrap(eta[3] - bearing).abs() < 3f64.to_radians();
        if arrivals(&all) > 0 {
            break;
        }
    }
    let eta = r.plant.state().eta;
    println!("RTL: largest depth change on the way {worst_level:.5} m, end {eta:?}");
    assert!(worst_level < 0.15, "level at depth: {worst_level} m");
    assert!(turned, "heading toward home on the way");
    assert!(eta[0].hypot(eta[1]) < 0.3 && eta[2].abs() < 0.3, "{eta:?}");
    // The mission's current item stays; nothing of it is reached or advanced.
    assert!(reached(&all).is_empty(), "{:?}", reached(&all));
    assert!(
        currents(&all).iter().all(|s| *s == current),
        "{:?}",
        currents(&all)
    );
    // It holds there in RTL, saying so once.
    r.outs.clear();
    r.run(5.0);
    all.append(&mut r.outs);
    assert_eq!(arrivals(&all), 1);
    assert_eq!(r.ap.mode(), FlightMode::Rtl);
    let eta = r.plant.state().eta;
    assert!(eta[0].hypot(eta[1]) < 0.3 && eta[2].abs() < 0.3, "{eta:?}");

    // AUTO resumes the mission where it was paused.
    assert_eq!(r.mode(FlightMode::Auto), AckResult::Accepted);
    r.outs.clear();
    for _ in 0..60 {
        r.run(1.0);
        if !reached(&r.outs).is_empty() {
            break;
        }
    }
    assert_eq!(
        reached(&r.outs).first().copied(),
        Some(before.last().unwrap() + 1),
        "the next item after {before:?}"
    );
}

#[test]
fn rtl_waits_while_disarmed_and_another_mode_stops_it() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    // Home 4 m north, 1 m deep, set while disarmed.
    let (lat, lon) = ORIGIN.to_global(4.0, 0.0);
    r.gcs(GcsInput::SetHome(Global {
        lat,
        lon,
        alt: -1.0,
    }));
    // The Standard Modes way in.
    assert_eq!(
        send(
            &mut r,
            MavCmd::MAV_CMD_DO_SET_STANDARD_MODE,
            &[SAFE_RECOVERY]
        ),
        AckResult::Accepted
    );
    assert_eq!(r.ap.mode(), FlightMode::Rtl);
    let still = r.plant.state().eta;
    r.run(3.0);
    let eta = r.plant.state().eta;
    assert!((eta[0] - still[0]).abs() < 0.02, "no return while disarmed");
    assert_eq!(r.arm(), AckResult::Accepted);
    r.run(6.0);
    let eta = r.plant.state().eta;
    assert!(eta[0] > 0.8 && eta[0] < 3.0, "on the way: {eta:?}");
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
    r.run(15.0);
    let eta = r.plant.state().eta;
    assert!(eta[0] < 3.3, "the return stopped with RTL: {eta:?}");
    // RTL again: a new return from here, to the same home, ending on the surface.
    assert_eq!(r.mode(FlightMode::Rtl), AckResult::Accepted);
    r.outs.clear();
    r.run(30.0);
    let eta = r.plant.state().eta;
    assert!((eta[0] - 4.0).abs() < 0.3 && eta[1].abs() < 0.3, "{eta:?}");
    assert!(
        eta[2].abs() < 0.3,
        "on the surface, not at home's depth: {eta:?}"
    );
    assert!(
        said(&r, "RTL: home reached, on the surface"),
        "{:?}",
        r.texts()
    );
}
