//! The measurement gate alone: time checks, innovation checks, and the persistence rule.

use control::gate::{Gate, GateSettings, Refusal, Verdict};
use model::Vector4;

/// A vehicle at rest at `p`, measured every millisecond from stamp 1 s on.
fn settled(p: Vector4) -> (Gate, u64) {
    let mut g = Gate::new(GateSettings::default());
    let mut stamp = 1_000_000;
    for _ in 0..2000 {
        let v = g.check(stamp, &p, |_| p);
        assert!(matches!(v, Verdict::Accept { shift: None, .. }), "{v:?}");
        stamp += 1000;
    }
    (g, stamp)
}

fn p0() -> Vector4 {
    Vector4::new(5.0, 3.0, 2.0, 0.5)
}

#[test]
fn the_first_measurement_sets_the_loop_time_to_its_stamp() {
    let mut g = Gate::new(GateSettings::default());
    let v = g.check(7_500_000, &p0(), |_| unreachable!());
    assert_eq!(
        v,
        Verdict::Accept {
            t: 7.5,
            dt: 0.0,
            shift: None,
            rebased: false
        }
    );
    assert!(matches!(
        g.check(7_501_000, &p0(), |dt| {
            assert!((dt - 1e-3).abs() < 1e-12);
            p0()
        }),
        Verdict::Accept { .. }
    ));
    assert_eq!(g.check(7_501_000, &p0(), |_| p0()), Verdict::Repeat);
}

#[test]
fn one_outlier_of_any_size_is_refused_and_the_next_measurement_accepted() {
    for off in [1e3, 1e10, 3.4e38, -50.0, 0.3] {
        for axis in 0..4 {
            let (mut g, stamp) = settled(p0());
            let mut y = p0();
            y[axis] += off;
            match g.check(stamp, &y, |_| p0()) {
                Verdict::Predict { why, dt, .. } => {
                    assert!((dt - 1e-3).abs() < 1e-9);
                    assert!(matches!(why, Refusal::Value { axis: a, .. } if a == axis));
                }
                v => panic!("{off} on {axis}: {v:?}"),
            }
            assert!(!g.healthy(0.5));
            let v = g.check(stamp + 1000, &p0(), |_| p0());
            assert!(matches!(v, Verdict::Accept { shift: None, .. }), "{v:?}");
            assert_eq!(g.counts().refused_value, 1);
        }
    }
}

#[test]
fn one_bad_time_stamp_is_held_and_the_clock_goes_on() {
    for bad in [
        |s: u64| s + 2_000_000,
        |s: u64| s - 500_000,
        |_| 0,
        |_| u64::MAX,
    ] {
        let (mut g, stamp) = settled(p0());
        let t_before = g.time();
        let v = g.check(bad(stamp), &p0(), |_| unreachable!());
        assert!(matches!(v, Verdict::Hold(_)), "{v:?}");
        assert_eq!(g.time(), t_before);
        match g.check(stamp + 1000, &p0(), |_| p0()) {
            Verdict::Accept { t, dt, rebased, .. } => {
                assert!(!rebased);
                assert!((dt - 2e-3).abs() < 1e-9, "{dt}");
                assert!((t - (stamp + 1000) as f64 * 1e-6).abs() < 1e-9);
            }
            v => panic!("{v:?}"),
        }
    }
}

#[test]
fn a_restarted_clock_is_re_based_after_it_persists() {
    let (mut g, _) = settled(p0());
    let t0 = g.time();
    let mut stamp = 0;
    let mut held = 0;
    loop {
        match g.check(stamp, &p0(), |dt| {
            assert!((dt - 1e-3).abs() < 1e-6, "{dt}");
            p0()
        }) {
            Verdict::Hold(Refusal::TimeBackwards(_)) => held += 1,
            Verdict::Accept { t, rebased, .. } => {
                assert!(rebased);
                assert!((t - (t0 + 1e-3)).abs() < 1e-6, "continues: {t} after {t0}");
                break;
            }
            v => panic!("{v:?}"),
        }
        stamp += 1000;
    }
    assert!(
        (500..=501).contains(&held),
        "0.5 s of agreeing refusals: {held}"
    );
    // From now on the new clock is the clock.
    let v = g.check(stamp + 1000, &p0(), |_| p0());
    assert!(matches!(v, Verdict::Accept { rebased: false, .. }), "{v:?}");
}

