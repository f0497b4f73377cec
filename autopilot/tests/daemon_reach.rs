//! Legs within the thrust the vehicle has (`daemon::limits::reach`): the shipped frame's
//! figures, and a mission going where the vehicle cannot move refused at upload with
//! its reason, the previous mission kept.

use autopilot::daemon::config::AutopilotConfig;
use autopilot::daemon::limits::{axis_limits, reach};
use control::alloc::Allocator;
use mission::items::{Item, MissionResult};
use plant_sim::scenario::Scenario;

mod common;

use common::missions::upload;
use common::{Rig, config_dir};

/// A NAV_WAYPOINT in MAV_FRAME_LOCAL_NED at north `x`, depth `z` (m).
fn wp(x: f64, z: f32) -> Item {
    Item {
        frame: 1,
        command: 16,
        autocontinue: 1,
        params: [0.0, 0.0, 0.0, f32::NAN],
        x: (x * 1e4) as i32,
        z,
        ..Default::default()
    }
}

#[test]
fn the_shipped_frame_climbs_slower_than_it_descends_and_than_ref_vel_z() {
    let cfg = AutopilotConfig::load(&config_dir().join("autopilot.toml")).unwrap();
    let wrench = axis_limits(&Allocator::new(&cfg.frame));
    let r = &cfg.file.reference;
    let got = reach(&cfg.vehicle, &wrench, r.max_accel_xy, r.max_accel_z);
    println!("wrench {wrench:?}: reach {got:?}");
    // Two T200s give 80.4 N up in reverse, less the 2.9 N of weight in water: a fifth
    // of it kept and 0.2 m/s^2 of acceleration leave 0.17 m/s; REF_VEL_Z is 0.3.
    assert!(got.up > 0.15 && got.up < 0.19, "{got:?}");
    assert!(got.down > got.up && got.down < r.max_speed_z, "{got:?}");
    assert!(
        got.xy > cfg.file.mission.speed,
        "{got:?}: WP_SPEED is within it"
    );
}

#[test]
fn a_climb_the_thrusters_cannot_give_is_refused_at_upload() {
    let mut cfg = AutopilotConfig::load(&config_dir().join("autopilot.toml")).unwrap();
    // The vertical thrusters (5 and 6, pushing down forward) give nothing in reverse.
    cfg.frame.max_reverse[4] = 0.0;
    cfg.frame.max_reverse[5] = 0.0;
    let s = Scenario::load(&config_dir().join("scenarios/dive.toml")).unwrap();
    let mut r = Rig::with(&cfg, &s);
    let down = [wp(0.0, 2.0), wp(3.0, 3.0)];
    assert_eq!(upload(&mut r, &down), MissionResult::Accepted);
    let up = [wp(0.0, 2.0), wp(3.0, 1.0)];
    assert_eq!(upload(&mut r, &up), MissionResult::Error);
    let texts = r.texts();
    assert!(
        texts.iter().any(|t| t
            .starts_with("Mission refused: item 2: it climbs, and the thrusters left cannot lift")
            && t.ends_with("previous mission kept")),
        "{texts:?}"
    );
    assert_eq!(
        r.ap.mission().items.len(),
        2,
        "the descending mission is kept"
    );
    assert_eq!(r.ap.mission().items[1].z, 3.0);
    // A return surfaces at its end: refused too.
    let rtl = Item {
        command: 20,
        ..Default::default()
    };
    assert_eq!(upload(&mut r, &[wp(0.0, 2.0), rtl]), MissionResult::Error);
}
