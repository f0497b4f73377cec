//! The horizontal Kalman filter's algebra on `x = [n, e, u_h, v_h]`: position north
//! and east (m) and the horizontal velocity in the heading frame (m/s, forward and
//! starboard of the level vehicle). A step's inputs ([`Inputs`]) are accumulated from
//! the IMU samples: its length, the heading integrals `C = int cos(psi) dt`,
//! `S = int sin(psi) dt`, the heading at its start and its change, and the integrals
//! of the levelled horizontal acceleration (earth frame).
//!
//! Constant velocity (`accel_aided = false`): the heading-frame velocity is constant,
//! exact through a turn at constant surge and sway:
//! ```text
//! n' = n + C u - S v      e' = e + S u + C v      u' = u      v' = v
//! Q_pp = (q_p dt + q_v dt^3 / 3) I    Q_pv = q_v dt^2 / 2 Rbar    Q_vv = q_v dt I
//! ```
//! with `Rbar = [[C, -S], [S, C]] / dt` the step's mean rotation.
//!
//! Accelerometer-aided (`accel_aided = true`): the earth-frame velocity changes by the
//! measured acceleration, `dV = int A dt`, `dP = int int A dt dt` (`A` the levelled
//! specific force plus gravity, north and east), and the heading frame turns by
//! `dpsi` over the step (that is `u_dot = a_u + r v`, `v_dot = a_v - r u`, integrated
//! exactly for any yaw rate):
//! ```text
//! p' = p + dt R(psi0) [u, v] + dP      [u', v'] = R(psi0 + dpsi)^T (R(psi0) [u, v] + dV)
//! Q_pp = (q_p dt + q_v dt^3 / 3) I    Q_pv = q_v dt^2 / 2 R(psi0 + dpsi)    Q_vv = q_v dt I
//! ```
//! exact for a piecewise-constant `A` (per IMU interval); `q_v` is then the
//! accelerometer's error, not the vehicle's manoeuvres. Both discretizations compose:
//! a step split in two ([`Inputs::split`]) gives the whole step's `F` and `Q`.

use nalgebra::{Matrix2, Matrix4, Vector2, Vector4};

use crate::gate::cap_covariance;

/// [n, e, u_h, v_h].
pub(crate) type State = Vector4<f64>;
/// Its covariance.
pub(crate) type Cov = Matrix4<f64>;

/// Largest variance kept per state (m^2, m^2/s^2).
const MAX_VAR: f64 = 1e12;

/// Process noise densities.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Noise {
    /// q_p (m^2/s).
    pub(crate) position: f64,
    /// q_v (m^2/s^3).
    pub(crate) velocity: f64,
}

/// The inputs of one step, accumulated from the IMU samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Inputs {
    /// Length (s).
    pub(crate) dt: f64,
    /// `int cos(psi) dt`, `int sin(psi) dt` (s).
    pub(crate) c: f64,
    pub(crate) s: f64,
    /// Heading at the start (rad) and its change over the step (rad, unwrapped).
    pub(crate) psi0: f64,
    pub(crate) dpsi: f64,
    /// `int A dt` (m/s) and `int int A dt dt` (m), north and east, from the start.
    pub(crate) dv: [f64; 2],
    pub(crate) dp: [f64; 2],
    /// `int q_a dt` (m^2/s^2): the acceleration's extra noise density integrated
    /// over the step (the attitude's; aided model only).
    pub(crate) qa: f64,
}

impl Inputs {
    /// An empty interval starting at heading `psi0`.
    pub(crate) fn at_heading(psi0: f64) -> Self {
        Inputs {
            psi0,
            ..Inputs::default()
        }
    }

    /// Extends the interval by `h` seconds at the mid-point heading `psi_mid`, the
    /// heading changing by `dpsi`, under the earth-frame horizontal acceleration `a`
    /// (m/s^2, held over the interval).
    pub(crate) fn extend(&mut self, h: f64, psi_mid: f64, dpsi: f64, a: [f64; 2], qa: f64) {
        let (s, c) = psi_mid.sin_cos();
        self.dt += h;
        self.qa += qa * h;
        self.c += c * h;
        self.s += s * h;
        self.dpsi += dpsi;
        for (i, a) in a.iter().enumerate() {
            self.dp[i] += self.dv[i] * h + a * h * h / 2.0;
            self.dv[i] += a * h;
        }
    }

