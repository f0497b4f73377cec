//! A leg whose heading turns more than `turn_first` starts with a turn in place
//! (issue 11): the position is held at the leg's start, the heading is the new one,
//! for the turn's time plus `TURN_SETTLE`, then the leg is flown; a smaller turn is
//! flown while translating.

use mission::Mission;
use mission::executor::{Executor, PathLimits, TURN_SETTLE, turn_time};
use mission::items::Item;

mod limits;

const LIMITS: PathLimits = PathLimits {
    turn_first: 0.5,
    ..limits::PATH
};

/// A NAV_WAYPOINT in MAV_FRAME_LOCAL_NED at north `x`, east `y`, depth `z` (m).
fn wp(x: f64, y: f64, z: f32) -> Item {
    Item {
        frame: 1,
        command: 16,
        autocontinue: 1,
        params: [0.0, 0.0, 0.0, f32::NAN],
        x: (x * 1e4) as i32,
        y: (y * 1e4) as i32,
        z,
        ..Default::default()
    }
}

/// Flies `items` from the origin, heading north, with a vehicle on its reference;
/// the time (s) the reference stood still at `at` with heading `yaw` (to 1e-3 rad:
/// the items' positions are in units of 0.1 mm).
fn still_at(items: Vec<Item>, at: [f64; 3], yaw: f64) -> f64 {
    let mission = Mission {
        items,
        opaque_id: 1,
    };
    let mut e = Executor::new(&mission, None, LIMITS);
    e.set_heading(0.0);
    e.start(0.0, [0.0; 3]);
    let (mut pos, mut still) = ([0.0; 3], 0.0);
    for k in 1..=60_000 {
        let Some(target) = e.step(k as f64 * 0.01, &pos) else {
            break;
        };
        let near = (0..3).all(|i| (target.pos[i] - at[i]).abs() < 1e-6);
        let resting = target.vel.iter().all(|v| *v == 0.0);
        if near && resting && target.yaw.is_some_and(|y| (y - yaw).abs() < 1e-3) {
            still += 0.01;
        }
        pos = target.pos;
    }
    still
}

#[test]
fn a_sharp_turn_is_flown_in_place_first() {
    // North 4 m, then 160 degrees to the right into a leg that climbs.
    let h = 160f64.to_radians();
    let second = [4.0 + 5.0 * h.cos(), 5.0 * h.sin(), 1.0];
    let items = vec![wp(4.0, 0.0, 2.0), wp(second[0], second[1], 1.0)];
    let still = still_at(items, [4.0, 0.0, 2.0], h);
    let turn = turn_time(h, 0.5, 0.5) + TURN_SETTLE;
    assert!(
        (still - turn).abs() < 0.05,
        "held {still} s, the turn takes {turn} s"
    );
}

#[test]
fn a_gentle_turn_is_flown_on_the_move() {
    // 20 degrees (under turn_first, 0.5 rad = 28.6 deg): no stop at the waypoint.
    let h = 20f64.to_radians();
    let items = vec![
        wp(4.0, 0.0, 2.0),
        wp(4.0 + 5.0 * h.cos(), 5.0 * h.sin(), 2.0),
    ];
    assert!(still_at(items, [4.0, 0.0, 2.0], h) < 0.05);
}

#[test]
fn turn_time_is_a_trapezoid_or_a_triangle() {
    // 0.5 rad/s reached after 1 s (0.25 rad): pi takes pi / 0.5 + 1 s.
    assert!(
        (turn_time(std::f64::consts::PI, 0.5, 0.5) - (2.0 * std::f64::consts::PI + 1.0)).abs()
            < 1e-12
    );
    // 0.1 rad never reaches the rate: 2 sqrt(0.1 / 0.5).
    assert!((turn_time(0.1, 0.5, 0.5) - 2.0 * 0.2f64.sqrt()).abs() < 1e-12);
}

#[test]
fn a_speed_change_during_the_turn_is_the_leg_s() {
    // DO_CHANGE_SPEED (Executor::set_speed) while turning in place: the leg after the
    // turn flies at the new speed.
    let h = 160f64.to_radians();
    let items = vec![
        wp(4.0, 0.0, 2.0),
        wp(4.0 + 6.0 * h.cos(), 6.0 * h.sin(), 2.0),
    ];
    let mut e = Executor::new(
        &Mission {
            items,
            opaque_id: 1,
        },
        None,
        LIMITS,
    );
    e.set_heading(0.0);
    e.start(0.0, [0.0; 3]);
    let (mut pos, mut changed, mut top) = ([0.0; 3], false, 0.0f64);
    for k in 1..=60_000 {
        let Some(target) = e.step(k as f64 * 0.01, &pos) else {
            break;
        };
        let at_first = (target.pos[0] - 4.0).abs() < 1e-6 && target.pos[1].abs() < 1e-6;
        if at_first && !changed && target.yaw.is_some_and(|y| y > 2.0) {
            e.set_speed(0.25, false);
            changed = true;
        }
        if changed {
            top = top.max(target.vel[0].hypot(target.vel[1]));
        }
        pos = target.pos;
    }
    assert!(changed, "no turn in place");
    assert!(
        top > 0.2 && top < 0.26,
        "top speed {top} m/s after the change (0.5 before it)"
    );
}
