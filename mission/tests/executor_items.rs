//! The executor's newer items and commands with a vehicle that follows its reference
//! exactly: NAV_LOITER_TURNS (a leg to the circle, the turns, then on), NAV_LAND with a
//! position (there first, level, then up), and `Executor::set_speed` (the leg in
//! progress speeds up, continuously).

use mission::Mission;
use mission::executor::{Event, Executor, PathLimits, Target};
use mission::items::{Item, Limits, MissionResult, check_mission};

mod limits;

const LIMITS: PathLimits = limits::PATH;

/// An item in MAV_FRAME_LOCAL_NED at north `x`, east `y`, depth `z` (m).
fn at(command: u16, x: f64, y: f64, z: f32, params: [f32; 4]) -> Item {
    Item {
        frame: 1,
        command,
        autocontinue: 1,
        params,
        x: (x * 1e4) as i32,
        y: (y * 1e4) as i32,
        z,
        ..Default::default()
    }
}

/// Steps `e` every 10 ms from `t` for `seconds` with the vehicle on the reference;
/// calls `each` with every target and the events of that step.
fn run(
    e: &mut Executor,
    t: f64,
    start: [f64; 3],
    seconds: f64,
    mut each: impl FnMut(f64, &Target, &[Event]),
) -> [f64; 3] {
    let mut pos = start;
    for k in 1..=(seconds / 0.01) as usize {
        let now = t + k as f64 * 0.01;
        let Some(target) = e.step(now, &pos) else {
            break;
        };
        pos = target.pos;
        let events: Vec<Event> = std::iter::from_fn(|| e.poll_event()).collect();
        each(now, &target, &events);
    }
    pos
}

fn executor(items: Vec<Item>) -> Executor {
    Executor::new(
        &Mission {
            items,
            opaque_id: 1,
        },
        None,
        LIMITS,
    )
}

#[test]
fn loiter_turns_flies_its_circles_then_goes_on() {
    // One turn of 2 m radius, clockwise, about (5, 0) at 1 m depth, then back to 0, 0.
    let turns = at(18, 5.0, 0.0, 1.0, [1.0, 0.0, 2.0, 0.0]);
    let mut e = executor(vec![turns, at(16, 0.0, 0.0, 1.0, [0.0; 4])]);
    e.start(0.0, [0.0, 0.0, 1.0]);
    let (mut on_circle, mut reached, mut swept, mut last) = (0usize, vec![], 0.0, None::<f64>);
    let mut worst: f64 = 0.0;
    let mut yaws = vec![];
    run(&mut e, 0.0, [0.0, 0.0, 1.0], 200.0, |_, target, events| {
        let r = (target.pos[0] - 5.0).hypot(target.pos[1]);
        if reached.is_empty() && (r - 2.0).abs() < 1e-6 {
            on_circle += 1;
            let a = target.pos[1].atan2(target.pos[0] - 5.0);
            if let Some(l) = last {
                swept += (a - l + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
            }
            last = Some(a);
            yaws.extend(target.yaw);
        }
        if reached.is_empty() && on_circle > 0 {
            worst = worst.max((r - 2.0).abs());
        }
        for ev in events {
            if let Event::Reached(s) = ev {
                reached.push(*s);
            }
        }
        assert!((target.pos[2] - 1.0).abs() < 1e-9, "at its depth");
    });
    assert_eq!(reached, vec![0, 1]);
    assert!(on_circle > 1000, "{on_circle}");
    assert!(worst < 1e-6, "on the circle: {worst}");
    // Clockwise seen from above, north up: from the south point (3, 0), west then north.
    assert!((swept - std::f64::consts::TAU).abs() < 0.01, "{swept}");
    // Facing along the circle: the heading turns with it.
    let spread = yaws.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - yaws.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread > 3.0, "{spread}");
}

