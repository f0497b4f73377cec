//! With the probe on: which thruster of a group of parallel columns lost the thrust.
//!
//! A fault in a group (the two vertical thrusters) is first declared for the group,
//! its loss shared equally. The probe drives the group's thrusters in opposite
//! directions, so the residual left by that belief tells how the loss is really shared:
//! with `e_a - d` and `e_b + d` instead of the equal shares, it holds
//! `d (B_b F_w[f_b] - B_a F_w[f_a])` since the fault's onset, mostly the probe's part,
//! which the change test does not look for (and, until this test has spoken, the change
//! test leaves the group alone: a step test sees less than a period of the probe after
//! an onset, and a half-period shift of the onset flips its sign). This test fits `d`
//! against the change test's background and moves the loss when it is significant.

// Index loops over samples and channels mirror the equations.
#![allow(clippy::needless_range_loop)]

use model::{DOF, THRUSTERS};

use super::{Detector, Diagnosis, Kind, MAX_SAMPLES};

/// The best redistribution within a group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Share {
    /// The thruster that loses effectiveness ...
    pub from: usize,
    /// ... and the one that gets it back.
    pub to: usize,
    /// By how much (> 0, fraction of full thrust).
    pub delta: f64,
    /// Its GLR statistic (dimensionless).
    pub statistic: f64,
    /// Tests in a row that agreed.
    pub count: usize,
}

impl Detector {
    /// Thruster `k` belongs to a group whose loss the share test is sorting out: the
    /// probe on, within `resolve_time` of the group's declaration, every member still
    /// believed partly working (none switched off or back to health).
    pub(super) fn unresolved(&self, k: usize) -> bool {
        let g = self.groups[k];
        self.config.probe_amplitude > 0.0
            && g.count_ones() > 1
            && self.now < self.resolving_until
            && g & (1 << k) != 0
            && (0..THRUSTERS)
                .filter(|j| g & (1 << j) != 0)
                .all(|j| self.belief[j] > 0.0 && self.belief[j] < 1.0)
    }

    /// The share test over the window: `rt` is the residual without its background,
    /// `g` the background's regressors (orthonormal to the polynomial), as in the
    /// change test.
    pub(super) fn share_test(
        &self,
        rt: &[[f64; DOF]; MAX_SAMPLES],
        g: &super::Regressors,
    ) -> Option<Share> {
        let n = self.window_len;
        let mut best: Option<Share> = None;
        let mut ua = [0.0; MAX_SAMPLES];
        let mut ub = [0.0; MAX_SAMPLES];
        for a in 0..THRUSTERS {
            if !self.unresolved(a) {
                continue;
            }
            for b in a + 1..THRUSTERS {
                if self.groups[a] & (1 << b) == 0 {
                    continue;
                }
                let (ea, eb) = (self.belief[a], self.belief[b]);
                let onset = self.belief_onset[a].max(self.belief_onset[b]);
                self.onset_response(a, onset, &mut ua);
                self.onset_response(b, onset, &mut ub);
                // x_c = B_cb u_b - B_ca u_a without its background: d's regressor; with
                // the common mode m_c = B_ca u_a + B_cb u_b fitted beside it (the group's
                // total loss is known only to the accuracy of its declaration, and a few
                // per cent of a large thrust would swamp the probe's part).
                let (mut sxx, mut sxm, mut smm, mut nx, mut nm) = (0.0, 0.0, 0.0, 0.0, 0.0);
                for c in 0..DOF {
                    if self.effectiveness_matrix[(c, a)] == 0.0
                        && self.effectiveness_matrix[(c, b)] == 0.0
                    {
                        continue;
                    }
                    let mut x = [0.0; MAX_SAMPLES];
                    let mut m = [0.0; MAX_SAMPLES];
                    for j in 0..n {
                        let i = self.at(j);
                        x[j] = self.effectiveness_matrix[(c, b)] * ub[i]
                            - self.effectiveness_matrix[(c, a)] * ua[i];
                        m[j] = self.effectiveness_matrix[(c, b)] * ub[i]
                            + self.effectiveness_matrix[(c, a)] * ua[i];
                    }
                    let vx = self.without_background(&x, g, c);
                    let vm = self.without_background(&m, g, c);
                    let w = self.channel_weight[c];
                    for j in 0..n {
                        sxx += w * vx[j] * vx[j];
                        sxm += w * vx[j] * vm[j];
                        smm += w * vm[j] * vm[j];
                        nx += w * vx[j] * rt[j][c];
                        nm += w * vm[j] * rt[j][c];
                    }
                }
                // d's part beyond the common mode (Schur complement).
                let (num, den) = if smm > 1e-12 {
                    (nx - sxm / smm * nm, sxx - sxm * sxm / smm)
                } else {
                    (nx, sxx)
                };
                if den <= 1e-12 {
                    continue;
                }
                // e_a - d and e_b + d, both within 0..1.
                let d = (num / den).clamp((ea - 1.0).max(-eb), ea.min(1.0 - eb));
                let (from, to, delta) = if d >= 0.0 { (a, b, d) } else { (b, a, -d) };
                let stat = num * num / den;
                if best.is_none_or(|s| stat > s.statistic) {
                    best = Some(Share {
                        from,
                        to,
                        delta,
                        statistic: stat,
                        count: 1,
                    });
                }
            }
        }
        best
    }

    /// Takes the share test's result `s` (None: no group to sort out) at `t` (s):
    /// moves the loss after `confirm` agreeing significant tests.
    pub(super) fn take_share(&mut self, t: f64, s: Option<Share>) {
        let Some(mut s) = s.filter(|s| {
            s.statistic >= self.config.threshold && 2.0 * s.delta >= self.config.min_change
        }) else {
            self.pending_share = None;
            return;
        };
        if let Some(p) = self.pending_share {
            if p.from == s.from && p.to == s.to {
                s.count = p.count + 1;
            }
        }
        self.pending_share = Some(s);
        if s.count < self.config.confirm {
            return;
        }
        self.pending_share = None;
        let onset = self.belief_onset[s.from].max(self.belief_onset[s.to]);
        let mut e_from = self.belief[s.from] - s.delta;
        // Dead by this test's evidence, or, when the twin is left healthy and `from`
        // takes the group's whole loss, by the group's declaration's: that loss is
        // known only as well as the declaration measured it.
        let (change, statistic) = self.resolving_change;
        let whole = self.belief[s.to] + s.delta >= 1.0 - 1e-9;
        let dead_below = self.config.dead_below;
        if super::diagnosis::is_dead(e_from, s.delta, s.statistic, dead_below)
            || (whole && super::diagnosis::is_dead(e_from, change, statistic, dead_below))
        {
            e_from = 0.0;
        }
        // The group's total is what its declaration measured: what `from` loses, `to`
        // gets (also when `from` is taken as dead).
        let e_to = (self.belief[s.to] + self.belief[s.from] - e_from).min(1.0);
        self.known_change(s.from, e_from - self.belief[s.from], onset);
        self.known_change(s.to, e_to - self.belief[s.to], onset);
        self.belief[s.from] = e_from;
        self.belief[s.to] = e_to;
        self.update_probe();
        let d = Diagnosis {
            kind: if e_from == 0.0 {
                Kind::Dead
            } else {
                Kind::Fault
            },
            thrusters: 1 << s.from,
            effectiveness: e_from,
            onset,
            at: t,
            statistic: s.statistic,
        };
        self.emit(d);
    }
}
