//! `Executor::return_home`, the daemon's RTL, with a vehicle that follows its
//! reference exactly: a level leg to home's north and east, then straight up, then a
//! hold, with one `Finished` and no item reached.

use mission::executor::{Event, Executor, PathLimits, State};

const LIMITS: PathLimits = PathLimits {
    speed_xy: 0.5,
    speed_z: 0.25,
    accel_xy: 0.3,
    accel_z: 0.2,
    jerk: 0.5,
    bandwidth: 1.0,
    radius: 0.2,
};

#[test]
fn a_return_flies_level_then_up_and_holds_on_the_surface() {
    let (start, home) = ([4.0, 3.0, 2.0], [0.0, 0.0, 2.0]);
    let mut e = Executor::return_home(0.0, start, home, LIMITS);
    let mut pos = start;
    let (mut events, mut yaws, mut finished_at) = (Vec::new(), Vec::new(), None);
    for k in 1..=40_000 {
        let t = k as f64 * 0.01;
        let target = e.step(t, &pos).expect("a return always has a target");
        // Level while away from home, over home while not level.
        let off = target.pos[0].hypot(target.pos[1]);
        assert!(
            (target.pos[2] - 2.0).abs() < 1e-9 || off < 1e-9,
            "{:?}",
            target.pos
        );
        assert!(target.vel[0].hypot(target.vel[1]) <= 0.5 * 1.02);
        if let Some(y) = target.yaw.filter(|y| yaws.last() != Some(y)) {
            yaws.push(y);
        }
        pos = target.pos;
        while let Some(ev) = e.poll_event() {
            events.push(ev);
            finished_at.get_or_insert(t);
        }
        if finished_at.is_some_and(|f| t > f + 5.0) {
            break;
        }
    }
    assert_eq!(events, vec![Event::Finished], "no item reached");
    assert_eq!(e.state(), State::Complete);
    assert!(
        pos.iter().all(|p| p.abs() < 1e-3),
        "held at home on the surface: {pos:?}"
    );
    let toward_home = (-3.0f64).atan2(-4.0);
    assert_eq!(yaws, vec![toward_home], "heading toward home, then kept");
}

#[test]
fn a_return_from_above_home_only_surfaces_and_keeps_the_heading() {
    let mut e = Executor::return_home(0.0, [0.3, 0.0, 1.0], [0.0, 0.0, 1.0], LIMITS);
    let mut pos = [0.3, 0.0, 1.0];
    for k in 1..=10_000 {
        let target = e.step(k as f64 * 0.01, &pos).unwrap();
        assert_eq!(target.yaw, None, "within 0.5 m: the heading is left alone");
        pos = target.pos;
        if e.state() == State::Complete {
            break;
        }
    }
    assert_eq!(e.state(), State::Complete);
    assert!(pos[0].abs() < 1e-3 && pos[2].abs() < 1e-3, "{pos:?}");
}
