//! Dynamic surface control, eq (19)-(24): FADSC (fuzzy filter) and DSC (fixed filter).
//!
//! # The filter of eq (21): rho is a bandwidth, not a time constant
//! The paper writes the filter as `rho x2d' + x2d = sigma2`, calls rho a time
//! constant, and then asks for a *large* rho when the filtering error is large "to
//! obtain a rapid convergence", with rho in [10, 100] (DSC+ESO: 20). Read literally,
//! a 10-100 s time constant would make the virtual velocity lag its command by tens
//! of seconds, and the outer loop (`e1' = -k1 e1 + e2 + e_sigma`) would become a
//! lightly damped oscillator of period ~20 s: no tracking at all. Both the stated
//! intent (large rho = fast) and the magnitudes (DSC filter time constants are
//! typically 0.01-0.1 s, e.g. in the ESO-based DSC of the paper's ref. \[20\]) say that
//! rho is the filter *bandwidth*: `x2d' = rho (sigma2 - x2d)`, time constant 1/rho.
//! That is what is implemented, for FADSC and DSC alike. Discretization: `x2d' `
//! uses the current `sigma2`, and the state advances by the exact solution over the
//! step with `sigma2` held (`x2d += (1 - exp(-rho h)) (sigma2 - x2d)`).
//!
//! # The k2 term of eq (25)
//! Substituting eq (24) into eq (23) gives `e2' = f - f_hat + x3_tilde - k2 e2 + k2
//! x2_tilde`, because the law feeds back the *estimated* velocity: `x2_hat - x2d = e2 -
//! x2_tilde`. With `x2_tilde = w eps2` that is the `k2 w eps2` of eq (27); the `k2 w
//! e2` printed in eq (25) is a typo for it. The law implemented is eq (24) as printed
//! (feedback of `x2_hat`), for FADSC and DSC alike; the typo changes nothing but the
//! proof's bookkeeping.

use guidance::Reference;
use model::Vector4;

use super::eso::Estimate;
use super::fuzzy::FuzzyScheduler;

/// How the filter bandwidth rho of eq (21) is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Filter {
    /// Fixed rho (1/s): DSC+ESO.
    Fixed(f64),
    /// FADSC: rho from the fuzzy schedule of `|e_sigma|` (eq 22).
    Fuzzy(FuzzyScheduler),
}

/// State and gains of the dynamic surface controller.
#[derive(Debug, Clone)]
pub struct Dsc {
    k1: Vector4,
    k2: Vector4,
    filter: Filter,
    x2d: Vector4,
    rho: Vector4,
    started: bool,
}

impl Dsc {
    /// A controller with gains k1, k2 (1/s) and the filter policy.
    pub fn new(k1: Vector4, k2: Vector4, filter: Filter) -> Self {
        Dsc {
            k1,
            k2,
            filter,
            x2d: Vector4::zeros(),
            rho: Vector4::zeros(),
            started: false,
        }
    }

    /// New gains and filter policy; the filter state is kept.
    pub fn set_gains(&mut self, k1: Vector4, k2: Vector4, filter: Filter) {
        self.k1 = k1;
        self.k2 = k2;
        self.filter = filter;
    }

    /// Forgets the filter state.
    pub fn reset(&mut self) {
        self.started = false;
    }

    /// The measurement's past corrected by `d_pos` (m, rad; see
    /// [`crate::eso::Observer::correct`]): the filter state moves with the input it
    /// would have had, `x2d -= k1 d_pos`, so that the correction reaches the law as
    /// the proportional action of the cascade (`k1 k2 d_pos`) and not through the
    /// filter's derivative (`rho k1 d_pos`, 90 m/s^2 for a 0.3 m fix at rho = 100).
    /// Exact when the error corrected was constant over the filter's time constant
    /// (`1/rho`, 0.01-0.1 s; a fix corrects the last 0.5 s or more).
    pub fn correct(&mut self, d_pos: &Vector4) {
        if self.started {
            self.x2d -= self.k1.component_mul(d_pos);
        }
    }

    /// Filter bandwidth rho in use on each channel (1/s).
    pub fn rho(&self) -> Vector4 {
        self.rho
    }

