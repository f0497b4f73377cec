//! Measurement fuzz: glitched plant measurements through `handle_measurement` (and
//! through `wire::inbound::measurement` first, as ODOMETRY, where the run loop does that), into
//! an armed vehicle holding station on a steady pose at 1 kHz.
//!
//! Glitches: outliers (1e3, 1e10, 3.4e38, either sign, in any axis, one at a time and in
//! bursts), time stamps jumping (one measurement 2 s ahead, behind, at 0, at u64::MAX, at
//! the previous stamp with another pose) or the plant clock shifting for good (2 s
//! ahead, back), NaN, inf, a null quaternion or another frame in ODOMETRY, duplicates,
//! and yaw wraps (by 2 pi k, and a vehicle heading at pi where every other sample
//! wraps).
//!
//! Checked: no panic; every actuation finite and within [-1, 1] throughout; and once the
//! glitches end and 0.5 s of normal measurements have come in, the estimate
//! (`estimate`) is finite and the reference (`debug_reference`) is within 0.1 m
//! (0.1 rad) of where it was: the vehicle holds station.
//!
//! CI size (2,000 sequences, about 2*10^4 glitched measurements, a few seconds):
//! `cargo test --release -p autopilot --test fuzz_measurements`. The big run (20,000
//! sequences, about 1.9*10^5 glitched measurements, about 35 s on 2 cores):
//! `FUZZ_MEAS_SEQUENCES=20000 cargo test --release -p autopilot --test fuzz_measurements -- --nocapture`.

use std::f64::consts::PI;
use std::sync::atomic::{AtomicU64, Ordering};

use autopilot::daemon::io::Measurement;
use autopilot::daemon::modes::FlightMode;
use mavlink::dialects::common::{self as mav, MavFrame};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

mod fuzz_common;

use fuzz_common::{Sim, Start, count, distance};

/// Normal measurements after the glitches, before the check (0.5 s).
const RESUME: u64 = 500;

/// Glitched measurements delivered (for the summary line).
static FUZZED: AtomicU64 = AtomicU64::new(0);

#[derive(Debug, Clone)]
enum Glitch {
    /// `burst` measurements with `axis` (x, y, z, yaw) at `value`; as ODOMETRY (f32,
    /// through the wire layer) or straight to the core.
    Outlier {
        axis: usize,
        value: f64,
        burst: u8,
        odometry: bool,
    },
    /// One measurement stamped elsewhere; the plant's clock goes on.
    Stamp(Stamp),
    /// The plant's clock jumps for good by this many ms (forward or back).
    Shift(i64),
    /// The latest measurement again, `n` times (same stamp, same pose).
    Duplicate(u8),
    /// A measurement with the heading turned by 2 pi k (the same heading).
    YawWrap(i8),
    /// An ODOMETRY with field `field` (x, y, z, q0..q3) at `value`, or a null
    /// quaternion (field 7), or another frame (field 8).
    Odometry { field: usize, value: f32 },
    /// Normal measurements.
    Normal(u16),
}

#[derive(Debug, Clone, Copy)]
enum Stamp {
    /// 2 s ahead.
    Ahead,
    /// This many ms behind.
    Behind(u16),
    /// 0.
    Zero,
    /// u64::MAX.
    Max,
    /// The previous measurement's stamp, with the next pose.
    Same,
}

fn outlier() -> impl Strategy<Value = Glitch> {
    (
        0usize..4,
        prop::sample::select(vec![1e3, 1e10, 3.4e38]),
        any::<bool>(),
        prop_oneof![3 => Just(1u8), 1 => 2u8..20],
        any::<bool>(),
    )
        .prop_map(|(axis, v, negative, burst, odometry)| Glitch::Outlier {
            axis,
            value: if negative { -v } else { v },
            burst,
            odometry,
        })
}

fn time_jump() -> impl Strategy<Value = Glitch> {
    prop_oneof![
        Just(Glitch::Stamp(Stamp::Ahead)),
        (1u16..3000).prop_map(|ms| Glitch::Stamp(Stamp::Behind(ms))),
        Just(Glitch::Stamp(Stamp::Zero)),
        Just(Glitch::Stamp(Stamp::Max)),
        Just(Glitch::Stamp(Stamp::Same)),
        Just(Glitch::Shift(2000)),
        (1i64..3000).prop_map(|ms| Glitch::Shift(-ms)),
    ]
}

fn non_finite() -> impl Strategy<Value = Glitch> {
    (
        0usize..9,
        prop::sample::select(vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY]),
    )
        .prop_map(|(field, value)| Glitch::Odometry { field, value })
}

