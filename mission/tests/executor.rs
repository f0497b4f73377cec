//! The mission executor with a vehicle that follows its reference exactly: missions,
//! and `Executor::return_home` (the daemon's RTL: a level leg to home's north and east,
//! then straight up, then a hold, with one `Finished` and no item reached).

use mission::Mission;
use mission::executor::{Event, Executor, PathLimits, State};
use mission::items::Item;

mod limits;

fn wp(x: f64, y: f64, z: f32, hold: f32) -> Item {
    Item {
        frame: 1,
        command: 16,
        autocontinue: 1,
        params: [hold, 0.3, 0.0, f32::NAN],
        x: (x * 1e4) as i32,
        y: (y * 1e4) as i32,
        z,
        ..Default::default()
    }
}

fn cmd(command: u16, params: [f32; 4]) -> Item {
    Item {
        frame: 2,
        command,
        autocontinue: 1,
        params,
        ..Default::default()
    }
}

const LIMITS: PathLimits = limits::PATH;

struct Flight {
    events: Vec<Event>,
    /// Largest distance of the reference from the straight leg it is on (m).
    worst_cross_track: f64,
    speed_max: f64,
    end: [f64; 3],
    t: f64,
    yaws: Vec<f64>,
}

fn fly(items: Vec<Item>, start: [f64; 3], seconds: f64) -> Flight {
    let mut e = Executor::new(
        &Mission {
            items: items.clone(),
            opaque_id: 1,
        },
        None,
        LIMITS,
    );
    e.start(0.0, start);
    let h = 0.01;
    let mut pos = start;
    let mut prev_vel = [0.0; 3];
    let mut f = Flight {
        events: Vec::new(),
        worst_cross_track: 0.0,
        speed_max: 0.0,
        end: start,
        t: 0.0,
        yaws: Vec::new(),
    };
    let mut leg_from = start;
    let mut leg_to = start;
    let n = (seconds / h) as usize;
    for k in 1..=n {
        let t = k as f64 * h;
        let Some(target) = e.step(t, &pos) else { break };
        // Continuity: velocity changes by at most a_max h (plus a margin).
        for (v, prev) in target.vel.iter().zip(prev_vel) {
            assert!((v - prev).abs() <= 0.31 * h + 1e-9, "velocity jump at {t}");
        }
        prev_vel = target.vel;
        let speed = (target.vel[0].powi(2) + target.vel[1].powi(2)).sqrt();
        f.speed_max = f.speed_max.max(speed);
        // Cross-track from the leg in progress.
        let d: Vec<f64> = (0..3).map(|i| leg_to[i] - leg_from[i]).collect();
        let len = (d.iter().map(|x| x * x).sum::<f64>()).sqrt();
        if len > 1e-6 {
            let r: Vec<f64> = (0..3).map(|i| target.pos[i] - leg_from[i]).collect();
            let along = r.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>() / len;
            let across = (r.iter().map(|x| x * x).sum::<f64>() - along * along)
                .max(0.0)
                .sqrt();
            f.worst_cross_track = f.worst_cross_track.max(across);
        }
        pos = target.pos;
        if let Some(y) = target.yaw {
            if f.yaws.last() != Some(&y) {
                f.yaws.push(y);
            }
        }
        while let Some(ev) = e.poll_event() {
            if let Event::Reached(s) = ev {
                if let Some(p) = items[s as usize].local_position(None) {
                    leg_from = leg_to;
                    leg_to = p;
                }
                if let Some(next) = items
                    .get(s as usize + 1)
                    .and_then(|i| i.local_position(None))
                {
                    leg_from = pos;
                    leg_to = next;
                }
            }
            if matches!(ev, Event::Finished) {
                f.t = t;
            }
            f.events.push(ev);
        }
        if e.state() == State::Complete {
            break;
        }
    }
    f.end = pos;
    f
}

fn reached(f: &Flight) -> Vec<u16> {
    f.events
        .iter()
        .filter_map(|e| match e {
            Event::Reached(s) => Some(*s),
            _ => None,
        })
        .collect()
}

