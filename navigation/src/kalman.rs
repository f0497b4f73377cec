//! The horizontal Kalman filter's algebra on `x = [n, e, u_h, v_h]`: position north
//! and east (m) and the horizontal velocity in the heading frame (m/s, forward and
//! starboard of the level vehicle). The heading enters as a known input through the
//! integrals `C = int cos(psi) dt`, `S = int sin(psi) dt` over a step, which makes the
//! position propagation exact for a constant heading-frame velocity through a turn.
//!
//! ```text
//! n' = n + C u - S v      e' = e + S u + C v      u' = u      v' = v
//! Q_pp = (q_p dt + q_v dt^3 / 3) I    Q_pv = q_v dt^2 / 2 Rbar    Q_vv = q_v dt I
//! ```
//! with `Rbar = [[C, -S], [S, C]] / dt` the step's mean rotation.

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

/// Propagates over `dt` seconds with the heading integrals `c`, `s` (s).
pub(crate) fn predict(x: &State, p: &Cov, dt: f64, c: f64, s: f64, q: Noise) -> (State, Cov) {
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
    let mut pn = f * p * f.transpose();
    let qpp = q.position * dt + q.velocity * dt * dt * dt / 3.0;
    let qvv = q.velocity * dt;
    // q_v dt^2/2 * Rbar = q_v dt/2 * [[c, -s], [s, c]].
    let k = q.velocity * dt / 2.0;
    let qpv = Matrix2::new(k * c, -k * s, k * s, k * c);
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
        let (xn, _) = predict(&x, &Cov::zeros(), 1.0, c, s, q);
        let n = 0.5 * r.sin() / r;
        let e = 0.5 * (1.0 - r.cos()) / r;
        assert!((xn[0] - n).abs() < 1e-15 && (xn[1] - e).abs() < 1e-15);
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