fn wraps() -> impl Strategy<Value = Glitch> {
    prop_oneof![
        (1u8..5).prop_map(Glitch::Duplicate),
        (-3i8..=3).prop_map(Glitch::YawWrap),
    ]
}

fn normal() -> impl Strategy<Value = Glitch> {
    (1u16..200).prop_map(Glitch::Normal)
}

fn any_glitch() -> impl Strategy<Value = Glitch> {
    prop_oneof![3 => outlier(), 3 => time_jump(), 2 => non_finite(), 2 => wraps(), 2 => normal()]
}

/// The ODOMETRY the plant would send for `m` (plant_sim::bridge's encoding).
fn odometry_of(m: &Measurement) -> mav::ODOMETRY_DATA {
    let (s, c) = (0.5 * m.yaw).sin_cos();
    mav::ODOMETRY_DATA {
        time_usec: m.time_usec,
        x: m.pos[0] as f32,
        y: m.pos[1] as f32,
        z: m.pos[2] as f32,
        q: [c as f32, 0.0, 0.0, s as f32],
        vx: f32::NAN,
        vy: f32::NAN,
        vz: f32::NAN,
        frame_id: MavFrame::MAV_FRAME_LOCAL_NED,
        child_frame_id: MavFrame::MAV_FRAME_BODY_FRD,
        ..Default::default()
    }
}

fn glitch(s: &mut Sim, g: &Glitch, last: &mut Measurement) -> Result<(), TestCaseError> {
    let fuzzed = |n: u64| FUZZED.fetch_add(n, Ordering::Relaxed);
    match *g {
        Glitch::Outlier {
            axis,
            value,
            burst,
            odometry,
        } => {
            for _ in 0..burst {
                let mut m = s.next();
                match axis {
                    3 => m.yaw = value,
                    i => m.pos[i] = value,
                }
                if odometry {
                    let mut o = odometry_of(&m);
                    if axis == 3 {
                        // A quaternion cannot carry an angle outlier: a component can.
                        o.q[3] = value as f32;
                    }
                    s.odometry(&o)?;
                } else {
                    s.measure(&m)?;
                }
                *last = m;
            }
            fuzzed(u64::from(burst));
        }
        Glitch::Stamp(stamp) => {
            let mut m = s.next();
            m.time_usec = match stamp {
                Stamp::Ahead => m.time_usec + 2_000_000,
                Stamp::Behind(ms) => m.time_usec.saturating_sub(u64::from(ms) * 1000),
                Stamp::Zero => 0,
                Stamp::Max => u64::MAX,
                Stamp::Same => last.time_usec,
            };
            s.measure(&m)?;
            *last = m;
            fuzzed(1);
        }
        Glitch::Shift(ms) => {
            s.k = s.k.saturating_add_signed(ms);
            let m = s.next();
            s.measure(&m)?;
            *last = m;
            fuzzed(1);
        }
        Glitch::Duplicate(n) => {
            for _ in 0..n {
                s.measure(last)?;
            }
            fuzzed(u64::from(n));
        }
        Glitch::YawWrap(k) => {
            let mut m = s.next();
            m.yaw += 2.0 * PI * f64::from(k);
            s.measure(&m)?;
            *last = m;
            fuzzed(1);
        }
        Glitch::Odometry { field, value } => {
            let m = s.next();
            let mut o = odometry_of(&m);
            match field {
                0 => o.x = value,
                1 => o.y = value,
                2 => o.z = value,
                3..=6 => o.q[field - 3] = value,
                7 => o.q = [0.0; 4],
                _ => o.frame_id = MavFrame::MAV_FRAME_BODY_FRD,
            }
            s.odometry(&o)?;
            fuzzed(1);
        }
        Glitch::Normal(n) => {
            for _ in 0..n {
                *last = s.next();
                s.measure(last)?;
            }
        }
    }
    Ok(())
}

