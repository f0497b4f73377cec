//! Linear extended state observer (eq 12) and the fuzzy adaptive ESO (eq 12-14).
//!
//! # Discretization
//! The observer runs as the *current* discrete ESO of Miklosovic, Radke and Gao,
//! "Discrete implementation and generalization of the extended state observer",
//! ACC 2006: the extended model `x1' = x2, x2' = x3 + f + u, x3' = 0` is integrated
//! exactly over the step with `x3 + f(x_hat) + u` held (zero-order hold; the chain of
//! integrators has the exact transition `[[1, h, h^2/2], [0, 1, h], [0, 0, 1]]`),
//! then corrected with the newest measurement by the gains
//!
//! ```text
//! beta = exp(-w h)
//! l1 = 1 - beta^3,   l2 = 3 (1 - beta)^2 (1 + beta) / (2 h),   l3 = (1 - beta)^3 / h^2
//! ```
//!
//! which place the three error poles at `z = beta = exp(-w h)`, the exact image of the
//! continuous observer's triple pole at `-w` (eq 12 with `L = [3w, 3w^2, w^3]`). The
//! error dynamics are stable for every `w h > 0` and match the continuous observer as
//! `h -> 0` (l1 -> 3wh, l2 -> 3w^2 h, l3 -> w^3 h), whereas forward Euler of eq (12)
//! has poles at `1 - wh`: oscillating for `wh > 1`, unstable for `wh >= 2`. Tests show
//! both and the accuracy against the continuous observer at w = 25.
//!
//! The innovation `e_y = y - y_hat` of eq (13) is the a-priori one (`y_k` minus the
//! prediction), the quantity the continuous observer feeds back.
//!
//! # FAESO
//! `|e_y|` is low-passed by eq (13), `zeta e_bar' + e_bar = e_y`, taken literally: zeta
//! is a time constant (s), discretized exactly (`e_bar += (1 - exp(-h/zeta)) (e_y -
//! e_bar)`), `e_bar(0) = e_y(0) = 0`. The bandwidth of each channel is then the fuzzy
//! schedule of `|e_bar|` (eq 14).

use model::{Vector4, Vehicle, wrap_angle};

use super::fuzzy::FuzzyScheduler;

/// How the observer bandwidth is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bandwidth {
    /// A fixed bandwidth (rad/s) on every channel: FxLESO (5) and FxHESO (20).
    Fixed(f64),
    /// FAESO: bandwidth from the fuzzy schedule of the filtered innovation.
    Fuzzy {
        /// `|e_bar_y|` (m or rad) to bandwidth (rad/s).
        scheduler: FuzzyScheduler,
        /// Time constant zeta of eq (13) (s).
        zeta: f64,
    },
}

/// The observer's estimate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// `x1_hat`: pose (m, rad).
    pub pos: Vector4,
    /// `x2_hat`: earth-frame velocity (m/s, rad/s).
    pub vel: Vector4,
    /// `x3_hat = d_hat`: lumped disturbance as an acceleration (m/s^2, rad/s^2).
    pub disturbance: Vector4,
    /// Bandwidth in use on each channel (rad/s).
    pub bandwidth: Vector4,
    /// Filtered innovation `e_bar_y` (m, rad).
    pub innovation: Vector4,
}

/// One ESO per channel (x, y, z, psi), sharing the nominal model `f(x_hat)` of eq (9).
#[derive(Debug, Clone)]
pub struct Observer {
    vehicle: Vehicle,
    policy: Bandwidth,
    est: Estimate,
    started: bool,
}

impl Observer {
    /// An observer with the nominal model `vehicle`.
    pub fn new(vehicle: Vehicle, policy: Bandwidth) -> Self {
        Observer {
            vehicle,
            policy,
            est: Estimate::default(),
            started: false,
        }
    }

    /// Changes the bandwidth policy, keeping the estimate.
    pub fn set_policy(&mut self, policy: Bandwidth) {
        self.policy = policy;
    }

