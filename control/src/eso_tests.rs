//! Tests of the observers (`eso.rs`).

use super::*;
use nalgebra::{Matrix3, Vector3};

fn error_matrix(w: f64, h: f64) -> Matrix3<f64> {
    let [l1, l2, l3] = gains(w, h);
    let phi = Matrix3::new(1.0, h, 0.5 * h * h, 0.0, 1.0, h, 0.0, 0.0, 1.0);
    let l = Vector3::new(l1, l2, l3);
    (Matrix3::identity() - l * Vector3::new(1.0, 0.0, 0.0).transpose()) * phi
}

/// The characteristic polynomial of the error dynamics is `(z - beta)^3`.
#[test]
fn poles_sit_at_exp_minus_w_h() {
    for (w, h) in [
        (5.0, 1e-3),
        (25.0, 1e-3),
        (25.0, 5e-3),
        (25.0, 0.1),
        (5.0, 1.0),
    ] {
        let a = error_matrix(w, h);
        let b: f64 = (-w * h).exp();
        // Coefficients of det(zI - A) = z^3 - tr z^2 + c2 z - det.
        let tr = a.trace();
        let c2 = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)] + a[(0, 0)] * a[(2, 2)]
            - a[(0, 2)] * a[(2, 0)]
            + a[(1, 1)] * a[(2, 2)]
            - a[(1, 2)] * a[(2, 1)];
        let det = a.determinant();
        assert!((tr - 3.0 * b).abs() < 1e-9, "w={w} h={h}");
        assert!((c2 - 3.0 * b * b).abs() < 1e-9);
        assert!((det - b * b * b).abs() < 1e-9);
    }
}

/// Forward Euler of eq (12) rings for w h > 1 and diverges for w h >= 2; the
/// discretization used here decays for every w h.
#[test]
fn stays_stable_where_forward_euler_does_not() {
    let euler = |w: f64, h: f64| {
        let a = Matrix3::new(
            -3.0 * w,
            1.0,
            0.0,
            -3.0 * w * w,
            0.0,
            1.0,
            -w * w * w,
            0.0,
            0.0,
        );
        Matrix3::identity() + a * h
    };
    let radius = |m: Matrix3<f64>| {
        m.complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    };
    for wh in [0.5, 1.5, 2.0, 4.0] {
        let (w, h) = (25.0, wh / 25.0);
        assert!(radius(error_matrix(w, h)) < 1.0, "current ESO at wh = {wh}");
    }
    // A triple pole at -1 (wh = 2) is not asymptotically stable; at wh = 4 it is at -3.
    assert!(radius(euler(25.0, 2.0 / 25.0)) > 1.0 - 1e-4);
    assert!(radius(euler(25.0, 4.0 / 25.0)) > 2.9);
    // Euler's poles are all at 1 - wh: negative (ringing) past wh = 1.
    let e = euler(25.0, 1.5 / 25.0);
    assert!(e.complex_eigenvalues().iter().all(|z| z.re < 0.0));
}

/// A unit point mass moving along x under a known disturbance acceleration
/// `d(t) = 0.5 sin t + 0.2` (f = 0 for this vehicle: no damping, no rotation).
fn point_mass() -> Vehicle {
    Vehicle {
        inertia: Vector4::repeat(1.0),
        linear: Vector4::zeros(),
        quadratic: Vector4::zeros(),
        weight_minus_buoyancy: 0.0,
    }
}
fn d(t: f64) -> f64 {
    0.5 * t.sin() + 0.2
}
fn x_true(t: f64) -> f64 {
    0.1 * t * t + 0.5 * (t - t.sin())
}

/// Runs the discrete observer at step h for 10 s, returning (t, x3_hat) samples.
fn discrete_run(w: f64, h: f64) -> Vec<(f64, f64)> {
    let mut obs = Observer::new(point_mass(), Bandwidth::Fixed(w));
    let n = (10.0 / h).round() as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 * h;
            obs.update(
                &Vector4::new(x_true(t), 0.0, 0.0, 0.0),
                &Vector4::zeros(),
                h,
            );
            (t, obs.estimate().disturbance[0])
        })
        .collect()
}

