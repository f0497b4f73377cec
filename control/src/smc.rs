//! Super-twisting sliding-mode baselines: STSMC (eq 36) and ASTSMC (eq 37-38).
//!
//! Both use `s = x2_hat - x1d' + K1 e1` and the earth-frame force
//! `tau = M_eta (-K1 (x2_hat - x1d') - e1 + x1d'' - tau_ST) + C_eta x2_hat + D_eta x2_hat + g`,
//! which equals `M_eta (a - f(x_hat))` with `a` the bracket: the law returns the
//! acceleration `a - f_hat` and the caller multiplies by `M_eta`.
//!
//! `tau_ST = K2 |s|^(1/2) sgn(s) + v` with `v' = K3 sgn(s)`; for constant K3 this is the
//! `K3 int sgn(s) dt` of eq (36).
//!
//! # ASTSMC, eq (38) reconstructed
//! The printed eq (38) lost its derivative and its lower branch's meaning. It is the
//! adaptive-gain super-twisting law of Shtessel, Taleb and Plestan, "A novel
//! adaptive-gain supertwisting sliding mode controller", Automatica 48 (2012)
//! 759-769, eq (10)-(11), which the paper cites as \[17\]:
//!
//! ```text
//! k2' = omega sqrt(gamma / 2) sgn(|s| - mu)   if k2 > k_m
//! k2' = eta                                   if k2 <= k_m
//! k3  = 2 epsilon k2 + beta + 4 epsilon^2
//! ```
//!
//! (the paper's zeta is Shtessel's gamma1, its beta Shtessel's lambda). With the
//! adaptive K3 the integral is `v' = k3(t) sgn(s)` as in Shtessel's `v' = -beta sgn(s)`.
//! The paper gives no value for eta, "a small positive constant" in Shtessel et al.;
//! this implementation takes eta = omega sqrt(gamma/2) (= 5 with the paper's omega = 5,
//! gamma = 2), the same rate as the other branch. eta only acts while k2 sits at its
//! floor k_m = 0.1, where it pushes k2 back above k_m within one step; any eta of that
//! order gives the same results.
//!
//! # Anti-windup
//! Both laws integrate: `v` and, in ASTSMC, `k2`. Where the thrusters could not give the
//! last command on an axis (`limited`, the sign of commanded minus achieved force, from
//! the allocation), `v` does not integrate in the direction that would push that axis
//! further into the limit, and `k2` does not grow (conditional integration): what
//! saturation took away is not integrated, so the law does not overshoot once the
//! thrusters can follow again. Without saturation (the paper's frame) nothing changes.

use guidance::Reference;
use model::Vector4;

use super::eso::Estimate;

/// The adaptation law of eq (38).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adaptation {
    /// omega (1/s^2 scale of the k2 rate).
    pub omega: f64,
    /// gamma (the paper's zeta).
    pub gamma: f64,
    /// mu: boundary-layer width on |s|.
    pub mu: f64,
    /// epsilon.
    pub epsilon: f64,
    /// beta (Shtessel's lambda).
    pub beta: f64,
    /// k_m: floor of k2.
    pub k_min: f64,
    /// eta: rate of k2 at its floor.
    pub eta: f64,
}

impl Adaptation {
    #[inline]
    fn k3(&self, k2: f64) -> f64 {
        2.0 * self.epsilon * k2 + self.beta + 4.0 * self.epsilon * self.epsilon
    }
}

/// STSMC (no adaptation) or ASTSMC.
#[derive(Debug, Clone)]
pub struct SuperTwisting {
    k1: Vector4,
    k2: Vector4,
    k3: Vector4,
    k2_initial: Vector4,
    k3_initial: Vector4,
    v: Vector4,
    adapt: Option<Adaptation>,
}