    /// Forgets the state; the next measurement re-initializes it.
    pub fn reset(&mut self) {
        self.started = false;
        self.est = Estimate::default();
    }

    /// The current estimate.
    #[inline]
    pub fn estimate(&self) -> &Estimate {
        &self.est
    }

    /// Whether a measurement has been taken in.
    pub fn started(&self) -> bool {
        self.started
    }

    /// `f(x_hat)` of eq (9) at the current estimate (m/s^2, rad/s^2).
    #[inline]
    pub fn drift(&self) -> Vector4 {
        self.vehicle.earth_drift(self.est.pos[3], &self.est.vel)
    }

    /// The measurement expected `dt` (s) after the last update under the earth-frame
    /// acceleration `u` (m/s^2, rad/s^2): the a-priori `y_hat` the next update compares
    /// with (the last estimate before the first measurement).
    #[inline]
    pub fn predict(&self, u: &Vector4, dt: f64) -> Vector4 {
        let e = &self.est;
        if !self.started {
            return e.pos;
        }
        let acc = e.disturbance + self.vehicle.earth_drift(e.pos[3], &e.vel) + u;
        e.pos + e.vel * dt + acc * (0.5 * dt * dt)
    }

    /// Moves the position estimate by `d` (m, rad), keeping velocity and disturbance:
    /// the sensor's frame moved for good.
    pub fn shift(&mut self, d: &Vector4) {
        self.est.pos += d;
    }

    /// Takes in the measurement `y` (m, rad) made `dt` (s) after the previous one;
    /// `u` is the earth-frame acceleration `M_eta^-1 tau` of the force applied over
    /// that interval (the `u` of eq 9 and 12).
    ///
    /// The first measurement initializes `x1_hat = y`, `x2_hat = x3_hat = 0`.
    #[inline]
    pub fn update(&mut self, y: &Vector4, u: &Vector4, dt: f64) {
        if !self.started {
            self.est = Estimate {
                pos: *y,
                bandwidth: Vector4::repeat(self.initial_bandwidth()),
                ..Default::default()
            };
            self.started = true;
            return;
        }
        let h = dt;
        let e = &mut self.est;
        let acc = e.disturbance + self.vehicle.earth_drift(e.pos[3], &e.vel) + u;
        let pos = e.pos + e.vel * h + acc * (0.5 * h * h);
        let vel = e.vel + acc * h;
        let mut innov = y - pos;
        innov[3] = wrap_angle(innov[3]);
        match self.policy {
            Bandwidth::Fixed(w) => e.bandwidth = Vector4::repeat(w),
            Bandwidth::Fuzzy { scheduler, zeta } => {
                let a = 1.0 - (-h / zeta).exp();
                e.innovation += (innov - e.innovation) * a;
                for i in 0..4 {
                    e.bandwidth[i] = scheduler.eval(e.innovation[i].abs());
                }
            }
        }
        for i in 0..4 {
            let [l1, l2, l3] = gains(e.bandwidth[i], h);
            e.pos[i] = pos[i] + l1 * innov[i];
            e.vel[i] = vel[i] + l2 * innov[i];
            e.disturbance[i] += l3 * innov[i];
        }
    }

    fn initial_bandwidth(&self) -> f64 {
        match self.policy {
            Bandwidth::Fixed(w) => w,
            Bandwidth::Fuzzy { scheduler, .. } => scheduler.eval(0.0),
        }
    }
}

/// Current-estimator gains placing the triple error pole at `exp(-w h)`.
#[inline]
pub fn gains(w: f64, h: f64) -> [f64; 3] {
    let beta = (-w * h).exp();
    let q = 1.0 - beta;
    [
        1.0 - beta * beta * beta,
        1.5 * q * q * (1.0 + beta) / h,
        q * q * q / (h * h),
    ]
}

#[cfg(test)]
mod tests {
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
            let add = |a: [f64; 3], b: [f64; 3], s: f64| {
                [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
            };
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
}
