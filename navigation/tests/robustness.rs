//! Bad input: non-finite and absurd values, time going back, stuck or out-of-range
//! pressure, each refused, counted per kind and reason, never fused; and a property
//! test: no sequence of samples, finite or not, makes the output non-finite.

mod sim;

use navigation::{Dvl, Event, Fix, Imu, Kind, NavConfig, Navigator, Pressure, Reason, Verdict};
use proptest::prelude::*;
use sim::{Setup, Sim, feed};

/// A navigator that has run `seconds` of the nominal simulation, and the simulation.
fn warmed(seconds: f64) -> (Navigator, Sim) {
    let mut sim = Sim::new(Setup::default());
    let mut nav = Navigator::new(&NavConfig::default()).unwrap();
    while sim.next_time() <= seconds {
        let tick = sim.next();
        feed(&mut nav, &tick);
    }
    (nav, sim)
}

#[test]
fn bad_values_and_times_are_refused_per_kind_and_never_fused() {
    let (mut nav, sim) = warmed(20.0);
    let now = 20.0;
    let before = nav.estimate(now);
    let good_imu = Imu {
        t: now + 0.004,
        gyro: [0.0; 3],
        accel: [0.0, 0.0, -9.80665],
        mag: None,
    };
    let refused = |r| Verdict::Refused(r);
    let bad_imus = [
        (
            Imu {
                gyro: [f64::NAN, 0.0, 0.0],
                ..good_imu
            },
            Reason::NotFinite,
        ),
        (
            Imu {
                accel: [0.0, f64::INFINITY, 0.0],
                ..good_imu
            },
            Reason::NotFinite,
        ),
        (
            Imu {
                gyro: [0.0, 0.0, 1e38],
                ..good_imu
            },
            Reason::OutOfRange,
        ),
        (
            Imu {
                t: 19.0,
                ..good_imu
            },
            Reason::OutOfOrder,
        ),
        (
            Imu {
                t: f64::NAN,
                ..good_imu
            },
            Reason::NotFinite,
        ),
        (
            Imu {
                t: 1e38,
                ..good_imu
            },
            Reason::OutOfRange,
        ),
        (
            Imu {
                t: now + 10.0,
                ..good_imu
            },
            Reason::Future,
        ),
    ];
    for (s, r) in bad_imus {
        assert_eq!(nav.handle_imu(&s, now), refused(r), "{s:?}");
    }
    // Accepted IMU, but a broken magnetometer part is refused alone.
    let mag_nan = Imu {
        mag: Some([f64::NAN, 0.0, 0.0]),
        ..good_imu
    };
    assert_eq!(nav.handle_imu(&mag_nan, now + 0.004), Verdict::Accepted);
    let mag_big = Imu {
        t: now + 0.008,
        mag: Some([1e38, 0.0, 0.0]),
        ..good_imu
    };
    assert_eq!(nav.handle_imu(&mag_big, now + 0.008), Verdict::Accepted);
    let now = now + 0.008;

    let p = |t, pascal| Pressure { t, pascal };
    assert_eq!(
        nav.handle_pressure(&p(now, f64::NAN), now),
        refused(Reason::NotFinite)
    );
    assert_eq!(
        nav.handle_pressure(&p(now, 1e38), now),
        refused(Reason::OutOfRange)
    );
    assert_eq!(
        nav.handle_pressure(&p(now, 1e3), now),
        refused(Reason::OutOfRange)
    );
    assert_eq!(
        nav.handle_pressure(&p(10.0, 2e5), now),
        refused(Reason::OutOfOrder)
    );
    assert_eq!(
        nav.handle_pressure(&p(now - 5.0, 2e5), now),
        refused(Reason::OutOfOrder)
    );

    let d = |t, v| Dvl {
        t,
        vel_body: Some(v),
    };
    assert_eq!(
        nav.handle_dvl(&d(now, [f64::NAN, 0.0, 0.0]), now),
        refused(Reason::NotFinite)
    );
    assert_eq!(
        nav.handle_dvl(&d(now, [1e38, 0.0, 0.0]), now),
        refused(Reason::OutOfRange)
    );
    assert_eq!(
        nav.handle_dvl(&d(5.0, [0.5, 0.0, 0.0]), now),
        refused(Reason::OutOfOrder)
    );
    assert_eq!(
        nav.handle_dvl(&d(now, [3.0, 0.0, 0.0]), now),
        refused(Reason::Innovation)
    );

    let f = |t_valid, north, sigma| Fix {
        t_valid,
        north,
        east: 0.0,
        sigma,
    };
    assert_eq!(
        nav.handle_fix(&f(now - 0.1, f64::NAN, 0.2), now),
        refused(Reason::NotFinite)
    );
    assert_eq!(
        nav.handle_fix(&f(now - 0.1, 1e38, 0.2), now),
        refused(Reason::OutOfRange)
    );
    assert_eq!(
        nav.handle_fix(&f(now - 0.1, 0.0, 0.0), now),
        refused(Reason::OutOfRange)
    );
    assert_eq!(
        nav.handle_fix(&f(now - 0.1, 0.0, f64::INFINITY), now),
        refused(Reason::NotFinite)
    );
    assert_eq!(
        nav.handle_fix(&f(10.0, 0.0, 0.2), now),
        refused(Reason::OutOfOrder)
    );
    assert_eq!(
        nav.handle_fix(&f(now + 1.0, 0.0, 0.2), now),
        refused(Reason::Future)
    );

    // None of it moved the estimate beyond the two good IMU steps' extrapolation.
    let after = nav.estimate(now);
    assert!(
        (after.eta - before.eta).norm() < 0.02,
        "{} -> {}",
        before.eta,
        after.eta
    );
    let q = nav.quality(now);
    let c = |k| *q.counters.of(k);
    assert_eq!(c(Kind::Imu).refused_for(Reason::NotFinite), 3);
    assert_eq!(c(Kind::Imu).refused_for(Reason::OutOfRange), 2);
    assert_eq!(c(Kind::Imu).refused_for(Reason::OutOfOrder), 1);
    assert_eq!(c(Kind::Imu).refused_for(Reason::Future), 1);
    assert_eq!(c(Kind::Mag).refused_for(Reason::NotFinite), 1);
    assert_eq!(c(Kind::Mag).refused_for(Reason::OutOfRange), 1);
    assert_eq!(c(Kind::Pressure).refused_for(Reason::NotFinite), 1);
    assert_eq!(c(Kind::Pressure).refused_for(Reason::OutOfRange), 2);
    assert_eq!(c(Kind::Pressure).refused_for(Reason::OutOfOrder), 2);
    assert_eq!(c(Kind::Dvl).refused_total(), 4);
    assert_eq!(c(Kind::Dvl).refused_for(Reason::Innovation), 1);
    assert_eq!(c(Kind::Fix).refused_for(Reason::NotFinite), 2);
    assert_eq!(c(Kind::Fix).refused_for(Reason::OutOfRange), 2);
    assert_eq!(c(Kind::Fix).refused_for(Reason::OutOfOrder), 1);
    assert_eq!(c(Kind::Fix).refused_for(Reason::Future), 1);
    drop(sim);
}

