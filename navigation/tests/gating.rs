//! Gates and re-acquisition on the seeded simulation: 5 m spikes refused and counted,
//! a 30 s fix dropout (uncertainty grows, dead-reckoning flag, re-acquired after), the
//! same with the DVL lost too, and a genuine jump after a dropout taken after
//! `fix_reacquire` consistent refusals.

mod sim;

use navigation::{Event, Kind, NavConfig, Navigator, Reason, Verdict};
use sim::{Rms, Setup, Sim, feed};

#[test]
fn spikes_are_refused_and_counted() {
    let setup = Setup {
        spike_every: Some(10),
        ..Setup::default()
    };
    let mut sim = Sim::new(setup);
    let mut nav = Navigator::new(&NavConfig::default()).unwrap();
    let (mut spikes, mut spikes_accepted, mut good_refused, mut unconfirmed) = (0, 0, 0, 0);
    let mut rms = Rms::default();
    while sim.next_time() <= 300.0 {
        let tick = sim.next();
        let now = tick.imu.t;
        nav.handle_imu(&tick.imu, now);
        if let Some(p) = &tick.pressure {
            nav.handle_pressure(p, now);
        }
        if let Some(d) = &tick.dvl {
            nav.handle_dvl(d, now);
        }
        if let Some((f, spike)) = &tick.fix {
            let v = nav.handle_fix(f, now);
            // The first fix waits for the second to agree (refused as unconfirmed); the
            // simulation spikes the 10th and later ones.
            if *spike {
                spikes += 1;
                if v != Verdict::Refused(Reason::Innovation) {
                    spikes_accepted += 1;
                }
            } else if v == Verdict::Refused(Reason::Unconfirmed) {
                unconfirmed += 1;
            } else if v != Verdict::Accepted {
                good_refused += 1;
            }
        }
        if now >= 60.0 {
            let e = nav.estimate(now);
            rms.add((e.eta[0] - tick.truth.n).hypot(e.eta[1] - tick.truth.e));
        }
    }
    let c = *nav.quality(300.0).counters.of(Kind::Fix);
    println!(
        "spikes: {spikes} sent, {} refused for innovation, {spikes_accepted} accepted; \
         {good_refused} good fixes refused; horizontal RMS {:.4} m; {c:?}",
        c.refused_for(Reason::Innovation),
        rms.value()
    );
    assert_eq!(spikes, 30);
    assert_eq!(unconfirmed, 1);
    assert_eq!(spikes_accepted, 0);
    assert!(good_refused <= 2);
    assert_eq!(c.refused_for(Reason::Innovation), spikes + good_refused);
    assert_eq!(c.reacquired, 0);
    assert!(rms.value() < 0.1);
}

/// Sigma (larger axis) and health at each second of a run with a dropout.
fn dropout_run(setup: Setup) -> (Vec<(f64, f64, navigation::Health, f64)>, Navigator) {
    let mut sim = Sim::new(setup);
    let mut nav = Navigator::new(&NavConfig::default()).unwrap();
    let mut trace = Vec::new();
    while sim.next_time() <= 200.0 {
        let tick = sim.next();
        feed(&mut nav, &tick);
        let t = tick.truth.t;
        if (t * 250.0).round() as i64 % 250 == 0 {
            let e = nav.estimate(t);
            let err = (e.eta[0] - tick.truth.n).hypot(e.eta[1] - tick.truth.e);
            trace.push((t, e.eta_sigma[0].max(e.eta_sigma[1]), e.health, err));
        }
    }
    (trace, nav)
}

fn at(trace: &[(f64, f64, navigation::Health, f64)], t: f64) -> (f64, navigation::Health, f64) {
    let s = trace.iter().find(|s| (s.0 - t).abs() < 1e-6).unwrap();
    (s.1, s.2, s.3)
}

#[test]
fn fix_dropout_grows_uncertainty_sets_dead_reckoning_and_reacquires() {
    let setup = Setup {
        fix_dropout: Some((100.0, 130.0)),
        ..Setup::default()
    };
    let (trace, _) = dropout_run(setup);
    let (s_before, h_before, _) = at(&trace, 100.0);
    let (s_end, h_end, err_end) = at(&trace, 130.0);
    let (s_after, h_after, err_after) = at(&trace, 135.0);
    println!(
        "fix dropout 100-130 s (DVL on): sigma {s_before:.3} m -> {s_end:.3} m (error {err_end:.3} m), \
         5 s after: sigma {s_after:.3} m (error {err_after:.3} m)"
    );
    assert!(!h_before.dead_reckoning);
    // Growing through the dropout, every second.
    let during: Vec<f64> = trace
        .iter()
        .filter(|s| s.0 > 101.0 && s.0 <= 130.0)
        .map(|s| s.1)
        .collect();
    assert!(during.windows(2).all(|w| w[1] > w[0]));
    assert!(s_end > 1.5 * s_before);
    assert!(at(&trace, 104.0).1.dead_reckoning && h_end.dead_reckoning);
    // DVL dead reckoning stays good: still within the position bound.
    assert!(h_end.position_ok && h_end.velocity_ok);
    assert!(!h_after.dead_reckoning && s_after < s_end && err_after < 0.2);
}

