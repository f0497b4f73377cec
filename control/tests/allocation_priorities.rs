//! Allocation under saturation: depth first, then the horizontal force with its
//! direction kept, then heading ([`Mode::Prioritized`]); against redistribution alone.

use std::path::PathBuf;

use control::alloc::{Allocator, Mode};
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

fn allocator(mode: Mode) -> Allocator {
    let mut a = Allocator::new(&frame("vectored6"));
    a.set_mode(mode);
    a
}

/// A turn while translating: 120 N of surge (the four horizontal T200s give at most
/// 146 N) with a 40 N m yaw moment. Redistribution gives up part of the surge and
/// pushes sideways; the priorities keep the whole surge and give up yaw.
#[test]
fn a_turn_while_translating_gives_up_heading_not_the_path() {
    let tau = Vector4::new(120.0, 0.0, 0.0, 40.0);
    let p = allocator(Mode::Prioritized).allocate(&tau);
    assert!((p.achieved[0] - 120.0).abs() < 1e-6, "{}", p.achieved);
    assert!(p.achieved[1].abs() < 1e-6 && p.achieved[2].abs() < 1e-6);
    assert!(
        p.achieved[3] > 0.0 && p.achieved[3] < 40.0,
        "{}",
        p.achieved
    );
    assert_ne!(p.saturated, 0);
    let r = allocator(Mode::Redistributed).allocate(&tau);
    let lost = |a: &Vector4| (a[0] - 120.0).abs() + a[1].abs();
    assert!(
        lost(&r.achieved) > 1.0,
        "redistribution keeps the path: {}",
        r.achieved
    );
    assert!(lost(&p.achieved) < 1e-5);
}

#[test]
fn depth_comes_first() {
    // Heave beyond the verticals with a horizontal demand: all the heave they can give.
    let tau = Vector4::new(100.0, 80.0, -150.0, 30.0);
    let p = allocator(Mode::Prioritized).allocate(&tau);
    assert!((p.achieved[2] + 2.0 * 40.2).abs() < 1e-6, "{}", p.achieved);
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        rng_seed: RngSeed::Fixed(0x9e1d),
        ..ProptestConfig::default()
    })]

    /// For any wrench: within limits; exact when it can be met (as redistribution);
    /// depth as much as it can be alone; the horizontal force a share of the demand
    /// in its direction; yaw no more than asked, in its direction.
    #[test]
    fn priorities_hold_for_any_wrench(
        x in -300.0f64..300.0, y in -300.0f64..300.0, z in -150.0f64..150.0, n in -80.0f64..80.0,
    ) {
        let f = frame("vectored6");
        let (p, r) = (allocator(Mode::Prioritized), allocator(Mode::Redistributed));
        let tau = Vector4::new(x, y, z, n);
        let a = p.allocate(&tau);
        prop_assert!(within_limits(&f, &a.thrust));
        prop_assert!((f.wrench(&a.thrust) - a.achieved).norm() < 1e-9);
        let whole = r.allocate(&tau);
        if (whole.achieved - tau).amax() < 1e-6 {
            prop_assert!((a.achieved - tau).amax() < 1e-6);
        }
        // Depth: at least what the thrusters give it alone.
        let alone = r.allocate(&Vector4::new(0.0, 0.0, z, 0.0)).achieved[2];
        prop_assert!((a.achieved[2] - alone).abs() < 1e-6 * (1.0 + z.abs()), "{} vs {alone}", a.achieved);
        // The horizontal force: along the demand, no more of it.
        let (ax, ay) = (a.achieved[0], a.achieved[1]);
        let demand = x.hypot(y);
        if demand > 1e-3 {
            let cross = (ax * y - ay * x) / demand;
            let along = (ax * x + ay * y) / demand;
            prop_assert!(cross.abs() < 1e-3 * (1.0 + demand), "sideways {cross} of {}", a.achieved);
            prop_assert!(along >= -1e-6 && along <= demand + 1e-6);
        }
        // Yaw: in its direction, never more than asked.
        prop_assert!(a.achieved[3] * n >= -1e-6 && a.achieved[3].abs() <= n.abs() + 1e-6);
    }
}