#[inline]
fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl SuperTwisting {
    /// STSMC with fixed gains K1, K2, K3.
    pub fn fixed(k1: Vector4, k2: Vector4, k3: Vector4) -> Self {
        Self::with(k1, k2, k3, None)
    }

    /// ASTSMC with gain K1, initial k2 and the adaptation law.
    pub fn adaptive(k1: Vector4, k2_initial: f64, adapt: Adaptation) -> Self {
        let k2 = Vector4::repeat(k2_initial);
        Self::with(k1, k2, k2.map(|k| adapt.k3(k)), Some(adapt))
    }

    fn with(k1: Vector4, k2: Vector4, k3: Vector4, adapt: Option<Adaptation>) -> Self {
        SuperTwisting {
            k1,
            k2,
            k3,
            k2_initial: k2,
            k3_initial: k3,
            v: Vector4::zeros(),
            adapt,
        }
    }

    /// Whether the gains adapt (ASTSMC).
    pub fn is_adaptive(&self) -> bool {
        self.adapt.is_some()
    }

    /// New gains; the integral and, for ASTSMC, the adapted gains are kept (only the new
    /// initial value is remembered for the next reset).
    pub fn set_gains(&mut self, k1: Vector4, k2: Vector4, k3: Vector4, adapt: Option<Adaptation>) {
        self.k1 = k1;
        match adapt {
            None => {
                self.k2 = k2;
                self.k3 = k3;
                self.k2_initial = k2;
                self.k3_initial = k3;
            }
            Some(a) => {
                self.k2_initial = k2;
                self.k3_initial = k2.map(|k| a.k3(k));
                self.k3 = self.k2.map(|k| a.k3(k));
            }
        }
        self.adapt = adapt;
    }

    /// Restores the initial gains and clears the integral.
    pub fn reset(&mut self) {
        self.k2 = self.k2_initial;
        self.k3 = self.k3_initial;
        self.v = Vector4::zeros();
    }

    /// Current K2 gains.
    pub fn k2(&self) -> Vector4 {
        self.k2
    }

    /// The acceleration command `a - f_hat` (m/s^2, rad/s^2); see the module doc.
    #[inline]
    pub fn accel(
        &mut self,
        e1: &Vector4,
        r: &Reference,
        est: &Estimate,
        f_hat: &Vector4,
        h: f64,
        limited: &Vector4,
    ) -> Vector4 {
        let vel_err = est.vel - r.vel;
        let s = vel_err + self.k1.component_mul(e1);
        let mut tau_st = Vector4::zeros();
        for i in 0..4 {
            tau_st[i] = self.k2[i] * s[i].abs().sqrt() * sgn(s[i]) + self.v[i];
        }
        let a = -self.k1.component_mul(&vel_err) - e1 + r.acc - tau_st;
        for i in 0..4 {
            // `v` enters the command with a minus sign: its step pushes axis i by
            // -sgn(s); not while that is further into the axis's limit.
            if limited[i] == 0.0 || -sgn(s[i]) != limited[i] {
                self.v[i] += h * self.k3[i] * sgn(s[i]);
            }
            if let Some(ad) = &self.adapt {
                let rate = if self.k2[i] > ad.k_min {
                    ad.omega * (0.5 * ad.gamma).sqrt() * sgn(s[i].abs() - ad.mu)
                } else {
                    ad.eta
                };
                let rate = if limited[i] != 0.0 {
                    rate.min(0.0)
                } else {
                    rate
                };
                self.k2[i] = (self.k2[i] + h * rate).max(0.0);
                self.k3[i] = ad.k3(self.k2[i]);
            }
        }
        a - f_hat
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> (Vector4, Reference, Estimate, Vector4) {
        let e1 = Vector4::new(0.1, -0.3, 0.0, 0.02);
        let r = Reference {
            vel: Vector4::new(0.2, 0.0, 0.0, 0.0),
            acc: Vector4::new(0.01, 0.0, 0.0, 0.0),
            ..Default::default()
        };
        let est = Estimate {
            vel: Vector4::new(0.05, 0.0, 0.0, 0.0),
            ..Default::default()
        };
        (e1, r, est, Vector4::new(-0.1, 0.0, 0.0, 0.0))
    }

    /// eq (36) by hand on the x channel: s = (0.05 - 0.2) + 0.1 = -0.05,
    /// tau_ST = 3 sqrt(0.05) (-1) = -0.67082, a = 0.15 - 0.1 + 0.01 + 0.67082.
    #[test]
    fn stsmc_by_hand() {
        let (e1, r, est, f_hat) = inputs();
        let mut st = SuperTwisting::fixed(
            Vector4::repeat(1.0),
            Vector4::repeat(3.0),
            Vector4::repeat(10.0),
        );
        let h = 1e-3;
        let tau_st = -3.0 * 0.05f64.sqrt();
        let a = 0.15 - 0.1 + 0.01 - tau_st;
        let u = st.accel(&e1, &r, &est, &f_hat, h, &Vector4::zeros());
        assert!((u[0] - (a + 0.1)).abs() < 1e-12, "{u}");
        // The integral took one step of K3 sgn(s) h = -0.01.
        let u2 = st.accel(&e1, &r, &est, &f_hat, h, &Vector4::zeros());
        assert!((u2[0] - (u[0] + 0.01)).abs() < 1e-12);
        // Channel y: s = -0.3 alone: tau_ST = -3 sqrt(0.3), a = 0.3 + 3 sqrt(0.3).
        assert!((u[1] - (0.3 + 3.0 * 0.3f64.sqrt())).abs() < 1e-12);
        // Channel z: s = 0, sgn(0) = 0: nothing.
        assert_eq!(u[2], 0.0);
    }

    fn adaptation() -> Adaptation {
        Adaptation {
            omega: 5.0,
            gamma: 2.0,
            mu: 0.1,
            epsilon: 1.0,
            beta: 1.0,
            k_min: 0.1,
            eta: 5.0,
        }
    }

    /// eq (38): k2 falls at omega sqrt(gamma/2) = 5 /s inside the boundary layer,
    /// rises outside it, is pushed up at eta on its floor; k3 = 2 k2 + 1 + 4.
    #[test]
    fn astsmc_adaptation_by_hand() {
        let (e1, r, est, f_hat) = inputs();
        let h = 1e-3;
        let mut st = SuperTwisting::adaptive(Vector4::repeat(1.8), 5.0, adaptation());
        st.accel(&e1, &r, &est, &f_hat, h, &Vector4::zeros());
        let k2 = st.k2();
        // x: s = -0.15 + 0.18 = 0.03 < mu: falls. y: s = -0.54, outside: rises.
        assert!((k2[0] - (5.0 - 5.0 * h)).abs() < 1e-12);
        assert!((k2[1] - (5.0 + 5.0 * h)).abs() < 1e-12);
        assert!((st.k3[1] - (2.0 * k2[1] + 5.0)).abs() < 1e-12);
        // The integral used k3(0) = 15: v_y = 15 h sgn(-0.54).
        assert!((st.v[1] + 15.0 * h).abs() < 1e-12);
        let mut floor = SuperTwisting::adaptive(Vector4::repeat(1.8), 0.1, adaptation());
        floor.accel(&e1, &r, &est, &f_hat, h, &Vector4::zeros());
        assert!((floor.k2()[0] - (0.1 + 5.0 * h)).abs() < 1e-12);
    }

    /// Anti-windup: on an axis the thrusters could not follow, `v` does not integrate
    /// further into the limit (it still may out of it) and `k2` does not grow.
    #[test]
    fn saturation_is_not_integrated() {
        let (e1, r, est, f_hat) = inputs();
        let h = 1e-3;
        // y: s = -0.54, so v_y steps by -k3 h and pushes the command up (+). Limited
        // upwards (+1): frozen; limited downwards (-1): it goes on.
        let mut up = SuperTwisting::adaptive(Vector4::repeat(1.8), 5.0, adaptation());
        up.accel(&e1, &r, &est, &f_hat, h, &Vector4::new(0.0, 1.0, 0.0, 0.0));
        assert_eq!(up.v[1], 0.0);
        assert_eq!(up.k2()[1], 5.0, "k2 does not grow while limited");
        let mut down = SuperTwisting::adaptive(Vector4::repeat(1.8), 5.0, adaptation());
        down.accel(&e1, &r, &est, &f_hat, h, &Vector4::new(0.0, -1.0, 0.0, 0.0));
        assert!((down.v[1] + 15.0 * h).abs() < 1e-12);
        // x (inside the boundary layer) may still fall while limited.
        assert!(up.k2()[0] < 5.0);
    }
}