    /// The first `frac` of the step and the rest, the integrals in proportion (exact
    /// for a constant heading rate and acceleration); the two compose to the whole.
    pub(crate) fn split(&self, frac: f64) -> (Inputs, Inputs) {
        let g = 1.0 - frac;
        let dt1 = self.dt * frac;
        let first = Inputs {
            dt: dt1,
            c: self.c * frac,
            s: self.s * frac,
            psi0: self.psi0,
            dpsi: self.dpsi * frac,
            dv: self.dv.map(|v| v * frac),
            dp: self.dp.map(|p| p * frac * frac),
            qa: self.qa * frac,
        };
        let dt2 = self.dt - dt1;
        let second = Inputs {
            dt: dt2,
            c: self.c * g,
            s: self.s * g,
            psi0: self.psi0 + first.dpsi,
            dpsi: self.dpsi - first.dpsi,
            qa: self.qa - first.qa,
            dv: [self.dv[0] - first.dv[0], self.dv[1] - first.dv[1]],
            dp: [
                self.dp[0] - first.dp[0] - first.dv[0] * dt2,
                self.dp[1] - first.dp[1] - first.dv[1] * dt2,
            ],
        };
        (first, second)
    }
}

/// Propagates over one step: constant heading-frame velocity, or accelerometer-aided
/// (`aided`); see the module's equations.
pub(crate) fn predict(x: &State, p: &Cov, inp: &Inputs, q: Noise, aided: bool) -> (State, Cov) {
    let dt = inp.dt;
    let q = if aided && dt > 0.0 {
        Noise {
            velocity: q.velocity + inp.qa / dt,
            ..q
        }
    } else {
        q
    };
    let (xn, f, qpv) = if aided {
        let (s0, c0) = inp.psi0.sin_cos();
        let (s1, c1) = (inp.psi0 + inp.dpsi).sin_cos();
        let (sd, cd) = inp.dpsi.sin_cos();
        // Earth-frame velocity at the start, then at the end.
        let vn0 = c0 * x[2] - s0 * x[3];
        let ve0 = s0 * x[2] + c0 * x[3];
        let (vn1, ve1) = (vn0 + inp.dv[0], ve0 + inp.dv[1]);
        let xn = State::new(
            x[0] + dt * vn0 + inp.dp[0],
            x[1] + dt * ve0 + inp.dp[1],
            c1 * vn1 + s1 * ve1,
            -s1 * vn1 + c1 * ve1,
        );
        // R(psi0 + dpsi)^T R(psi0) = R(-dpsi).
        let f = Matrix4::new(
            1.0,
            0.0,
            dt * c0,
            -dt * s0, //
            0.0,
            1.0,
            dt * s0,
            dt * c0, //
            0.0,
            0.0,
            cd,
            sd, //
            0.0,
            0.0,
            -sd,
            cd,
        );
        let k = q.velocity * dt * dt / 2.0;
        (xn, f, Matrix2::new(k * c1, -k * s1, k * s1, k * c1))
    } else {
        let (c, s) = (inp.c, inp.s);
        let xn = State::new(
            x[0] + c * x[2] - s * x[3],
            x[1] + s * x[2] + c * x[3],
            x[2],
            x[3],
        );
        let f = Matrix4::new(
            1.0, 0.0, c, -s, //
            0.0, 1.0, s, c, //
            0.0, 0.0, 1.0, 0.0, //
            0.0, 0.0, 0.0, 1.0,
        );
        // q_v dt^2/2 * Rbar = q_v dt/2 * [[c, -s], [s, c]].
        let k = q.velocity * dt / 2.0;
        (xn, f, Matrix2::new(k * c, -k * s, k * s, k * c))
    };
    let mut pn = f * p * f.transpose();
    let qpp = q.position * dt + q.velocity * dt * dt * dt / 3.0;
    let qvv = q.velocity * dt;
    pn[(0, 0)] += qpp;
    pn[(1, 1)] += qpp;
    pn[(2, 2)] += qvv;
    pn[(3, 3)] += qvv;
    for i in 0..2 {
        for j in 0..2 {
            pn[(i, 2 + j)] += qpv[(i, j)];
            pn[(2 + j, i)] += qpv[(i, j)];
        }
    }
    pn = (pn + pn.transpose()) * 0.5;
    cap_covariance(&mut pn, MAX_VAR);
    (xn, pn)
}

/// Innovation `z - H x` and its covariance `H P H^T + var I` for a measurement of the
/// states `at..at + 2` (0: position, 2: velocity).
pub(crate) fn innovation(
    x: &State,
    p: &Cov,
    at: usize,
    z: [f64; 2],
    var: f64,
) -> (Vector2<f64>, Matrix2<f64>) {
    let nu = Vector2::new(z[0] - x[at], z[1] - x[at + 1]);
    let s = p.fixed_view::<2, 2>(at, at) + Matrix2::identity() * var;
    (nu, s)
}

/// `nu^T S^-1 nu`; infinite when `S` is singular.
pub(crate) fn nis(nu: &Vector2<f64>, s: &Matrix2<f64>) -> f64 {
    match s.try_inverse() {
        Some(si) => (nu.transpose() * si * nu)[0],
        None => f64::INFINITY,
    }
}