    /// Eq (20)-(24): the earth-frame acceleration command `u` (m/s^2, rad/s^2) for the
    /// tracking error `e1 = y - x1d`, the estimate, and `f_hat = f(x_hat)`.
    #[inline]
    pub fn accel(
        &mut self,
        e1: &Vector4,
        r: &Reference,
        est: &Estimate,
        f_hat: &Vector4,
        h: f64,
    ) -> Vector4 {
        let sigma2 = r.vel - self.k1.component_mul(e1);
        if !self.started {
            self.x2d = sigma2;
            self.started = true;
        }
        let e_sigma = self.x2d - sigma2;
        match self.filter {
            Filter::Fixed(rho) => self.rho = Vector4::repeat(rho),
            Filter::Fuzzy(s) => {
                for i in 0..4 {
                    self.rho[i] = s.eval(e_sigma[i].abs());
                }
            }
        }
        let x2d_dot = self.rho.component_mul(&(sigma2 - self.x2d));
        let u = -f_hat - est.disturbance - self.k2.component_mul(&(est.vel - self.x2d)) + x2d_dot;
        for i in 0..4 {
            self.x2d[i] += (1.0 - (-self.rho[i] * h).exp()) * (sigma2[i] - self.x2d[i]);
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est() -> Estimate {
        Estimate {
            vel: Vector4::new(0.05, 0.3, -0.1, 0.0),
            disturbance: Vector4::new(0.5, -0.2, 0.1, 0.0),
            ..Default::default()
        }
    }

    fn reference() -> Reference {
        Reference {
            vel: Vector4::new(0.2, 0.0, -0.1, 0.01),
            ..Default::default()
        }
    }

    const F_HAT: Vector4 = Vector4::new(-0.1, 0.05, 0.2, 0.0);

    fn gains() -> (Vector4, Vector4) {
        (
            Vector4::new(3.0, 2.0, 2.0, 2.0),
            Vector4::new(20.0, 5.0, 5.0, 5.0),
        )
    }

    /// Values worked out by hand from eq (20)-(24) with the filter read as a bandwidth.
    #[test]
    fn fixed_filter_by_hand() {
        let (k1, k2) = gains();
        let mut dsc = Dsc::new(k1, k2, Filter::Fixed(20.0));
        let h = 1e-3;
        // sigma2 = x1d' - k1 e1 = [-0.1, 0.4, -0.2, -0.01]; first step: x2d = sigma2.
        let e1 = Vector4::new(0.1, -0.2, 0.05, 0.01);
        let u = dsc.accel(&e1, &reference(), &est(), &F_HAT, h);
        let expect = Vector4::new(-3.4, 0.65, -0.8, -0.05);
        assert!((u - expect).norm() < 1e-12, "{u}");
        assert_eq!(dsc.rho(), Vector4::repeat(20.0));
        // Second step, x error gone: sigma2_x = 0.2, e_sigma_x = -0.3, x2d_dot_x = 6,
        // u_x = 0.1 - 0.5 - 20 (0.05 + 0.1) + 6 = 2.6.
        let e1 = Vector4::new(0.0, -0.2, 0.05, 0.01);
        let u = dsc.accel(&e1, &reference(), &est(), &F_HAT, h);
        assert!((u[0] - 2.6).abs() < 1e-12, "{u}");
        assert!((u.fixed_rows::<3>(1) - expect.fixed_rows::<3>(1)).norm() < 1e-12);
        // x2d_x advanced by (1 - e^-0.02) * 0.3 towards sigma2_x.
        let u = dsc.accel(&e1, &reference(), &est(), &F_HAT, h);
        let x2d = -0.1 + (1.0 - (-0.02f64).exp()) * 0.3;
        let expect_x = 0.1 - 0.5 - 20.0 * (0.05 - x2d) + 20.0 * (0.2 - x2d);
        assert!((u[0] - expect_x).abs() < 1e-12);
    }

    #[test]
    fn fuzzy_filter_by_hand() {
        let (k1, k2) = gains();
        let s = FuzzyScheduler::new([0.02, 0.1], [10.0, 100.0], "t").unwrap();
        let mut dsc = Dsc::new(k1, k2, Filter::Fuzzy(s));
        let h = 1e-3;
        dsc.accel(
            &Vector4::new(0.1, -0.2, 0.05, 0.01),
            &reference(),
            &est(),
            &F_HAT,
            h,
        );
        // |e_sigma| = 0 saturates to 0.02: VS alone, rho = 10 + 90/12 = 17.5.
        assert!((dsc.rho() - Vector4::repeat(17.5)).norm() < 1e-12);
        let u = dsc.accel(
            &Vector4::new(0.0, -0.2, 0.05, 0.01),
            &reference(),
            &est(),
            &F_HAT,
            h,
        );
        // |e_sigma_x| = 0.3 saturates to 0.1: VL alone, rho = 100 - 7.5 = 92.5.
        assert!((dsc.rho()[0] - 92.5).abs() < 1e-12);
        assert!((u[0] - (0.1 - 0.5 - 3.0 + 92.5 * 0.3)).abs() < 1e-12, "{u}");
    }
}
