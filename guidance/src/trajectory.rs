//! Reference trajectories: the desired pose and its first two derivatives.
//!
//! The dynamic surface controller needs `x1d` and `x1d_dot` (eq 19-20); the
//! sliding-mode baselines also need `x1d_ddot` (eq 36-37).

use model::Vector4;

/// Desired earth-frame pose `[x, y, z, psi]` (m, rad) and its derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    /// `x1d` (m, rad).
    pub pos: Vector4,
    /// `x1d_dot` (m/s, rad/s).
    pub vel: Vector4,
    /// `x1d_ddot` (m/s^2, rad/s^2).
    pub acc: Vector4,
}

impl Reference {
    /// A constant setpoint: zero velocity and acceleration.
    pub fn hold(pos: Vector4) -> Self {
        Reference {
            pos,
            ..Default::default()
        }
    }

    /// Checks that every component is finite.
    pub fn check_finite(&self) -> Result<(), crate::Error> {
        for (field, v) in [("pos", &self.pos), ("vel", &self.vel), ("acc", &self.acc)] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(crate::Error::NotFinite { field });
            }
        }
        Ok(())
    }
}

/// Anything that yields a reference as a function of time (s).
pub trait ReferenceSource {
    /// The reference at time `t` (s).
    fn sample(&self, t: f64) -> Reference;
}

/// The desired trajectory of eq (34), with analytic derivatives:
///
/// ```text
/// x_d   = sin(0.2 t)
/// y_d   = cos(0.1 t)
/// z_d   = sin(0.1 t) + 2 cos(0.2 t)
/// psi_d = 0.1 cos(0.1 t) - 0.1 sin(0.1 t)
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PaperTrajectory;

impl ReferenceSource for PaperTrajectory {
    #[inline]
    fn sample(&self, t: f64) -> Reference {
        let (s1, c1) = (0.1 * t).sin_cos();
        let (s2, c2) = (0.2 * t).sin_cos();
        Reference {
            pos: Vector4::new(s2, c1, s1 + 2.0 * c2, 0.1 * c1 - 0.1 * s1),
            vel: Vector4::new(
                0.2 * c2,
                -0.1 * s1,
                0.1 * c1 - 0.4 * s2,
                -0.01 * s1 - 0.01 * c1,
            ),
            acc: Vector4::new(
                -0.04 * s2,
                -0.01 * c1,
                -0.01 * s1 - 0.08 * c2,
                -0.001 * c1 + 0.001 * s1,
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let traj = PaperTrajectory;
        let h = 1e-5;
        for &t in &[0.0, 3.3, 17.0, 61.5] {
            let (a, b, c) = (traj.sample(t - h), traj.sample(t), traj.sample(t + h));
            assert!(((c.pos - a.pos) / (2.0 * h) - b.vel).norm() < 1e-8);
            assert!(((c.vel - a.vel) / (2.0 * h) - b.acc).norm() < 1e-8);
        }
    }

    #[test]
    fn starts_where_the_paper_says() {
        let r = PaperTrajectory.sample(0.0);
        assert_eq!(r.pos, Vector4::new(0.0, 1.0, 2.0, 0.1));
        assert!(r.check_finite().is_ok());
        let mut bad = r;
        bad.vel[2] = f64::NAN;
        assert!(bad.check_finite().is_err());
    }
}