#[test]
fn a_stuck_pressure_sensor_is_detected() {
    let (mut nav, mut sim) = warmed(20.0);
    let stuck = 101_325.0 + 1025.0 * 9.80665 * 10.5;
    let mut verdicts = Vec::new();
    while sim.next_time() <= 23.0 {
        let mut tick = sim.next();
        if let Some(p) = &mut tick.pressure {
            p.pascal = stuck;
        }
        nav.handle_imu(&tick.imu, tick.imu.t);
        if let Some(p) = &tick.pressure {
            verdicts.push(nav.handle_pressure(p, p.t));
        }
    }
    let q = nav.quality(23.0);
    println!("stuck pressure: {:?}", q.counters.of(Kind::Pressure));
    assert!(q.pressure_stuck && !nav.health(23.0).depth_ok);
    // 25 Hz for 1 s before the verdict, then refused.
    let stuck_count = verdicts
        .iter()
        .filter(|v| **v == Verdict::Refused(Reason::Stuck))
        .count();
    assert!((49..=51).contains(&stuck_count), "{stuck_count}");
    assert!(std::iter::from_fn(|| nav.poll_event()).any(|e| e == Event::PressureStuck));
    // It moves again: accepted, and depth is ok once more.
    while sim.next_time() <= 25.0 {
        let tick = sim.next();
        feed(&mut nav, &tick);
    }
    assert!(!nav.quality(25.0).pressure_stuck && nav.health(25.0).depth_ok);
}

#[test]
fn config_refuses_unknown_fields_and_bad_values() {
    let cfg: NavConfig = toml::from_str("").unwrap();
    assert_eq!(cfg, NavConfig::default());
    let cfg: NavConfig = toml::from_str("[horizontal]\nfix_timing = \"at_arrival\"\n").unwrap();
    assert_eq!(cfg.horizontal.fix_timing, navigation::FixTiming::AtArrival);
    assert!(toml::from_str::<NavConfig>("[depth]\nrho = 1000.0\n").is_err());
    assert!(toml::from_str::<NavConfig>("speed = 1\n").is_err());
    let mut bad = NavConfig::default();
    bad.environment.water_density = f64::NAN;
    bad.horizontal.period = 0.0;
    bad.ahrs.mag_norm = [2.0, 1.0];
    let err = Navigator::new(&bad).unwrap_err().to_string();
    for field in [
        "environment.water_density",
        "horizontal.period",
        "ahrs.mag_norm",
    ] {
        assert!(err.contains(field), "{err}");
    }
}

