//! Thruster allocation: exact inside the limits, honest outside them.

use std::path::PathBuf;

use control::alloc::Allocator;
use model::{Frame, FrameConfig, Vector4, Vector6, load_toml};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn frame(name: &str) -> Frame {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../config/frames/{name}.toml"));
    load_toml::<FrameConfig>(&p).unwrap().validate().unwrap()
}

fn within_limits(f: &Frame, t: &Vector6) -> bool {
    (0..6).all(|k| t[k] <= f.max_forward[k] + 1e-9 && t[k] >= -f.max_reverse[k] - 1e-9)
}

#[test]
fn round_trip_inside_the_limits() {
    for name in ["paper", "vectored6"] {
        let f = frame(name);
        let a = Allocator::new(&f);
        for tau in [
            Vector4::new(10.0, 0.0, 0.0, 0.0),
            Vector4::new(0.0, -20.0, 5.0, 0.0),
            Vector4::new(15.0, 12.0, -30.0, 4.0),
            Vector4::new(0.0, 0.0, 0.0, -6.0),
        ] {
            let r = a.allocate(&tau);
            assert!(
                (r.achieved - tau).norm() < 1e-8,
                "{name}: {tau} -> {}",
                r.achieved
            );
            assert!((f.wrench(&r.thrust) - r.achieved).norm() < 1e-12);
            assert_eq!(r.saturated, 0);
        }
    }
}

#[test]
fn minimum_norm_when_unconstrained() {
    // Pure surge on the vectored frame: the four horizontal thrusters share equally.
    let f = frame("vectored6");
    let r = Allocator::new(&f).allocate(&Vector4::new(40.0, 0.0, 0.0, 0.0));
    let each = 40.0 / (4.0 * std::f64::consts::FRAC_1_SQRT_2);
    for k in 0..4 {
        assert!((r.thrust[k] - each).abs() < 1e-9, "{}", r.thrust);
    }
    assert!(r.thrust[4].abs() < 1e-12 && r.thrust[5].abs() < 1e-12);
}

#[test]
fn saturation_reports_the_wrench_actually_achieved() {
    let f = frame("vectored6");
    let a = Allocator::new(&f);
    // Heave demand beyond the two vertical thrusters (2 x 51.5 N) plus some yaw.
    let tau = Vector4::new(0.0, 0.0, 300.0, 5.0);
    let r = a.allocate(&tau);
    assert!(within_limits(&f, &r.thrust));
    assert!((r.achieved[2] - 103.0).abs() < 1e-9, "{}", r.achieved);
    // The horizontal axes, which the saturated thrusters do not touch, are still exact.
    assert!((r.achieved[3] - 5.0).abs() < 1e-6 && r.achieved[0].abs() < 1e-6);
    assert_ne!(r.saturated & 0b11_0000, 0);
    // Surge beyond the limits: the redistribution uses what is left for yaw.
    let tau = Vector4::new(500.0, 0.0, 0.0, 10.0);
    let r = a.allocate(&tau);
    assert!(within_limits(&f, &r.thrust));
    assert!((f.wrench(&r.thrust) - r.achieved).norm() < 1e-12);
    assert!(
        r.achieved[0] > 100.0
            && r.achieved[0] <= 4.0 * 51.5 * std::f64::consts::FRAC_1_SQRT_2 + 1e-9
    );
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        rng_seed: RngSeed::Fixed(0x5eed),
        ..ProptestConfig::default()
    })]

    /// For any wrench: thrusts within limits, achieved = B f, and an exact result
    /// whenever the unconstrained pseudo-inverse is feasible.
    #[test]
    fn allocation_is_feasible_and_consistent(
        x in -400.0f64..400.0, y in -400.0f64..400.0, z in -200.0f64..200.0, n in -100.0f64..100.0,
    ) {
        let f = frame("vectored6");
        let a = Allocator::new(&f);
        let tau = Vector4::new(x, y, z, n);
        let r = a.allocate(&tau);
        prop_assert!(within_limits(&f, &r.thrust));
        prop_assert!((f.wrench(&r.thrust) - r.achieved).norm() < 1e-9);
        let b = f.effectiveness;
        let pinv = b.transpose() * (b * b.transpose()).try_inverse().unwrap();
        let free = pinv * tau;
        if within_limits(&f, &free) {
            prop_assert!((r.achieved - tau).norm() < 1e-6);
        }
    }
}
