//! Missions in the daemon's core, in the loop with the in-process plant: upload and
//! download through the protocol's messages, AUTO along the shipped survey, resume,
//! replacement, set-current, persistence (the socket tests are in `tests/acceptance`).
//! Sequence numbers are ArduPilot's: 0 is the home, the items follow from 1.

use autopilot::daemon::commands::{AckResult, Command};
use autopilot::daemon::io::{GcsInput, Out};
use autopilot::daemon::modes::FlightMode;
use mavlink::dialects::common::MavCmd;
use mission::executor::State;
use mission::files;
use mission::home::{from_wire, to_wire};
use mission::items::{Item, MissionResult};

mod common;

use common::missions::{ORIGIN, download_wire, planned_home, survey, upload, upload_wire};
use common::{Rig, config_dir};

/// The mission's items of a download (sequence 1 on), stored form.
fn download(r: &mut Rig) -> Vec<Item> {
    let wire = download_wire(r);
    assert_eq!(wire[0].command, 16, "item 0 is the home: {:?}", wire[0]);
    wire[1..].iter().copied().map(from_wire).collect()
}

fn reached(outs: &[Out]) -> Vec<u16> {
    outs.iter()
        .filter_map(|o| match o {
            Out::ItemReached { seq } => Some(*seq),
            _ => None,
        })
        .collect()
}