/// Any f64, weighted towards the troublesome ones.
fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -20.0..20.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e38),
        1 => Just(-1e300),
        1 => Just(0.0),
        1 => any::<f64>(),
    ]
}

#[derive(Debug, Clone)]
enum Input {
    Imu(f64, [f64; 3], [f64; 3], Option<[f64; 3]>),
    Pressure(f64, f64),
    Dvl(f64, Option<[f64; 3]>),
    Fix(f64, f64, f64, f64),
}

fn input() -> impl Strategy<Value = Input> {
    let v3 = || [any_value(), any_value(), any_value()];
    let dt = prop_oneof![8 => 0.0..0.02f64, 1 => any_value()];
    prop_oneof![
        6 => (dt, v3(), v3(), proptest::option::of(v3())).prop_map(|(t, g, a, m)| Input::Imu(t, g, a, m)),
        1 => (any_value(), prop_oneof![3 => 1e5..3e5f64, 1 => any_value()]).prop_map(|(t, p)| Input::Pressure(t, p)),
        1 => (any_value(), proptest::option::of(v3())).prop_map(|(t, v)| Input::Dvl(t, v)),
        1 => (any_value(), any_value(), any_value(), any_value()).prop_map(|(t, n, e, s)| Input::Fix(t, n, e, s)),
    ]
}

fn assert_finite(nav: &Navigator, now: f64) {
    let e = nav.estimate(now);
    let all = [e.eta, e.eta_sigma, e.eta_dot, e.eta_dot_sigma, e.nu];
    assert!(all.iter().all(|v| v.iter().all(|x| x.is_finite())), "{e:?}");
    assert!(e.t.is_finite() && e.roll.is_finite() && e.pitch.is_finite());
    let q = nav.quality(now);
    assert!(q.gyro_bias.iter().all(|b| b.is_finite()));
    for x in [q.since_fix, q.since_dvl, q.since_imu, q.since_pressure]
        .into_iter()
        .flatten()
    {
        assert!(x.is_finite());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Samples mostly near a running clock (IMU offsets are times since the previous
    /// sample; the others are offsets from it), any value anywhere.
    #[test]
    fn no_input_sequence_makes_the_output_non_finite(inputs in proptest::collection::vec(input(), 1..400)) {
        let mut nav = Navigator::new(&NavConfig::default()).unwrap();
        let mut clock = 0.0f64;
        for i in inputs {
            let now = clock;
            match i {
                Input::Imu(dt, gyro, accel, mag) => {
                    let t = if dt.is_finite() && dt.abs() < 1.0 { clock + dt } else { dt };
                    if t.is_finite() && t.abs() < 1e6 && t > clock {
                        clock = t;
                    }
                    let g = gyro.map(|g| if g.is_finite() { g * 0.1 } else { g });
                    let a = [accel[0], accel[1], accel[2] - 9.8];
                    let m = mag.map(|m| [m[0] * 0.05 + 0.2, m[1] * 0.05, m[2] * 0.05 + 0.4]);
                    nav.handle_imu(&Imu { t, gyro: g, accel: a, mag: m }, clock);
                }
                Input::Pressure(dt, p) => {
                    nav.handle_pressure(&Pressure { t: now + dt * 0.01, pascal: p }, now);
                }
                Input::Dvl(dt, v) => {
                    nav.handle_dvl(&Dvl { t: now + dt * 0.01, vel_body: v }, now);
                }
                Input::Fix(dt, n, e, s) => {
                    let fix = Fix { t_valid: now - dt.abs() * 0.05, north: n, east: e, sigma: s.abs() };
                    nav.handle_fix(&fix, now);
                }
            }
            assert_finite(&nav, clock);
            assert_finite(&nav, f64::NAN);
            assert_finite(&nav, 1e300);
        }
    }
}

#[test]
fn a_silent_imu_clears_attitude_and_position() {
    let (nav, _) = warmed(20.0);
    let h = nav.health(20.0);
    assert!(h.attitude_ok && h.position_ok && h.depth_ok);
    let h = nav.health(20.5);
    assert!(!h.attitude_ok && !h.position_ok && h.depth_ok && h.velocity_ok);
    // The estimate stops extrapolating 2 s after the last IMU sample.
    assert_eq!(nav.estimate(1e6).t, nav.estimate(22.0).t);
}
