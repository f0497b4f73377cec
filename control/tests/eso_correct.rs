//! The observer's delayed-measurement form (`Observer::correct`): a navigation filter's
//! correction of the past, taken as a correction of the state, equals an observer fed
//! the corrected measurements all along, and puts nothing into the disturbance
//! estimate; fed as a step of the measurement instead, the same correction does.

use control::eso::{Bandwidth, Observer};
use model::{Vector4, Vehicle};

fn point_mass() -> Vehicle {
    Vehicle {
        inertia: Vector4::repeat(1.0),
        linear: Vector4::zeros(),
        quadratic: Vector4::zeros(),
        weight_minus_buoyancy: 0.0,
    }
}

/// The true position (m) under the true disturbance 0.5 sin t + 0.2 (m/s^2).
fn x_true(t: f64) -> f64 {
    0.1 * t * t + 0.5 * (t - t.sin())
}

fn d_true(t: f64) -> f64 {
    0.5 * t.sin() + 0.2
}

const H: f64 = 0.004;
const T_VALID: f64 = 9.5;
const T_FIX: f64 = 10.0;
/// The navigator's error before the fix: 0.1 m, growing at 0.02 m/s (dead reckoning).
const OFF: f64 = 0.1;
const DRIFT: f64 = 0.02;

fn offset(t: f64) -> f64 {
    OFF + DRIFT * (t - T_VALID)
}

struct Run {
    /// The disturbance estimate at every step from the fix on (m/s^2).
    d_after: Vec<f64>,
    /// The observer at the end.
    pos: f64,
    vel: f64,
    dist: f64,
}

/// Feeds the truth plus the navigator's error for 14 s. The navigator's error is
/// `offset(t)` until the fix arrives at T_FIX, then 0 (its replay removed it back to
/// T_VALID). `how`: 0 the observer sees the correction as a step of the measurement;
/// 1 it is told with `correct`; 2 the reference, fed the truth from the start.
fn run(w: f64, how: u8) -> Run {
    let mut obs = Observer::new(point_mass(), Bandwidth::Fixed(w));
    let n = (14.0 / H).round() as usize;
    let mut d_after = Vec::new();
    let mut fixed = false;
    for k in 0..=n {
        let t = k as f64 * H;
        if how == 1 && !fixed && t >= T_FIX {
            // The estimate's change across the fix: -offset in position, -drift in rate.
            obs.correct(
                &Vector4::new(-offset(t - H), 0.0, 0.0, 0.0),
                &Vector4::new(-DRIFT, 0.0, 0.0, 0.0),
            );
            fixed = true;
        }
        let err = if how == 2 || t >= T_FIX {
            0.0
        } else if t >= T_VALID {
            offset(t)
        } else {
            // Before T_VALID the error grew slowly from 0 at 5 s to OFF at T_VALID.
            OFF * ((t - 5.0) / (T_VALID - 5.0)).clamp(0.0, 1.0)
        };
        obs.update(
            &Vector4::new(x_true(t) + err, 0.0, 0.0, 0.0),
            &Vector4::zeros(),
            H,
        );
        if t >= T_FIX {
            d_after.push(obs.estimate().disturbance[0]);
        }
    }
    let e = obs.estimate();
    Run {
        d_after,
        pos: e.pos[0],
        vel: e.vel[0],
        dist: e.disturbance[0],
    }
}

/// Largest difference between two runs' disturbance estimates after the fix (m/s^2).
fn apart(a: &Run, b: &Run) -> f64 {
    a.d_after
        .iter()
        .zip(&b.d_after)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_correction_goes_to_the_state_not_to_the_disturbance() {
    for w in [5.0, 25.0] {
        let step = run(w, 0);
        let told = run(w, 1);
        let truth = run(w, 2);
        // The observer fed the truth lags the moving disturbance by about 3.2 / w of
        // its amplitude 0.5: the scale the other runs are judged on.
        let lag = truth
            .d_after
            .iter()
            .enumerate()
            .map(|(k, d)| (d - d_true(T_FIX + k as f64 * H)).abs())
            .fold(0.0, f64::max);
        assert!(lag < 0.5 * 3.2 / w, "w = {w}: lag {lag}");
        // As a step, the correction goes through the error dynamics into the
        // disturbance estimate: about 0.23 w^2 x 0.1 m at its peak (the step
        // response of w^3 s / (s + w)^3), a force the vehicle never felt.
        let by_step = apart(&step, &truth);
        assert!(by_step > 0.15 * w * w * OFF, "w = {w}: step {by_step}");
        // Told, only what the error before the fix left (its ramp, 0.02 m/s, was
        // within the observer's memory, and the 4.5 s growth before it).
        let by_told = apart(&told, &truth);
        assert!(
            by_told < 0.1 * by_step,
            "w = {w}: told {by_told}, step {by_step}"
        );
        // And 4 s later the observer holds what it would have, fed the truth all along.
        assert!((told.pos - truth.pos).abs() < 1e-6, "w = {w}");
        assert!((told.vel - truth.vel).abs() < 1e-5, "w = {w}");
        assert!((told.dist - truth.dist).abs() < 1e-4, "w = {w}");
        eprintln!("w = {w}: lag {lag:.4}, step {by_step:.4}, told {by_told:.5} m/s^2");
    }
}

#[test]
fn a_correction_before_the_first_measurement_does_nothing() {
    let mut obs = Observer::new(point_mass(), Bandwidth::Fixed(5.0));
    obs.correct(&Vector4::repeat(1.0), &Vector4::repeat(1.0));
    assert!(!obs.started());
    assert_eq!(obs.estimate().pos, Vector4::zeros());
    obs.update(&Vector4::new(2.0, 0.0, 0.0, 0.0), &Vector4::zeros(), H);
    assert_eq!(obs.estimate().pos[0], 2.0);
}
