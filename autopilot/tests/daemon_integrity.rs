//! Measurement integrity in the daemon's core, in the loop with the in-process plant:
//! one outlier or one bad time stamp while holding station moves the vehicle less than
//! 0.1 m; a jump that persists holds where the vehicle is; a non-finite frame is held.
//! (The same glitches against plant-sim over MAVLink: tests/acceptance/test_safety_measurements.py.)

use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::{SetpointUse, SystemState};
use autopilot::daemon::modes::FlightMode;

mod common;

use common::Rig;

/// Armed, holding station in POSHOLD at about (5, 3, 2).
fn holding() -> Rig {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    assert_eq!(r.arm(), AckResult::Accepted);
    assert_eq!(r.mode(FlightMode::Guided), AckResult::Accepted);
    let used = SetpointUse {
        pos: [true; 3],
        yaw: true,
        ..Default::default()
    };
    for _ in 0..50 {
        r.setpoint([5.0, 3.0, 2.0], 0.0, used);
        r.run(0.5);
    }
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
    r.run(5.0);
    let eta = r.plant.state().eta;
    assert!(
        (eta.fixed_rows::<3>(0) - nalgebra::Vector3::new(5.0, 3.0, 2.0)).norm() < 0.05,
        "{eta}"
    );
    r.outs.clear();
    r
}

fn position(r: &Rig) -> nalgebra::Vector3<f64> {
    r.plant.state().eta.fixed_rows::<3>(0).into_owned()
}

/// Runs 10 s from now with `glitch` applied, returns the largest distance from where
/// the vehicle was (m).
fn excursion(
    r: &mut Rig,
    mut glitch: impl FnMut(u64, &mut autopilot::daemon::io::Measurement),
) -> f64 {
    let p0 = position(r);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        r.run_with(0.1, &mut glitch);
        worst = worst.max((position(r) - p0).norm());
        assert!(
            r.ap.last_commands()
                .iter()
                .all(|c| c.is_finite() && c.abs() <= 1.0),
            "{:?}",
            r.ap.last_commands()
        );
    }
    let e = r.ap.estimate();
    assert!(
        e.pos.iter().chain(e.vel.iter()).all(|v| v.is_finite()),
        "{e:?}"
    );
    worst
}

fn assert_still_holding(r: &Rig) {
    assert!(r.ap.is_armed());
    assert_eq!(r.ap.mode(), FlightMode::PosHold);
    assert_eq!(r.ap.state(), SystemState::Active);
}

#[test]
fn one_outlier_in_any_axis_moves_the_vehicle_less_than_10_cm() {
    for (axis, off) in [
        (0, 1e3),
        (2, 1e3),
        (0, 1e10),
        (2, 1e10),
        (0, 3.4e38),
        (2, 3.4e38),
        (1, -1e3),
    ] {
        let mut r = holding();
        let at = r.k + 10;
        let moved = excursion(&mut r, |k, m| {
            if k == at {
                m.pos[axis] = (m.pos[axis] + off) as f32 as f64;
            }
        });
        assert!(moved < 0.1, "{off} m on axis {axis}: moved {moved} m");
        assert_still_holding(&r);
        assert!(
            r.texts()
                .iter()
                .any(|t| t.starts_with("Measurement refused")),
            "{:?}",
            r.texts()
        );
        assert_eq!(r.ap.gate_counts().refused_value, 1);
    }
}

#[test]
fn one_bad_time_stamp_moves_the_vehicle_less_than_10_cm() {
    type Stamp = fn(u64) -> u64;
    let cases: [(&str, Stamp); 4] = [
        ("forward 2 s", |t| t + 2_000_000),
        ("backward 2 s", |t| t - 2_000_000),
        ("zero", |_| 0),
        ("u64::MAX", |_| u64::MAX),
    ];
    for (name, bad) in cases {
        let mut r = holding();
        let at = r.k + 10;
        let reference = r.ap.debug_reference();
        let moved = excursion(&mut r, |k, m| {
            if k == at {
                m.time_usec = bad(m.time_usec);
            }
        });
        assert!(moved < 0.1, "{name}: moved {moved} m");
        assert_still_holding(&r);
        let now = r.ap.debug_reference();
        assert!(
            (now.pos - reference.pos).norm() < 0.01,
            "{name}: reference moved"
        );
        assert!(
            r.texts().iter().any(|t| t.contains("time")),
            "{:?}",
            r.texts()
        );
        assert_eq!(r.ap.gate_counts().refused_time, 1);
    }
}