/// Largest distance (m) of `p` from the polyline through `pts`.
fn cross_track(pts: &[[f64; 3]], p: &[f64; 3]) -> f64 {
    pts.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let d: Vec<f64> = (0..3).map(|i| b[i] - a[i]).collect();
            let len2: f64 = d.iter().map(|x| x * x).sum();
            let s = ((0..3).map(|i| (p[i] - a[i]) * d[i]).sum::<f64>() / len2).clamp(0.0, 1.0);
            (0..3)
                .map(|i| (p[i] - a[i] - s * d[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn the_survey_is_uploaded_downloaded_and_flown_in_order() {
    let mut r = Rig::new("dive.toml");
    let items = survey();
    assert_eq!(upload(&mut r, &items), MissionResult::Accepted);
    let wire = download_wire(&mut r);
    assert_eq!(wire.len(), 7, "home and the six waypoints");
    assert_eq!(wire[0], planned_home(), "home: the origin, on the surface");
    assert_eq!(
        wire[1..],
        items[..],
        "download returns the upload field by field"
    );
    let stored = r
        .written_missions
        .last()
        .expect("a new mission is persisted before its ACK");
    assert_eq!(stored.mission.items, items);
    r.run(1.5);
    assert_eq!(r.arm(), AckResult::Accepted);
    r.outs.clear();
    assert_eq!(r.mode(FlightMode::Auto), AckResult::Accepted);
    let mut path = vec![[0.0, 0.0, 0.0]];
    path.extend(items.iter().map(|it| it.local_position(ORIGIN).unwrap()));
    let mut worst: f64 = 0.0;
    let mut all = Vec::new();
    // About 160 s with the turns in place (WP_TURN_FIRST).
    for _ in 0..2400 {
        r.run(0.1);
        all.append(&mut r.outs);
        let eta = r.plant.state().eta;
        worst = worst.max(cross_track(&path, &[eta[0], eta[1], eta[2]]));
        if r.ap.mode() != FlightMode::Auto {
            break;
        }
    }
    assert_eq!(reached(&all), vec![1, 2, 3, 4, 5, 6]);
    let currents: Vec<u16> = all
        .iter()
        .filter_map(|o| match o {
            Out::MissionCurrent(p) => Some(p.seq),
            _ => None,
        })
        .collect();
    assert!(
        currents.first() == Some(&1) && currents.windows(2).all(|w| w[0] <= w[1]),
        "MISSION_CURRENT from item 1 on: {currents:?}"
    );
    assert_eq!(currents.last(), Some(&6));
    assert_eq!(r.ap.mode(), FlightMode::PosHold, "POSHOLD at the end");
    assert!(
        all.iter().any(
            |o| matches!(o, Out::StatusText { text, .. } if text.contains("Mission complete"))
        )
    );
    assert!(
        all.iter()
            .any(|o| matches!(o, Out::MissionCurrent(p) if p.state == Some(State::Complete)))
    );
    r.run(5.0);
    let eta = r.plant.state().eta;
    let end = path[6];
    assert!(
        ((eta[0] - end[0]).powi(2) + (eta[1] - end[1]).powi(2) + (eta[2] - end[2]).powi(2)).sqrt()
            < 0.05,
        "holds the last point: {eta:?}"
    );
    println!("largest cross-track error, calm water: {worst:.4} m");
    assert!(worst <= 0.1, "cross-track {worst} m");
}

#[test]
fn another_mode_interrupts_and_auto_resumes_the_current_item() {
    let mut r = Rig::new("dive.toml");
    assert_eq!(upload(&mut r, &survey()), MissionResult::Accepted);
    r.run(1.5);
    r.arm();
    r.mode(FlightMode::Auto);
    r.outs.clear();
    r.run(25.0);
    let first = reached(&r.outs);
    assert!(!first.is_empty() && first.len() < 6, "{first:?}");
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
    let held = r.plant.state().eta;
    r.outs.clear();
    r.run(5.0);
    assert!(reached(&r.outs).is_empty(), "no progress while interrupted");
    let eta = r.plant.state().eta;
    assert!((eta[0] - held[0]).abs() < 0.2 && (eta[1] - held[1]).abs() < 0.2);
    assert_eq!(r.mode(FlightMode::Auto), AckResult::Accepted);
    r.outs.clear();
    r.run(120.0);
    let rest = reached(&r.outs);
    assert_eq!(
        rest.first().copied(),
        Some(*first.last().unwrap() + 1),
        "{first:?} then {rest:?}"
    );
    assert_eq!(rest.last().copied(), Some(6));
}

#[test]
fn a_refused_upload_keeps_the_mission_and_a_new_one_during_auto_holds() {
    let mut r = Rig::new("dive.toml");
    let items = survey();
    assert_eq!(upload(&mut r, &items), MissionResult::Accepted);
    let mut deep = items.clone();
    deep[3].z = -150.0; // 150 m deep, below max_depth (100 m)
    assert_eq!(upload(&mut r, &deep), MissionResult::InvalidParam7);
    let mut takeoff = items.clone();
    takeoff[1].command = 22;
    assert_eq!(upload(&mut r, &takeoff), MissionResult::Unsupported);
    let mut body = items.clone();
    body[2].frame = 8;
    assert_eq!(upload(&mut r, &body), MissionResult::UnsupportedFrame);
    assert!(
        r.outs
            .iter()
            .any(|o| matches!(o, Out::StatusText { text, .. }
            if text.contains("refused at item 3: UnsupportedFrame"))),
        "the wire sequence of stored item 2"
    );
    let mut far = vec![Item {
        frame: 5,
        ..planned_home()
    }];
    far.extend(items.iter().copied().map(to_wire));
    far[0].x = 950_000_000; // 95 deg north: not a latitude
    assert_eq!(upload_wire(&mut r, &far), MissionResult::InvalidParam5X);
    assert!(
        r.outs
            .iter()
            .any(|o| matches!(o, Out::StatusText { text, .. }
            if text.contains("item 0 (home): InvalidParam5X"))),
        "{:?}",
        r.outs
    );
    assert_eq!(
        download(&mut r),
        items,
        "the refused uploads changed nothing"
    );
    r.run(1.5);
    r.arm();
    r.mode(FlightMode::Auto);
    r.run(3.0);
    assert_eq!(upload(&mut r, &items[..3]), MissionResult::Accepted);
    assert_eq!(r.ap.mode(), FlightMode::PosHold);
    assert_eq!(download(&mut r).len(), 3);
    // COUNT 1 (the home alone) clears; AUTO is then refused; COUNT 0 clears too.
    assert_eq!(upload(&mut r, &[]), MissionResult::Accepted);
    assert_eq!(r.mode(FlightMode::Auto), AckResult::Denied);
    assert_eq!(download_wire(&mut r).len(), 1, "the home is still there");
    assert_eq!(upload(&mut r, &items), MissionResult::Accepted);
    assert_eq!(upload_wire(&mut r, &[]), MissionResult::Accepted);
    assert_eq!(r.mode(FlightMode::Auto), AckResult::Denied);
}

#[test]
fn set_current_and_mission_start_choose_the_item() {
    let mut r = Rig::new("dive.toml");
    assert_eq!(upload(&mut r, &survey()), MissionResult::Accepted);
    r.outs.clear();
    r.gcs(GcsInput::MissionSetCurrent { seq: 4 });
    assert!(
        r.outs
            .iter()
            .any(|o| matches!(o, Out::MissionCurrent(p) if p.seq == 4 && p.total == 6))
    );
    r.outs.clear();
    r.gcs(GcsInput::MissionSetCurrent { seq: 7 });
    assert!(
        r.outs
            .iter()
            .any(|o| matches!(o, Out::StatusText { text, .. } if text.contains("does not exist")))
    );
    let set = |r: &mut Rig, seq: f32| {
        let cmd = MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT;
        r.command(
            autopilot::daemon::wire::inbound::command(cmd, &[seq, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            cmd,
            0,
        )
    };
    assert_eq!(set(&mut r, 7.0), AckResult::Denied);
    assert_eq!(set(&mut r, 1.5), AckResult::Denied);
    // 0, the home, restarts from the first item.
    r.outs.clear();
    assert_eq!(set(&mut r, 0.0), AckResult::Accepted);
    assert!(
        r.outs
            .iter()
            .any(|o| matches!(o, Out::MissionCurrent(p) if p.seq == 1)),
        "{:?}",
        r.outs
    );
    assert_eq!(set(&mut r, 6.0), AckResult::Accepted);
    r.run(1.5);
    r.arm();
    r.outs.clear();
    let start = r.command(
        Command::MissionStart { first: 0 },
        MavCmd::MAV_CMD_MISSION_START,
        0,
    );
    assert_eq!(start, AckResult::Accepted);
    assert_eq!(r.ap.mode(), FlightMode::Auto);
    r.run(80.0);
    assert_eq!(reached(&r.outs), vec![6], "started at the current item");
}

#[test]
fn the_features_mission_jumps_loiters_and_returns_to_surface() {
    let mut r = Rig::new("dive.toml");
    let items = files::load(&config_dir().join("missions/features.waypoints"))
        .unwrap()
        .items;
    assert_eq!(upload(&mut r, &items), MissionResult::Accepted);
    r.run(1.5);
    r.arm();
    r.mode(FlightMode::Auto);
    let mut all = Vec::new();
    for _ in 0..400 {
        r.run(1.0);
        all.append(&mut r.outs);
        if r.ap.mode() != FlightMode::Auto {
            break;
        }
    }
    // Items 1-6 twice (one jump, to item 1), then the delay and the return.
    let expect: Vec<u16> = [1, 2, 3, 4, 5, 6, 1, 2, 3, 4, 5, 6, 7, 8].to_vec();
    assert_eq!(reached(&all), expect);
    let eta = r.plant.state().eta;
    assert!(
        eta[0].abs() < 0.3 && eta[1].abs() < 0.3 && eta[2].abs() < 0.1,
        "surfaced at the start: {eta:?}"
    );
}

#[test]
fn a_persisted_mission_is_restored_with_its_id() {
    let mut r = Rig::new("dive.toml");
    assert_eq!(upload(&mut r, &survey()), MissionResult::Accepted);
    assert_eq!(r.written_missions.len(), 1, "once per change");
    let stored = r.written_missions[0].clone();
    assert!(r.ap.poll_persist_mission().is_none());
    let json = serde_json::to_string(&stored).unwrap();
    let mut fresh = Rig::new("dive.toml");
    fresh
        .ap
        .restore_mission(serde_json::from_str(&json).unwrap())
        .unwrap();
    assert_eq!(fresh.ap.mission(), &stored.mission);
    assert_eq!(download(&mut fresh), survey());
}
