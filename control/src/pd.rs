//! The PD baseline, eq (35).
//!
//! Printed as `tau = Kp e1 + Kd (x2_dot - x1d_dot)` with `e1 = x1 - x1d`: that is
//! positive feedback, and `x2_dot` is an acceleration. The only reading that is a PD
//! controller is `tau = -Kp e1 - Kd (x2 - x1d_dot)`, implemented here with the
//! observer's velocity estimate for `x2` (output feedback: velocity is not measured).
//! The output is the earth-frame generalized force (N, N m) directly, with the
//! paper's gains Kp = 1000, Kd = 2000 on every channel.

use guidance::Reference;
use model::Vector4;

use super::eso::Estimate;

/// Proportional-derivative control.
#[derive(Debug, Clone)]
pub struct Pd {
    kp: Vector4,
    kd: Vector4,
}

impl Pd {
    /// Gains Kp (N/m, N m/rad) and Kd (N s/m, N m s/rad).
    pub fn new(kp: Vector4, kd: Vector4) -> Self {
        Pd { kp, kd }
    }

    /// Earth-frame force (N, N m).
    #[inline]
    pub fn force(&self, e1: &Vector4, r: &Reference, est: &Estimate) -> Vector4 {
        -self.kp.component_mul(e1) - self.kd.component_mul(&(est.vel - r.vel))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pd_by_hand() {
        let pd = Pd::new(Vector4::repeat(1000.0), Vector4::repeat(2000.0));
        let r = Reference {
            vel: Vector4::new(0.2, 0.0, -0.1, 0.0),
            ..Default::default()
        };
        let est = Estimate {
            vel: Vector4::new(0.1, 0.05, -0.1, 0.01),
            ..Default::default()
        };
        let f = pd.force(&Vector4::new(0.01, -0.02, 0.0, 0.001), &r, &est);
        // -1000 e1 - 2000 (v_hat - v_d)
        let expect = Vector4::new(-10.0 + 200.0, 20.0 - 100.0, 0.0, -1.0 - 20.0);
        assert!((f - expect).norm() < 1e-9, "{f}");
    }
}