/// Kalman update with a direct measurement of the states `at..at + 2`.
pub(crate) fn update(x: &mut State, p: &mut Cov, at: usize, z: [f64; 2], var: f64) {
    let (nu, s) = innovation(x, p, at, z, var);
    let Some(si) = s.try_inverse() else {
        return;
    };
    let pht = p.fixed_view::<4, 2>(0, at).into_owned();
    let k = pht * si;
    *x += k * nu;
    *p -= k * pht.transpose();
    *p = (*p + p.transpose()) * 0.5;
}

/// Resets the states `at..at + 2` to `z` with variance `var`, uncorrelated.
pub(crate) fn reset(x: &mut State, p: &mut Cov, at: usize, z: [f64; 2], var: f64) {
    x[at] = z[0];
    x[at + 1] = z[1];
    for i in at..at + 2 {
        for j in 0..4 {
            p[(i, j)] = 0.0;
            p[(j, i)] = 0.0;
        }
        p[(i, i)] = var;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predict_integrates_a_turn_exactly_for_constant_heading_frame_velocity() {
        // Heading psi(t) = r t over 1 s at u = 0.5 m/s: the exact arc.
        let r: f64 = 0.3;
        let (c, s) = ((r).sin() / r, (1.0 - r.cos()) / r);
        let x = State::new(0.0, 0.0, 0.5, 0.0);
        let q = Noise {
            position: 0.0,
            velocity: 0.0,
        };
        let inp = Inputs {
            dt: 1.0,
            c,
            s,
            ..Inputs::default()
        };
        let (xn, _) = predict(&x, &Cov::zeros(), &inp, q, false);
        let n = 0.5 * r.sin() / r;
        let e = 0.5 * (1.0 - r.cos()) / r;
        assert!((xn[0] - n).abs() < 1e-15 && (xn[1] - e).abs() < 1e-15);
    }

    /// The same turn, 0.5 rad/s at 0.5 m/s for 1 s, from the accelerometer: the
    /// centripetal acceleration `r u` sideways, integrated per 4 ms IMU interval.
    #[test]
    fn aided_predict_follows_a_turn_from_the_centripetal_acceleration() {
        let (r, u, h) = (0.5_f64, 0.5, 0.004);
        let mut inp = Inputs::at_heading(0.0);
        for k in 0..250 {
            let psi_mid = r * h * (k as f64 + 0.5);
            // Earth-frame centripetal acceleration r u, to starboard of the heading.
            let a = [-r * u * psi_mid.sin(), r * u * psi_mid.cos()];
            inp.extend(h, psi_mid, r * h, a, 0.0);
        }
        let q = Noise {
            position: 0.0,
            velocity: 0.0,
        };
        let x = State::new(0.0, 0.0, u, 0.0);
        let (xn, _) = predict(&x, &Cov::zeros(), &inp, q, true);
        let n = u * r.sin() / r;
        let e = u * (1.0 - r.cos()) / r;
        // Second order in r h per interval: ~1e-4 m of 1 m, ~1e-4 m/s.
        assert!((xn[0] - n).abs() < 2e-4 && (xn[1] - e).abs() < 2e-4, "{xn}");
        assert!((xn[2] - u).abs() < 2e-4 && xn[3].abs() < 2e-4, "{xn}");
    }

    /// A split step composes to the whole: state and covariance.
    #[test]
    fn a_split_step_composes_to_the_whole() {
        let mut inp = Inputs::at_heading(0.4);
        for k in 0..5 {
            inp.extend(0.004, 0.4 + 0.001 * k as f64, 0.001, [0.2, -0.1], 0.0);
        }
        let q = Noise {
            position: 1e-4,
            velocity: 1e-3,
        };
        let x = State::new(1.0, 2.0, 0.5, 0.1);
        let p = Cov::identity() * 0.01;
        let (xw, pw) = predict(&x, &p, &inp, q, true);
        let (a, b) = inp.split(0.35);
        let (x1, p1) = predict(&x, &p, &a, q, true);
        let (x2, p2) = predict(&x1, &p1, &b, q, true);
        assert!((xw - x2).norm() < 1e-6, "{xw} vs {x2}");
        assert!((pw - p2).norm() < 1e-12, "{pw} vs {p2}");
    }

    #[test]
    fn update_shrinks_and_reset_decorrelates() {
        let mut x = State::zeros();
        let mut p = Cov::identity();
        update(&mut x, &mut p, 0, [1.0, 0.0], 1.0);
        assert!((x[0] - 0.5).abs() < 1e-12 && (p[(0, 0)] - 0.5).abs() < 1e-12);
        p[(0, 2)] = 0.1;
        p[(2, 0)] = 0.1;
        reset(&mut x, &mut p, 0, [3.0, 4.0], 0.04);
        assert_eq!((x[0], x[1], p[(0, 2)], p[(0, 0)]), (3.0, 4.0, 0.0, 0.04));
    }
}
