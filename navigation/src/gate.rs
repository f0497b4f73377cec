//! The re-acquisition rule shared by every gated input.
//!
//! A gate refuses a sample whose normalized innovation squared `d2 = nu^T S^-1 nu`
//! exceeds its threshold. Refusals do not update the state, so its covariance keeps
//! growing and the gate widens by itself. On top of that, a run of consecutive
//! refusals whose innovations agree with each other is the sensor's new truth (a
//! real jump: a re-surveyed transponder, a moved origin, a heading disturbance that
//! went away): once the run has `n` members, the state is reset to the last one.
//! Two consecutive refused innovations agree when
//! `|nu_k - nu_(k-1)|^2 <= chi2 * (r_k + r_(k-1))`, with `r` the measurement variance
//! per axis and `chi2` the gate's own threshold. Isolated outliers (spikes) break the
//! run: they differ from each other and an accepted sample clears it.

/// A run of consecutive refusals that agree with each other.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Streak {
    count: u32,
    last: [f64; 2],
    last_var: f64,
}

impl Streak {
    /// An accepted sample ends the run.
    pub(crate) fn clear(&mut self) {
        self.count = 0;
    }

    /// A refused sample with innovation `nu` and measurement variance `var` (per
    /// axis). Returns true when the run has reached `n`: re-acquire now (the run is
    /// cleared).
    pub(crate) fn refuse(&mut self, nu: [f64; 2], var: f64, chi2: f64, n: u32) -> bool {
        let agrees = self.count > 0 && {
            let d0 = nu[0] - self.last[0];
            let d1 = nu[1] - self.last[1];
            d0 * d0 + d1 * d1 <= chi2 * (var + self.last_var)
        };
        self.count = if agrees { self.count + 1 } else { 1 };
        self.last = nu;
        self.last_var = var;
        if self.count >= n {
            self.count = 0;
            true
        } else {
            false
        }
    }
}

/// Limits the diagonal of a covariance to `max` by scaling its row and column (keeps
/// it positive semi-definite), so that no input sequence can overflow it.
pub(crate) fn cap_covariance<const N: usize>(p: &mut nalgebra::SMatrix<f64, N, N>, max: f64) {
    for i in 0..N {
        let d = p[(i, i)];
        if !d.is_finite() {
            for j in 0..N {
                p[(i, j)] = 0.0;
                p[(j, i)] = 0.0;
            }
            p[(i, i)] = max;
        } else if d > max {
            let s = (max / d).sqrt();
            for j in 0..N {
                p[(i, j)] *= s;
                p[(j, i)] *= s;
            }
        }
    }
}

/// True when every value is finite.
pub(crate) fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_consistent_run_reacquires_and_spikes_do_not() {
        let mut s = Streak::default();
        // Consistent: the same 4 m offset five times.
        let hits: Vec<bool> = (0..5)
            .map(|i| s.refuse([4.0 + 0.01 * i as f64, 0.0], 0.04, 13.8, 5))
            .collect();
        assert_eq!(hits, [false, false, false, false, true]);
        // Spikes in alternating directions never build a run.
        for i in 0..20 {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            assert!(!s.refuse([5.0 * sign, 0.0], 0.04, 13.8, 5));
        }
    }

    #[test]
    fn cap_keeps_symmetry_and_bounds_the_diagonal() {
        let mut p = nalgebra::Matrix2::new(1e20, 1e10, 1e10, 4.0);
        cap_covariance(&mut p, 1e6);
        assert!(p[(0, 0)] <= 1e6 * (1.0 + 1e-12));
        assert_eq!(p[(0, 1)], p[(1, 0)]);
        assert_eq!(p[(1, 1)], 4.0);
    }
}