#[test]
fn land_with_a_position_goes_there_level_then_surfaces() {
    let land = at(21, 4.0, -3.0, 0.0, [0.0, 0.0, 0.0, f32::NAN]);
    let mut e = executor(vec![land]);
    e.start(0.0, [0.0, 0.0, 2.0]);
    let mut finished = false;
    let end = run(&mut e, 0.0, [0.0, 0.0, 2.0], 200.0, |_, target, events| {
        let off = (target.pos[0] - 4.0).hypot(target.pos[1] + 3.0);
        if off > 1e-3 {
            assert!((target.pos[2] - 2.0).abs() < 1e-9, "level: {target:?}");
        }
        finished |= events.iter().any(|e| matches!(e, Event::Finished));
    });
    assert!(finished);
    assert!((end[0] - 4.0).abs() < 1e-3 && (end[1] + 3.0).abs() < 1e-3 && end[2].abs() < 1e-3);
    // Without a position (0, 0): up where it is, as before.
    let mut e = executor(vec![at(21, 0.0, 0.0, 0.0, [0.0; 4])]);
    e.start(0.0, [1.0, 1.0, 2.0]);
    let end = run(&mut e, 0.0, [1.0, 1.0, 2.0], 100.0, |_, _, _| {});
    assert!((end[0] - 1.0).abs() < 1e-9 && (end[1] - 1.0).abs() < 1e-9 && end[2].abs() < 1e-3);
}

#[test]
fn set_speed_changes_the_leg_in_progress_continuously() {
    let mut e = executor(vec![at(16, 30.0, 0.0, 1.0, [0.0; 4])]);
    e.start(0.0, [0.0, 0.0, 1.0]);
    let pos = run(&mut e, 0.0, [0.0, 0.0, 1.0], 15.0, |_, _, _| {});
    let mut speeds = vec![];
    run(&mut e, 15.0, pos, 0.01, |_, t, _| speeds.push(t.vel[0]));
    assert!((speeds[0] - 0.5).abs() < 1e-3, "{speeds:?}");
    e.set_speed(0.8, false);
    assert_eq!(e.speed(), 0.8);
    let mut last = speeds[0];
    run(&mut e, 15.01, pos, 15.0, |_, t, _| {
        assert!((t.vel[0] - last).abs() <= 0.31 * 0.01, "continuous");
        last = t.vel[0];
        speeds.push(t.vel[0]);
    });
    let top = speeds.iter().cloned().fold(0.0, f64::max);
    assert!((top - 0.8).abs() < 0.01, "{top}");
}

#[test]
fn loiter_turns_and_land_are_checked_at_upload() {
    let limits = Limits {
        max_depth: 50.0,
        max_distance: 100.0,
        origin: None,
        reach: mission::items::Reach::UNLIMITED,
    };
    let check = |it: Item| check_mission(&[it], &limits).map_err(|(_, r)| r);
    assert_eq!(check(at(18, 5.0, 0.0, 1.0, [1.0, 0.0, 2.0, 0.0])), Ok(()));
    assert_eq!(
        check(at(18, 5.0, 0.0, 1.0, [0.0, 0.0, 2.0, 0.0])),
        Err(MissionResult::InvalidParam1),
        "no turns"
    );
    assert_eq!(
        check(at(18, 5.0, 0.0, 1.0, [1.0, 0.0, 0.0, 0.0])),
        Err(MissionResult::InvalidParam3),
        "no radius"
    );
    assert_eq!(
        check(at(18, 99.0, 0.0, 1.0, [1.0, 0.0, 2.0, 0.0])),
        Err(MissionResult::InvalidParam5X),
        "the circle leaves MIS_MAX_DIST"
    );
    assert_eq!(check(at(21, 4.0, -3.0, 0.0, [0.0; 4])), Ok(()));
    assert_eq!(
        check(at(21, 0.0, 200.0, 0.0, [0.0; 4])),
        Err(MissionResult::InvalidParam6Y)
    );
    let global_land = Item {
        frame: 6,
        ..at(21, 0.0, 0.0, 0.0, [0.0; 4])
    };
    assert_eq!(
        check(Item {
            x: 430_000_000,
            y: 50_000_000,
            ..global_land
        }),
        Err(MissionResult::UnsupportedFrame),
        "a place needs the origin"
    );
    assert_eq!(check(global_land), Ok(()), "0, 0: where it is");
}