#[test]
fn a_persistent_position_jump_holds_where_the_vehicle_is() {
    let mut r = holding();
    let at = r.k + 10;
    let moved = excursion(&mut r, |k, m| {
        if k >= at {
            m.pos[0] += 20.0;
        }
    });
    assert!(moved < 0.3, "moved {moved} m");
    assert!(r.ap.is_armed());
    assert_eq!(r.ap.mode(), FlightMode::PosHold);
    assert!(
        r.texts().iter().any(|t| t.starts_with("Position jump")),
        "{:?}",
        r.texts()
    );
    // The estimate and the reference are in the sensor's new frame.
    let e = r.ap.estimate().pos;
    assert!((e[0] - 25.0).abs() < 0.05, "{e}");
    assert!((r.ap.debug_reference().pos[0] - 25.0).abs() < 0.1);
}

#[test]
fn a_jump_in_auto_leaves_the_mission_for_poshold() {
    let mut r = holding();
    // GUIDED stands in for any mode whose targets are in the old frame.
    assert_eq!(r.mode(FlightMode::Guided), AckResult::Accepted);
    r.run(0.5);
    let at = r.k + 10;
    let moved = excursion(&mut r, |k, m| {
        if k >= at {
            m.pos[1] -= 7.0;
        }
    });
    assert!(moved < 0.3, "moved {moved} m");
    assert_eq!(r.ap.mode(), FlightMode::PosHold);
}

#[test]
fn a_restarted_sensor_clock_is_re_based_and_the_vehicle_holds() {
    let mut r = holding();
    let at = r.k + 10;
    let moved = excursion(&mut r, |k, m| {
        if k >= at {
            m.time_usec = (k - at) * 1000;
        }
    });
    assert!(moved < 0.1, "moved {moved} m");
    assert_still_holding(&r);
    assert_eq!(r.ap.gate_counts().rebased, 1);
    assert!(
        r.texts().iter().any(|t| t.contains("re-based")),
        "{:?}",
        r.texts()
    );
}

#[test]
fn garbage_that_never_settles_loses_navigation_safely() {
    let mut r = holding();
    let at = r.k + 10;
    let _ = excursion(&mut r, |k, m| {
        if k >= at {
            m.pos[0] += 100.0 * ((k % 7) as f64 + 1.0);
        }
    });
    assert!(!r.ap.is_armed());
    assert_eq!(r.ap.state(), SystemState::Emergency);
    assert!(r.ap.last_commands().iter().all(|c| *c == 0.0));
    assert!(
        r.texts().iter().any(|t| t.starts_with("Navigation lost")),
        "{:?}",
        r.texts()
    );
}

#[test]
fn the_gate_parameters_are_range_checked_and_apply_live() {
    use autopilot::daemon::io::{GcsInput, Out};
    let mut r = holding();
    let set = |r: &mut Rig, id: &str, value: f32| {
        r.outs.clear();
        r.gcs(GcsInput::ParamSet {
            id: id.into(),
            value,
        });
        r.outs.iter().find_map(|o| match o {
            Out::ParamValue { value, .. } => Some(*value),
            _ => None,
        })
    };
    assert_eq!(set(&mut r, "NAV_GATE_POS", 5000.0), Some(0.25));
    assert!(
        r.texts().iter().any(|t| t.contains("out of range")),
        "{:?}",
        r.texts()
    );
    assert_eq!(set(&mut r, "NAV_PERSIST", 3.0), Some(0.5));
    assert!(
        r.texts().iter().any(|t| t.contains("below timeout")),
        "{:?}",
        r.texts()
    );
    assert_eq!(set(&mut r, "NAV_GATE_POS", 0.5), Some(0.5));
    // A 0.4 m step is now within the gate.
    let at = r.k + 10;
    r.run_with(0.1, |k, m| {
        if k == at {
            m.pos[0] += 0.4;
        }
    });
    assert_eq!(r.ap.gate_counts().refused_value, 0);
}