#[test]
fn fix_and_dvl_dropout_loses_position_then_reacquires() {
    let setup = Setup {
        fix_dropout: Some((100.0, 130.0)),
        dvl_dropout: Some((100.0, 130.0)),
        ..Setup::default()
    };
    let (trace, nav) = dropout_run(setup);
    let (s_before, h_before, _) = at(&trace, 100.0);
    // The DVL is back at 130.0 s sharp.
    let (s_end, h_end, err_end) = at(&trace, 129.0);
    let (s_after, h_after, err_after) = at(&trace, 135.0);
    println!(
        "fix and DVL dropout 100-130 s: sigma {s_before:.3} m -> {s_end:.3} m at 129 s (error {err_end:.3} m), \
         5 s after: sigma {s_after:.3} m (error {err_after:.3} m); DVL lost samples {}",
        nav.quality(200.0).counters.of(Kind::Dvl).lost
    );
    assert!(h_before.position_ok);
    assert!(s_end > 1.0 && !h_end.position_ok && !h_end.velocity_ok && h_end.dead_reckoning);
    assert!(h_after.position_ok && !h_after.dead_reckoning && err_after < 0.2);
    assert_eq!(nav.quality(200.0).counters.of(Kind::Dvl).lost, 150);
}

#[test]
fn a_genuine_jump_after_a_dropout_is_reacquired() {
    let setup = Setup {
        fix_dropout: Some((100.0, 130.0)),
        fix_jump: Some((130.0, [4.0, -3.0])),
        ..Setup::default()
    };
    let mut sim = Sim::new(setup);
    let mut nav = Navigator::new(&NavConfig::default()).unwrap();
    let mut verdicts = Vec::new();
    let mut events = Vec::new();
    while sim.next_time() <= 160.0 {
        let tick = sim.next();
        let now = tick.imu.t;
        nav.handle_imu(&tick.imu, now);
        if let Some(d) = &tick.dvl {
            nav.handle_dvl(d, now);
        }
        if let Some((f, _)) = &tick.fix {
            let v = nav.handle_fix(f, now);
            if f.t_valid >= 130.0 {
                verdicts.push(v);
            }
        }
        while let Some(e) = nav.poll_event() {
            events.push(e);
        }
    }
    let refused = Verdict::Refused(Reason::Innovation);
    println!("after the jump: {:?}", &verdicts[..6]);
    assert_eq!(verdicts[..4], [refused; 4]);
    assert_eq!(verdicts[4], Verdict::Reacquired);
    assert!(verdicts[5..].iter().all(|v| *v == Verdict::Accepted));
    let jump = events.iter().find_map(|e| match e {
        Event::Reacquired {
            kind: Kind::Fix,
            jump,
        } => Some(*jump),
        _ => None,
    });
    let jump = jump.expect("a re-acquisition event");
    assert!(
        (jump[0] - 4.0).abs() < 0.8 && (jump[1] + 3.0).abs() < 0.8,
        "{jump:?}"
    );
    // Now in the new frame.
    let e = nav.estimate(160.0);
    let tr = sim.truth_at(160.0);
    assert!((e.eta[0] - tr.n - 4.0).hypot(e.eta[1] - tr.e + 3.0) < 0.2);
}

/// The position starts from two consecutive fixes that agree: a 5 m outlier as the
/// first fix is refused as unconfirmed, and so is the second (it disagrees with the
/// outlier); the third agrees with the second and the position starts from it.
#[test]
fn an_outlier_as_first_fix_never_places_the_position() {
    let mut sim = Sim::new(Setup::default());
    let mut nav = Navigator::new(&NavConfig::default()).unwrap();
    let mut fixes = 0;
    let mut verdicts = Vec::new();
    while sim.next_time() <= 8.0 {
        let mut tick = sim.next();
        if let Some((f, _)) = &mut tick.fix {
            fixes += 1;
            if fixes == 1 {
                f.north += 3.0;
                f.east -= 4.0;
            }
        }
        let now = tick.imu.t;
        nav.handle_imu(&tick.imu, now);
        if let Some(d) = &tick.dvl {
            nav.handle_dvl(d, now);
        }
        if let Some((f, _)) = &tick.fix {
            verdicts.push(nav.handle_fix(f, now));
        }
    }
    let unconfirmed = Verdict::Refused(Reason::Unconfirmed);
    assert_eq!(verdicts[..3], [unconfirmed, unconfirmed, Verdict::Accepted]);
    assert!(
        verdicts[3..].iter().all(|v| *v == Verdict::Accepted),
        "{verdicts:?}"
    );
    assert_eq!(nav.quality(8.0).counters.of(Kind::Fix).reacquired, 0);
    let est = nav.estimate(8.0);
    let truth = sim.truth_at(sim.next_time() - sim.setup.dt);
    let err = (est.eta[0] - truth.n).hypot(est.eta[1] - truth.e);
    assert!(err < 0.3, "{err} m");
}