/// Runs the glitches from an armed vehicle in `mode` heading `yaw0`, then normal
/// measurements, then checks that it holds where it was.
fn holds(mode: FlightMode, yaw0: f64, glitches: &[Glitch]) -> Result<(), TestCaseError> {
    let mut s = Sim::start_at(Start::Armed(mode), yaw0)?;
    s.steady(200)?;
    let ref0 = s.ap.debug_reference().pos;
    let mut last = fuzz_common::steady(s.k.saturating_sub(1));
    for g in glitches {
        glitch(&mut s, g, &mut last)?;
    }
    s.steady(RESUME)?;
    let est = s.ap.estimate();
    prop_assert!(
        est.pos
            .iter()
            .chain(&est.vel)
            .chain(&est.disturbance)
            .all(|v| v.is_finite()),
        "estimate not finite {RESUME} ms after the glitches: {est:?}"
    );
    let r = s.ap.debug_reference().pos;
    let moved = distance(&r, &ref0, mode.controlled());
    prop_assert!(
        moved <= 0.1,
        "reference moved {moved:.3} (from {:?} to {:?}; armed {}, mode {:?})",
        ref0.as_slice(),
        r.as_slice(),
        s.ap.is_armed(),
        s.ap.mode()
    );
    Ok(())
}

fn config(share: u64) -> ProptestConfig {
    let total = count("FUZZ_MEAS_SEQUENCES", 2000);
    ProptestConfig {
        cases: (total * share / 100).max(1) as u32,
        max_shrink_time: 60_000,
        source_file: Some(file!()),
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::default()
    }
}

fn with_normal(g: impl Strategy<Value = Glitch>) -> impl Strategy<Value = Vec<Glitch>> {
    vec(prop_oneof![3 => g, 1 => normal()], 1..12)
}

fn summary(name: &str) {
    eprintln!(
        "{name}: {} glitched measurements so far in this process",
        FUZZED.load(Ordering::Relaxed)
    );
}

#[test]
fn holds_through_outliers() {
    proptest!(config(20), |(g in with_normal(outlier()))| {
        holds(FlightMode::PosHold, fuzz_common::POSE[3], &g)?;
    });
    summary("holds_through_outliers");
}

#[test]
fn holds_through_time_jumps() {
    proptest!(config(20), |(g in with_normal(time_jump()))| {
        holds(FlightMode::PosHold, fuzz_common::POSE[3], &g)?;
    });
    summary("holds_through_time_jumps");
}

#[test]
fn holds_through_non_finite_odometry() {
    proptest!(config(15), |(g in with_normal(non_finite()))| {
        holds(FlightMode::PosHold, fuzz_common::POSE[3], &g)?;
    });
    summary("holds_through_non_finite_odometry");
}

#[test]
fn holds_through_duplicates_and_yaw_wraps() {
    // Heading 0.5 rad, or at pi where the steady pose's wobble wraps every other sample.
    let yaw0 = prop_oneof![
        Just(fuzz_common::POSE[3]),
        Just(PI - 1e-4),
        Just(-PI + 1e-4)
    ];
    proptest!(config(15), |(yaw0 in yaw0, g in with_normal(wraps()))| {
        holds(FlightMode::PosHold, yaw0, &g)?;
    });
    summary("holds_through_duplicates_and_yaw_wraps");
}

#[test]
fn holds_through_mixed_glitches() {
    let mode = prop::sample::select(vec![
        FlightMode::PosHold,
        FlightMode::Guided,
        FlightMode::AltHold,
    ]);
    proptest!(config(20), |(mode in mode, g in vec(any_glitch(), 1..20))| {
        holds(mode, fuzz_common::POSE[3], &g)?;
    });
    summary("holds_through_mixed_glitches");
}

#[test]
fn any_odometry_is_refused_or_finite() {
    // The wire layer alone, then the core: a random ODOMETRY (every field from special or
    // random values) is refused, or becomes a finite measurement whose actuation is
    // finite and within [-1, 1] (Sim::odometry and Sim::measure check both).
    let f = || {
        prop_oneof![
            3 => -100.0f32..100.0,
            1 => prop::sample::select(vec![
                f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, -f32::MAX, 0.0, 1e-30
            ]),
            1 => any::<f32>(),
        ]
    };
    let odo = (any::<u64>(), f(), f(), f(), [f(), f(), f(), f()], 0u8..3);
    proptest!(config(10), |(o in vec(odo, 1..20))| {
        let mut s = Sim::start(Start::Armed(FlightMode::PosHold))?;
        for (t, x, y, z, q, frame) in o {
            let mut d = odometry_of(&s.next());
            d.time_usec = if t % 2 == 0 { d.time_usec } else { t };
            (d.x, d.y, d.z, d.q) = (x, y, z, q);
            if frame == 2 {
                d.frame_id = MavFrame::MAV_FRAME_GLOBAL;
            }
            s.odometry(&d)?;
            FUZZED.fetch_add(1, Ordering::Relaxed);
        }
        s.steady(50)?;
    });
    summary("any_odometry_is_refused_or_finite");
}
