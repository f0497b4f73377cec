//! The guidance campaign's harness against a known figure and for determinism: the
//! shipped survey (`config/missions/survey6.waypoints`, 90-degree turns) flown through
//! the daemon's core in calm water stays within the bound the daemon's own mission test
//! asserts of it (`autopilot/tests/daemon_missions.rs`, 0.1 m; both measured 0.039 m at
//! f73ebf6, and agree to 0.1 mm on later code), and a random mission flown twice gives
//! the same figures to the bit.

use std::path::Path;

use research::missions::fly::{Condition, End, fly};
use research::missions::generate::{Frames, Generator, LegSpec, RandomMission};
use research::missions::geometry::{Legs, distance};
use research::missions::variants::{Base, Variant};

fn calm() -> Condition {
    Condition {
        name: "calm".into(),
        scenario: autopilot::daemon::embedded::scenario().unwrap(),
        target: 0.1,
    }
}

#[test]
fn the_survey_flies_as_the_daemon_flies_it() {
    let cfg = Base::embedded()
        .unwrap()
        .config(&Variant::baseline())
        .unwrap();
    let [lat, lon] = cfg.file.mission.origin.unwrap();
    let origin = mission::Origin { lat, lon };
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/missions/survey6.waypoints");
    let items = mission::files::load(&file).unwrap().items;
    let waypoints: Vec<_> = items
        .iter()
        .enumerate()
        .filter_map(|(i, it)| Some((i as u16, it.local_position(Some(origin))?)))
        .collect();
    let legs = Legs::new([0.0; 3], waypoints.clone());
    let m = RandomMission {
        id: 0,
        seed: 1,
        legs: (0..legs.len())
            .map(|k| {
                let (a, b) = legs.segment(k);
                LegSpec {
                    length: distance(&a, &b),
                    turn: legs.turn_into(k, 0.0).to_degrees(),
                    depth_change: b[2] - a[2],
                    speed: cfg.file.mission.speed,
                }
            })
            .collect(),
        items,
        waypoints,
    };
    let o = fly(&cfg, &calm(), &m);
    assert_eq!(o.end, End::Complete);
    assert!(
        o.max > 0.0 && o.max <= 0.1,
        "largest cross-track {} m",
        o.max
    );
    assert!(
        o.p95 <= o.max && o.legs.iter().all(|l| l.time > 5.0),
        "{o:?}"
    );
    println!(
        "survey6: largest {:.4} m, p95 {:.4} m, {:.1} s",
        o.max, o.p95, o.time
    );
}

#[test]
fn a_mission_flown_twice_gives_the_same_figures() {
    let cfg = Base::embedded()
        .unwrap()
        .config(&Variant::baseline())
        .unwrap();
    let g = Generator {
        start: [0.0; 3],
        heading: 0.0,
        speed: cfg.file.mission.speed,
        frames: Frames::Local,
    };
    // The shortest of the first few missions, to keep the test quick.
    let m = (0..10)
        .map(|i| g.mission(5, i))
        .min_by(|a, b| {
            let len = |m: &RandomMission| m.legs.iter().map(|l| l.length / l.speed).sum::<f64>();
            len(a).total_cmp(&len(b))
        })
        .unwrap();
    let (a, b) = (fly(&cfg, &calm(), &m), fly(&cfg, &calm(), &m));
    assert!(a.accepted() && a.time > 0.0, "{a:?}");
    assert_eq!(a, b);
}
