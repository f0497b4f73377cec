//! Tests of the horizontal filter (a child module of `horizontal`).
use super::*;

const GATE: FixGate = FixGate {
    chi2: 13.8,
    reacquire: 5,
    confirm: false,
};

fn filter(aided: bool) -> Horizontal {
    let noise = Noise {
        position: 1e-4,
        velocity: 1e-3,
    };
    let mut h = Horizontal::new(0.02, 1.5, noise, aided, 100.0, 1.0);
    h.start(0.0, 0.0);
    h
}

/// Moving north, from 0.5 m/s, accelerating at `ACCEL` (aided filters) or not,
/// turning at `RATE`; IMU every 4 ms, DVL every 0.2 s, from tick `from` to `until`.
const ACCEL: f64 = 0.2;
const RATE: f64 = 0.05;

fn drive_more(h: &mut Horizontal, from: f64, until: f64) {
    let a = if h.aided { ACCEL } else { 0.0 };
    let r = if h.aided { RATE } else { 0.0 };
    let mut i = (from / 0.004).round() as i64;
    loop {
        i += 1;
        let t = i as f64 * 0.004;
        if t > until + 1e-9 {
            break;
        }
        let (psi, mid) = (r * t, r * (t - 0.002));
        // Along the heading: a, plus the centripetal r u.
        let u = 0.5 + a * t;
        let (sm, cm) = mid.sin_cos();
        let acc = [a * cm - r * u * sm, a * sm + r * u * cm];
        h.advance(t, [mid, psi], acc, 0.0, 0.02);
        if i % 50 == 0 {
            h.dvl([u, 0.0], 1e-4, 25.0, 10);
        }
    }
}

fn drive(h: &mut Horizontal, until: f64) {
    drive_more(h, 0.0, until);
}

#[test]
fn replaying_without_a_new_fix_changes_nothing() {
    for aided in [false, true] {
        let mut h = filter(aided);
        drive(&mut h, 3.0);
        let before: Vec<_> = h.steps.iter().map(|s| (s.x, s.p)).collect();
        h.replay_all();
        let after: Vec<_> = h.steps.iter().map(|s| (s.x, s.p)).collect();
        assert_eq!(before, after);
    }
}

/// A fix at t_v fused later equals the same fix fused on time (same inputs), for
/// both models (the aided one accelerating through a turn).
#[test]
fn a_late_fix_gives_the_on_time_answer() {
    for aided in [false, true] {
        let mut on_time = filter(aided);
        drive(&mut on_time, 2.013);
        on_time.fix(2.013, [6.0, 3.0], 0.04, 0.0, GATE).unwrap();
        let mut late = filter(aided);
        drive(&mut late, 2.013);
        drive_more(&mut on_time, 2.013, 2.6);
        drive_more(&mut late, 2.013, 2.6);
        let psi = if aided { RATE * 2.013 } else { 0.0 };
        let o = late.fix(2.013, [6.0, 3.0], 0.04, psi, GATE).unwrap();
        assert_eq!(o.verdict, Verdict::Accepted);
        let psi = if aided { RATE * 2.6 } else { 0.0 };
        let (a, pa) = on_time.at(2.6, psi);
        let (b, pb) = late.at(2.6, psi);
        // The on-time filter closed a step at 2.013 with the heading of 2.012:
        // 1e-3 s x 1e-4 rad of heading difference, far below 1e-7.
        let tol = if aided { 1e-7 } else { 1e-9 };
        assert!((a - b).norm() < tol, "{a} vs {b}");
        assert!((pa - pb).norm() < 1e-9);
        // And the fix did move the estimate (far from the dead-reckoned one).
        let mut none = filter(aided);
        drive(&mut none, 2.6);
        assert!((none.at(2.6, psi).0 - b).norm() > 4.0);
    }
}

/// The aided filter follows the acceleration with the DVL's innovations small.
#[test]
fn the_aided_filter_tracks_the_acceleration() {
    let mut h = filter(true);
    drive(&mut h, 5.0);
    let v = h.velocity();
    assert!((v[0] - (0.5 + ACCEL * 5.0)).abs() < 1e-3, "{v:?}");
    assert!(v[1].abs() < 1e-3, "{v:?}");
}

#[test]
fn the_ring_never_grows_past_its_capacity() {
    let mut h = filter(false);
    let cap = h.capacity;
    let allocated = h.steps.capacity();
    drive(&mut h, 20.0);
    assert_eq!(h.len(), cap);
    // Never reallocated.
    assert_eq!(h.steps.capacity(), allocated);
    assert!(matches!(
        h.fix(1.0, [0.0, 0.0], 0.04, 0.0, GATE),
        Err(Reason::Stale)
    ));
}