/// The continuous observer of eq (12), integrated by RK4 at 1e-5 s.
fn continuous_x3(w: f64, t_end: f64) -> f64 {
    let h = 1e-5;
    let l = [3.0 * w, 3.0 * w * w, w * w * w];
    let rhs = |t: f64, x: [f64; 3]| {
        let e = x_true(t) - x[0];
        [x[1] + l[0] * e, x[2] + l[1] * e, l[2] * e]
    };
    let mut x = [0.0; 3];
    let n = (t_end / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        let add =
            |a: [f64; 3], b: [f64; 3], s: f64| [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]];
        let k1 = rhs(t, x);
        let k2 = rhs(t + h / 2.0, add(x, k1, h / 2.0));
        let k3 = rhs(t + h / 2.0, add(x, k2, h / 2.0));
        let k4 = rhs(t + h, add(x, k3, h));
        for i in 0..3 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x[2]
}

/// The disturbance estimate converges to the true disturbance within the lag of a
/// third-order observer (about 3/w of a period for a sine), and at w = 25 the discrete
/// observer at 1 ms and at 5 ms stays close to the continuous one.
#[test]
fn converges_on_a_known_disturbance_and_matches_the_continuous_observer() {
    for w in [5.0, 25.0] {
        let run = discrete_run(w, 1e-3);
        let worst = run
            .iter()
            .filter(|(t, _)| *t > 3.0)
            .map(|(t, x3)| (x3 - d(*t)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.5 * 3.2 / w, "w = {w}: worst error {worst}");
    }
    for h in [1e-3, 5e-3] {
        let run = discrete_run(25.0, h);
        for t_end in [2.0, 5.0, 10.0] {
            let k = (t_end / h).round() as usize;
            let (t, disc) = run[k];
            let cont = continuous_x3(25.0, t);
            assert!(
                (disc - cont).abs() < 0.4 * h,
                "h = {h}, t = {t}: discrete {disc} vs continuous {cont}"
            );
        }
    }
}

/// One update worked out by hand: w = 10, h = 0.01, a unit point mass at rest,
/// u = 0.5, then y = 0.001.
#[test]
fn one_update_by_hand() {
    let mut obs = Observer::new(point_mass(), Bandwidth::Fixed(10.0));
    obs.update(&Vector4::zeros(), &Vector4::zeros(), 0.01);
    let u = Vector4::new(0.5, 0.0, 0.0, 0.0);
    obs.update(&Vector4::new(0.001, 0.0, 0.0, 0.0), &u, 0.01);
    let b: f64 = (-0.1f64).exp();
    let (l1, l2, l3) = (
        1.0 - b * b * b,
        1.5 * (1.0 - b).powi(2) * (1.0 + b) / 0.01,
        (1.0 - b).powi(3) / 1e-4,
    );
    // Prediction: x1 = h^2/2 u = 2.5e-5, x2 = h u = 0.005; innovation 9.75e-4.
    let e = 0.001 - 2.5e-5;
    let est = obs.estimate();
    assert!((est.pos[0] - (2.5e-5 + l1 * e)).abs() < 1e-15);
    assert!((est.vel[0] - (0.005 + l2 * e)).abs() < 1e-13);
    assert!((est.disturbance[0] - l3 * e).abs() < 1e-12);
    assert_eq!(est.bandwidth, Vector4::repeat(10.0));
}

/// The FAESO raises its bandwidth when the filtered innovation grows, and its
/// filter follows eq (13) with the time constant zeta.
#[test]
fn faeso_adapts_through_the_filtered_innovation() {
    let scheduler = FuzzyScheduler::new([0.0, 2e-3], [5.0, 25.0], "t").unwrap();
    let mut obs = Observer::new(
        point_mass(),
        Bandwidth::Fuzzy {
            scheduler,
            zeta: 5.0,
        },
    );
    let h = 1e-3;
    obs.update(&Vector4::zeros(), &Vector4::zeros(), h);
    assert!((obs.estimate().bandwidth[0] - (5.0 + 20.0 / 12.0)).abs() < 1e-12);
    // A constant offset of 1 cm on x: the observer's first innovation is 0.01 and
    // the filter moves by (1 - e^(-h/zeta)) of it.
    obs.update(&Vector4::new(0.01, 0.0, 0.0, 0.0), &Vector4::zeros(), h);
    let a = 1.0 - (-h / 5.0f64).exp();
    assert!((obs.estimate().innovation[0] - a * 0.01).abs() < 1e-15);
    // An unknown constant acceleration of 3 m/s^2: the bandwidth goes up.
    let mut obs = Observer::new(
        point_mass(),
        Bandwidth::Fuzzy {
            scheduler,
            zeta: 5.0,
        },
    );
    let mut w_max: f64 = 0.0;
    for k in 0..20_000 {
        let t = k as f64 * h;
        obs.update(
            &Vector4::new(1.5 * t * t, 0.0, 0.0, 0.0),
            &Vector4::zeros(),
            h,
        );
        w_max = w_max.max(obs.estimate().bandwidth[0]);
    }
    assert!(w_max > 10.0, "{w_max}");
    assert!((obs.estimate().disturbance[0] - 3.0).abs() < 1e-3);
}

/// The rate-extended observer's error dynamics `(I - L C) Phi` have all four poles at
/// `exp(-w h)`: its characteristic polynomial is `(z - beta)^4`, coefficient by
/// coefficient (Faddeev-LeVerrier on the 4x4 matrix).
#[test]
fn rate_extended_poles_sit_at_exp_minus_w_h() {
    use nalgebra::{Matrix4, Vector4 as V4};
    for (w, h) in [(5.0, 1e-3), (25.0, 4e-3), (25.0, 0.05), (200.0, 0.01)] {
        let [l1, l2, l3, l4] = rate_gains(w, h);
        let phi = Matrix4::new(
            1.0,
            h,
            h * h / 2.0,
            h * h * h / 6.0,
            0.0,
            1.0,
            h,
            h * h / 2.0,
            0.0,
            0.0,
            1.0,
            h,
            0.0,
            0.0,
            0.0,
            1.0,
        );
        let l = V4::new(l1, l2, l3, l4);
        let a = (Matrix4::identity() - l * V4::new(1.0, 0.0, 0.0, 0.0).transpose()) * phi;
        // Faddeev-LeVerrier: c_{n-k} from traces.
        let mut m = Matrix4::<f64>::zeros();
        let mut c = [1.0; 5];
        for k in 1..=4 {
            m = a * m + Matrix4::identity() * c[k - 1];
            c[k] = -(a * m).trace() / k as f64;
        }
        let b = (-w * h).exp();
        let want = [1.0, -4.0 * b, 6.0 * b * b, -4.0 * b.powi(3), b.powi(4)];
        for k in 0..5 {
            assert!(
                (c[k] - want[k]).abs() < 1e-9,
                "w {w} h {h}: c{k} {} vs {}",
                c[k],
                want[k]
            );
        }
    }
}

/// As `h -> 0` the gains tend to the continuous observer's `[4w, 6w^2, 4w^3, w^4] h`.
#[test]
fn rate_extended_gains_tend_to_the_continuous_ones() {
    let (w, h): (f64, f64) = (10.0, 1e-6);
    let g = rate_gains(w, h);
    let want = [
        4.0 * w * h,
        6.0 * w * w * h,
        4.0 * w.powi(3) * h,
        w.powi(4) * h,
    ];
    for i in 0..4 {
        assert!(
            (g[i] / want[i] - 1.0).abs() < 1e-3,
            "{i}: {} vs {}",
            g[i],
            want[i]
        );
    }
}

/// A disturbance ramp: the third-order observer lags it by `3 d' / w`; the
/// rate-extended one follows it with no steady error and estimates its rate.
#[test]
fn the_rate_extended_observer_follows_a_ramp_without_lag() {
    let (w, h, rate): (f64, f64, f64) = (10.0, 1e-3, 0.3);
    // x'' = d = 0.1 + rate t: x = 0.05 t^2 + rate t^3 / 6.
    let x = |t: f64| 0.05 * t * t + rate * t * t * t / 6.0;
    let mut third = Observer::new(point_mass(), Bandwidth::Fixed(w));
    let mut fourth = Observer::new(point_mass(), Bandwidth::Fixed(w));
    fourth.set_rate(true);
    let n = (8.0 / h).round() as usize;
    for k in 0..=n {
        let t = k as f64 * h;
        let y = Vector4::new(x(t), 0.0, 0.0, 0.0);
        third.update(&y, &Vector4::zeros(), h);
        fourth.update(&y, &Vector4::zeros(), h);
    }
    let d = 0.1 + rate * 8.0;
    let lag3 = d - third.estimate().disturbance[0];
    let lag4 = d - fourth.estimate().disturbance[0];
    assert!(
        (lag3 - 3.0 * rate / w).abs() < 0.01 * 3.0 * rate / w,
        "third: {lag3}"
    );
    assert!(lag4.abs() < 1e-6, "fourth: {lag4}");
    assert!((fourth.estimate().disturbance_rate[0] - rate).abs() < 1e-6);
    // The third-order observer has no rate state.
    assert_eq!(third.estimate().disturbance_rate[0], 0.0);
}