#[test]
fn a_survey_is_flown_in_order_on_straight_legs() {
    let items = vec![
        wp(0.0, 0.0, 2.0, 0.0),
        wp(6.0, 0.0, 2.0, 0.0),
        wp(6.0, 3.0, 2.0, 2.0),
        wp(0.0, 3.0, 3.0, 0.0),
        wp(0.0, 6.0, 3.0, 0.0),
        wp(6.0, 6.0, 2.0, 0.0),
    ];
    let f = fly(items, [0.0, 0.0, 0.0], 400.0);
    assert_eq!(reached(&f), vec![0, 1, 2, 3, 4, 5]);
    assert!(matches!(f.events.last(), Some(Event::Finished)));
    assert!(
        f.worst_cross_track < 1e-6,
        "the reference leaves the line by {}",
        f.worst_cross_track
    );
    assert!(f.speed_max <= 0.5 * 1.02, "speed {}", f.speed_max);
    assert!((f.end[0] - 6.0).abs() < 1e-3 && (f.end[1] - 6.0).abs() < 1e-3);
    // Heading along track: east (pi/2), then north (0) for the second leg, west...
    assert!(f.yaws.iter().any(|y| (y - 0.0).abs() < 1e-9));
    assert!(
        f.yaws
            .iter()
            .any(|y| (y - std::f64::consts::FRAC_PI_2).abs() < 1e-9)
    );
}

#[test]
fn jumps_repeat_speed_changes_and_rtl_surfaces_at_the_start() {
    let items = vec![
        cmd(178, [1.0, 0.25, -1.0, 0.0]), // DO_CHANGE_SPEED 0.25 m/s
        wp(2.0, 0.0, 1.0, 0.0),
        wp(2.0, 2.0, 1.0, 0.0),
        cmd(177, [1.0, 1.0, 0.0, 0.0]), // DO_JUMP to 1, once more
        cmd(93, [1.5, 0.0, 0.0, 0.0]),  // NAV_DELAY 1.5 s
        cmd(20, [0.0; 4]),              // RTL
    ];
    let f = fly(items, [0.0, 0.0, 0.5], 400.0);
    assert_eq!(reached(&f), vec![0, 1, 2, 3, 1, 2, 3, 4, 5]);
    assert!(
        f.speed_max <= 0.25 * 1.02,
        "DO_CHANGE_SPEED applied: {}",
        f.speed_max
    );
    assert!(
        f.end[0].abs() < 1e-3 && f.end[1].abs() < 1e-3 && f.end[2].abs() < 1e-3,
        "{:?}",
        f.end
    );
}

#[test]
fn a_loiter_unlim_never_finishes_and_resume_continues() {
    let items = vec![
        wp(1.0, 0.0, 1.0, 0.0),
        Item {
            command: 17,
            ..wp(1.0, 1.0, 1.0, 0.0)
        },
        wp(0.0, 0.0, 1.0, 0.0),
    ];
    let f = fly(items.clone(), [0.0, 0.0, 1.0], 200.0);
    assert_eq!(reached(&f), vec![0, 1], "reached on arrival, then held");
    assert!(!f.events.contains(&Event::Finished));
    // Skip the loiter with MISSION_SET_CURRENT.
    let mut e = Executor::new(
        &Mission {
            items,
            opaque_id: 1,
        },
        None,
        LIMITS,
    );
    e.start(0.0, [0.0, 0.0, 1.0]);
    e.pause();
    assert_eq!(e.state(), State::Paused);
    assert!(e.set_current(2, 0.0, [1.0, 1.0, 1.0]));
    e.start(0.0, [1.0, 1.0, 1.0]);
    let mut pos = [1.0, 1.0, 1.0];
    for k in 1..10_000 {
        if let Some(t) = e.step(k as f64 * 0.01, &pos) {
            pos = t.pos;
        }
        if e.state() == State::Complete {
            break;
        }
    }
    assert_eq!(e.state(), State::Complete);
    assert!(pos[0].abs() < 1e-3 && pos[1].abs() < 1e-3);
}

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
