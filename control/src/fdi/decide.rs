//! Each test's result: the best thruster, its group and rivals, confirmation over
//! successive tests, then the declaration (`known`).

use model::{DOF, THRUSTERS, Vector4};

use super::{Detector, Test, bits, glr};

impl Detector {
    /// Runs the test on the window ending at `t` (s) and acts on its result.
    pub(super) fn test(&mut self, t: f64) {
        if self.resolving_until.is_finite() && t >= self.resolving_until {
            // The share test's time is up: the group is tested like any thruster.
            self.resolving_until = f64::NEG_INFINITY;
            self.update_probe();
        }
        let h = self.cfg.sample_period;
        let n = self.n;
        let glr::Evaluation {
            stat,
            change,
            onset,
            ms,
            external,
            share,
        } = self.evaluate();
        let best = (0..THRUSTERS)
            .max_by(|&i, &j| stat[i].total_cmp(&stat[j]))
            .unwrap_or(0);
        let group = self.groups[best];
        let runner_up = (0..THRUSTERS)
            .filter(|j| group & (1 << j) == 0)
            .map(|j| stat[j])
            .fold(0.0, f64::max);
        let onset_t = self.t[self.at(onset[best])];
        self.last = Test {
            statistic: stat[best],
            thruster: best,
            change: change[best],
            onset: onset_t,
            runner_up,
            residual: self.r[self.at(n - 1)],
            scale: self.residual_scale().into(),
            noise_scale: self.noise_scale().into(),
        };
        let significant =
            stat[best] >= self.cfg.threshold && change[best].abs() >= self.cfg.min_change;
        if external && stat[best] < self.cfg.threshold {
            // An external change (no thruster's column explains it): nothing to declare,
            // nothing to learn the residual scale from, and the window starts over as
            // after a declaration, so that the controller's reaction to the change
            // (through a model error) is not tested while it fades either.
            self.restart_window(t);
            return;
        }
        if !significant {
            // Learn the residual scale from healthy-looking windows only.
            let a = if self.cfg.sigma_time > 0.0 {
                (self.cfg.sample_period / self.cfg.sigma_time).min(1.0)
            } else {
                1.0
            };
            let first = self.scale == Vector4::zeros();
            for c in 0..DOF {
                self.scale[c] = if first {
                    ms[c]
                } else {
                    self.scale[c] + a * (ms[c] - self.scale[c])
                };
            }
            // A confirmed change whose evidence faded is declared as it last stood.
            if let Some(p) = self.pending.take() {
                if p.count >= self.cfg.confirm {
                    self.declare(t, &p);
                    return;
                }
            }
            self.take_share(t, share);
            return;
        }
        let close =
            |s: f64| s > stat[best] - self.cfg.separation && s >= self.cfg.ambiguity * stat[best];
        // Within a group of parallel columns the thrusters differ only by their signals.
        // Believed alike (the same commands), they are changed together, the loss shared
        // equally. Believed unlike (a member switched off, or one of them changed
        // alone), the best one, unless another explains the residual about as well:
        // then the one already believed faultier (a fault grows where it is).
        let in_use = bits(group)
            .filter(|&j| self.e_hat[j] > 0.0)
            .fold(0u8, |m, j| m | (1 << j));
        let alike = bits(in_use).all(|j| self.e_hat[j] == self.e_hat[best]);
        let near = bits(in_use)
            .filter(|&j| j == best || close(stat[j]))
            .fold(0u8, |m, j| m | (1 << j));
        let faultiest = bits(near)
            .min_by(|&i, &j| self.e_hat[i].total_cmp(&self.e_hat[j]))
            .unwrap_or(best);
        let (best, set) = if alike {
            (best, in_use)
        } else if near.count_ones() > 1 {
            (faultiest, 1 << faultiest)
        } else {
            (best, 1 << best)
        };
        let onset_t = self.t[self.at(onset[best])];
        let ambiguous = close(runner_up);
        let mask = if ambiguous {
            (0..THRUSTERS)
                .filter(|&j| close(stat[j]))
                .fold(set, |m, j| m | self.groups[j])
        } else {
            set
        };
        let mut c = Candidate {
            thruster: best,
            set,
            mask,
            ambiguous,
            change: change[best],
            onset: onset_t,
            statistic: stat[best],
            count: 1,
        };
        if let Some(p) = &self.pending {
            if (p.change < 0.0) == (c.change < 0.0) && (c.onset - p.onset).abs() <= 3.0 * h {
                c.count = p.count + 1;
            }
        }
        self.pending = Some(c);
        // Declared once confirmed and the onset is as old as a test allows: the estimate
        // then rests on the longest stretch after it.
        if c.count >= self.cfg.confirm && t - c.onset >= self.cfg.max_lag - 1.5 * h {
            self.pending = None;
            self.declare(t, &c);
        }
    }
}

/// A significant test result waiting for confirmation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Candidate {
    pub(super) thruster: usize,
    /// The thrusters whose effectiveness changes: the best one, or its group when
    /// they cannot be told apart.
    pub(super) set: u8,
    /// The thrusters reported.
    pub(super) mask: u8,
    pub(super) ambiguous: bool,
    pub(super) change: f64,
    pub(super) onset: f64,
    pub(super) statistic: f64,
    pub(super) count: usize,
}
