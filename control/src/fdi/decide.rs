//! Each test's result: the best thruster, its group and rivals, confirmation over
//! successive tests, then the declaration (`known`).

use model::{DOF, THRUSTERS, Vector4, Vector6};

use super::{Detector, FdiConfig, bits, glr};

/// The best explanation found in the last test (for telemetry and tuning).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Test {
    /// Largest statistic over thrusters and onsets.
    pub statistic: f64,
    /// Its thruster (0-based).
    pub thruster: usize,
    /// Its effectiveness change.
    pub change: f64,
    /// Its onset (s).
    pub onset: f64,
    /// The best statistic of a thruster outside the best one's group.
    pub runner_up: f64,
    /// The newest residual (body wrench, N and N m).
    pub residual: [f64; DOF],
    /// The residual scale the test used per channel (N, N, N, N m).
    pub scale: [f64; DOF],
    /// Of which the measured noise's part (N, N, N, N m), see `noise`.
    pub noise_scale: [f64; DOF],
}

impl Detector {
    /// Changes the statistic that declares a change.
    pub fn set_threshold(&mut self, threshold: f64) {
        self.config.threshold = threshold;
    }

    /// The settings.
    pub fn config(&self) -> &FdiConfig {
        &self.config
    }

    /// Thrusters that cannot be told apart from thruster `k` (bit mask).
    pub fn group(&self, k: usize) -> u8 {
        self.groups[k]
    }

    /// The effectiveness believed for each thruster (0..1).
    pub fn effectiveness(&self) -> &Vector6 {
        &self.belief
    }

    /// The last test's best explanation.
    pub fn last_test(&self) -> &Test {
        &self.last_test
    }
}

impl Detector {
    /// Runs the test on the window ending at `t` (s) and acts on its result.
    pub(super) fn test(&mut self, t: f64) {
        if self.resolving_until.is_finite() && t >= self.resolving_until {
            // The share test's time is up: the group is tested like any thruster.
            self.resolving_until = f64::NEG_INFINITY;
            self.update_probe();
        }
        let h = self.config.sample_period;
        let n = self.window_len;
        let glr::Evaluation {
            statistic: stat,
            change,
            onset,
            projected_variance: ms,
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
        let onset_t = self.sample_times[self.at(onset[best])];
        self.last_test = Test {
            statistic: stat[best],
            thruster: best,
            change: change[best],
            onset: onset_t,
            runner_up,
            residual: self.residuals[self.at(n - 1)],
            scale: self.residual_scale().into(),
            noise_scale: self.noise_scale().into(),
        };
        let significant =
            stat[best] >= self.config.threshold && change[best].abs() >= self.config.min_change;
        if external && stat[best] < self.config.threshold {
            // An external change (no thruster's column explains it): nothing to declare,
            // nothing to learn the residual scale from, and the window starts over as
            // after a declaration, so that the controller's reaction to the change
            // (through a model error) is not tested while it fades either.
            self.restart_window(t);
            return;
        }
        if !significant {
            // Learn the residual scale from healthy-looking windows only.
            let a = if self.config.sigma_time > 0.0 {
                (self.config.sample_period / self.config.sigma_time).min(1.0)
            } else {
                1.0
            };
            let first = self.learned_variance == Vector4::zeros();
            for c in 0..DOF {
                self.learned_variance[c] = if first {
                    ms[c]
                } else {
                    self.learned_variance[c] + a * (ms[c] - self.learned_variance[c])
                };
            }
            // A confirmed change whose evidence faded is declared as it last stood.
            if let Some(p) = self.pending_change.take() {
                if p.count >= self.config.confirm {
                    self.declare(t, &p);
                    return;
                }
            }
            self.take_share(t, share);
            return;
        }
        let close = |s: f64| {
            s > stat[best] - self.config.separation && s >= self.config.ambiguity * stat[best]
        };
        // Within a group of parallel columns the thrusters differ only by their signals.
        // Believed alike (the same commands), they are changed together, the loss shared
        // equally. Believed unlike (a member switched off, or one of them changed
        // alone), the best one, unless another explains the residual about as well:
        // then the one already believed faultier (a fault grows where it is).
        let in_use = bits(group)
            .filter(|&j| self.belief[j] > 0.0)
            .fold(0u8, |m, j| m | (1 << j));
        let alike = bits(in_use).all(|j| self.belief[j] == self.belief[best]);
        let near = bits(in_use)
            .filter(|&j| j == best || close(stat[j]))
            .fold(0u8, |m, j| m | (1 << j));
        let faultiest = bits(near)
            .min_by(|&i, &j| self.belief[i].total_cmp(&self.belief[j]))
            .unwrap_or(best);
        let (best, set) = if alike {
            (best, in_use)
        } else if near.count_ones() > 1 {
            (faultiest, 1 << faultiest)
        } else {
            (best, 1 << best)
        };
        let onset_t = self.sample_times[self.at(onset[best])];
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
        if let Some(p) = &self.pending_change {
            if (p.change < 0.0) == (c.change < 0.0) && (c.onset - p.onset).abs() <= 3.0 * h {
                c.count = p.count + 1;
            }
        }
        self.pending_change = Some(c);
        // Declared when confirmed and the onset is as old as a test allows: the estimate
        // then rests on the longest stretch after it.
        if c.count >= self.config.confirm && t - c.onset >= self.config.max_lag - 1.5 * h {
            self.pending_change = None;
            self.declare(t, &c);
        }
    }
}

/// A significant test result waiting for confirmation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Candidate {
    /// The thruster that explains the residual best (0-based).
    pub(super) thruster: usize,
    /// The thrusters whose effectiveness changes: the best one, or its group when
    /// they cannot be told apart (bit mask).
    pub(super) set: u8,
    /// The thrusters reported (bit mask): `set`, with the rivals when ambiguous.
    pub(super) mask: u8,
    /// Another thruster explains the residual about as well: nothing will change.
    pub(super) ambiguous: bool,
    /// The effectiveness change of `thruster` (fraction of full thrust).
    pub(super) change: f64,
    /// The estimated onset (s).
    pub(super) onset: f64,
    /// The GLR statistic (dimensionless).
    pub(super) statistic: f64,
    /// Successive significant tests that agreed on the sign and onset.
    pub(super) count: usize,
}