#[test]
fn a_position_jump_that_persists_shifts_the_estimate() {
    let (mut g, mut stamp) = settled(p0());
    let jump = Vector4::new(20.0, 0.0, 0.0, 0.0);
    let mut predicted = 0;
    loop {
        match g.check(stamp, &(p0() + jump), |_| p0()) {
            Verdict::Predict { .. } => predicted += 1,
            Verdict::Accept { shift: Some(d), .. } => {
                assert!((d - jump).norm() < 1e-9);
                break;
            }
            v => panic!("{v:?}"),
        }
        stamp += 1000;
    }
    assert!((500..=501).contains(&predicted), "{predicted}");
    assert_eq!(g.counts().shifted, 1);
}

#[test]
fn garbage_that_never_agrees_loses_navigation() {
    let (mut g, mut stamp) = settled(p0());
    let mut k = 0.0;
    let lost = loop {
        k += 1.0;
        let y = p0() + Vector4::new(100.0 * (k % 7.0 + 1.0), 0.0, 0.0, 0.0);
        match g.check(stamp, &y, |_| p0()) {
            Verdict::Predict { .. } => {}
            Verdict::Lost(_) => break k,
            v => panic!("{v:?}"),
        }
        stamp += 1000;
    };
    assert!(
        (2000.0..=2001.0).contains(&lost),
        "after the 2 s timeout: {lost}"
    );
    // The gate restarted: the next measurement is a first one, on the same loop clock.
    let t = g.time();
    match g.check(stamp + 1000, &p0(), |_| unreachable!()) {
        Verdict::Accept { t: t1, dt, .. } => {
            assert_eq!(dt, 0.0);
            assert!(t1 > t);
        }
        v => panic!("{v:?}"),
    }
}

#[test]
fn the_gate_widens_with_the_innovations_it_accepts() {
    let mut g = Gate::new(GateSettings::default());
    assert_eq!(g.width(), Vector4::new(0.25, 0.25, 0.25, 0.25));
    let mut stamp = 0;
    for k in 0..5000 {
        let e = if k % 2 == 0 { 0.1 } else { -0.1 };
        let y = Vector4::new(e, e, e, 0.0);
        g.check(stamp, &y, |_| Vector4::zeros());
        stamp += 1000;
    }
    let w = g.width();
    assert!((w[0] - 1.0).abs() < 0.05, "10 x 0.1 m mean innovation: {w}");
    assert_eq!(w[3], 0.25);
}

#[test]
fn every_tunable_reads_back_what_is_set_and_is_range_checked() {
    use control::gate::TUNABLES;
    let mut s = GateSettings::default();
    assert!(s.check().is_empty(), "{:?}", s.check());
    for (i, t) in TUNABLES.iter().enumerate() {
        let mut x = s;
        x.set(i, t.min);
        assert_eq!(x.get(i), t.min);
        x.set(i, t.max * 2.0);
        assert!(x.check().iter().any(|(f, _)| *f == t.field), "{}", t.field);
        x.set(i, f64::NAN);
        assert!(x.check().iter().any(|(f, _)| *f == t.field), "{}", t.field);
    }
    s.persist = s.timeout;
    assert!(s.check().iter().any(|(f, _)| *f == "persist"));
}

#[test]
fn one_late_measurement_does_not_stretch_the_refusal_clock() {
    // A 0.3 s gap, then stamps 2 s ahead: the time refusals count one ordinary period
    // each, so 400 of them are not two seconds.
    let (mut g, stamp) = settled(p0());
    let stamp = stamp + 300_000;
    assert!(matches!(
        g.check(stamp, &p0(), |_| p0()),
        Verdict::Accept { .. }
    ));
    for k in 1..=400 {
        let v = g.check(stamp + 2_000_000 + k * 1000, &p0(), |_| p0());
        assert!(
            matches!(v, Verdict::Hold(_) | Verdict::Accept { .. }),
            "{k}: {v:?}"
        );
    }
}
