//! The faults already known, as the residual holds them, and their declaration.
//!
//! A thruster believed at `e_hat_k` puts `(e_hat_k - 1) B_k F_w[f_k]` in the residual
//! (the observer is told the healthy wrench), from the onset of each change on: the
//! observer remembers the thrust before the onset for a while (40 % of a step 0.1 s
//! later), so a change is rebuilt from its estimated onset, not from when it was
//! declared, or the declaration leaves a transient that passes for a further fault.

// Index loops over samples and channels mirror the equations.
#![allow(clippy::needless_range_loop)]

use model::DOF;

use super::decide::Candidate;
use super::glr::Filter3;
use super::{Detector, Diagnosis, Kind, MAX_SAMPLES, bits};

impl Detector {
    /// Thruster `k`'s thrust through the observer's filter from `onset` (s) on,
    /// `F_w[f_k H(t - onset)]`, at every buffered sample (by ring index; 0 before the
    /// onset), and the filter's state at the newest. An onset older than the buffer is
    /// taken as long past: the continuous filter is used.
    pub(super) fn onset_response(
        &self,
        k: usize,
        onset: f64,
        out: &mut [f64; MAX_SAMPLES],
    ) -> Filter3 {
        let h = self.config.sample_period;
        let a = (-self.config.observer_bandwidth * h).exp();
        let len = self.buffered.min(MAX_SAMPLES);
        let ring = |j: usize| (self.next_slot + MAX_SAMPLES - len + j) % MAX_SAMPLES;
        *out = [0.0; MAX_SAMPLES];
        if len == 0 || onset < self.sample_times[ring(0)] - 0.5 * h {
            for j in 0..len {
                out[ring(j)] = self.filtered_thrusts[ring(j)][k];
            }
            return self.thrust_filter[k];
        }
        let mut filter = Filter3::default();
        for j in 0..len {
            let i = ring(j);
            if self.sample_times[i] >= onset - 0.5 * h {
                out[i] = filter.push(self.thrusts[i][k], a);
            }
        }
        filter
    }

    /// Thruster `k`'s effectiveness changed by `de` at `onset` (s): the known-fault
    /// part of the residual is rebuilt from the onset on, as the observer saw it.
    pub(super) fn known_change(&mut self, k: usize, de: f64, onset: f64) {
        self.belief_onset[k] = onset;
        if de == 0.0 {
            return;
        }
        let mut u = [0.0; MAX_SAMPLES];
        let state = self.onset_response(k, onset, &mut u);
        for i in 0..MAX_SAMPLES {
            for c in 0..DOF {
                self.known_residuals[i][c] += de * self.effectiveness_matrix[(c, k)] * u[i];
            }
        }
        self.known_fault_filter[k].add_scaled(&state, de);
    }

    /// Declares the confirmed change `c` at `t` (s): the beliefs change (shared within
    /// its set), the event is queued, and the tests settle.
    pub(super) fn declare(&mut self, t: f64, c: &Candidate) {
        let best = c.thruster;
        let group = c.set;
        let mut d = Diagnosis {
            kind: Kind::Ambiguous,
            thrusters: c.mask,
            effectiveness: (self.belief[best] + c.change).clamp(0.0, 1.0),
            onset: c.onset,
            at: t,
            statistic: c.statistic,
        };
        if c.ambiguous && c.change < 0.0 {
            // A loss somewhere in the reported set: the guard holds a loss of a thruster
            // outside it soon after as it holds one after a declared loss (`guard`).
            self.note_loss(t, c.mask);
        }
        if !c.ambiguous {
            // Shared equally within a group of identical columns.
            let share = c.change / f64::from(group.count_ones());
            let mut e_new = self.belief;
            for k in bits(group) {
                let mut e = (self.belief[k] + share).clamp(0.0, 1.0);
                if share < 0.0
                    && super::diagnosis::is_dead(e, share, c.statistic, self.config.dead_below)
                {
                    e = 0.0;
                } else if share > 0.0 && e > 1.0 - self.config.min_change {
                    e = 1.0;
                }
                e_new[k] = e;
            }
            if !self.consistent(t, c, &e_new) {
                self.inconsistent(t, c);
                return;
            }
            if share < 0.0 {
                self.note_loss(t, group);
            }
            for k in bits(group) {
                self.known_change(k, e_new[k] - self.belief[k], c.onset);
                self.belief[k] = e_new[k];
            }
            if group.count_ones() > 1 {
                self.resolving_until = t + self.config.resolve_time;
                self.resolving_change = (c.change, c.statistic);
            }
            self.update_probe();
            let e = self.belief[best];
            d.kind = match (share < 0.0, e) {
                (true, 0.0) => Kind::Dead,
                (false, 1.0) => Kind::Recovered,
                _ => Kind::Fault,
            };
        }
        self.emit(d);
    }

    /// Queues the declaration `d` and lets the tests settle: the next waits `settle`;
    /// its window may reach back over the change, except when a thruster was switched
    /// off (the others' commands then jump, and the observer's transient is not a
    /// fault).
    pub(super) fn emit(&mut self, d: Diagnosis) {
        if self.events.len() < self.events.capacity() {
            self.events.push_back(d);
        }
        self.pending_change = None;
        self.test_after = if d.kind == Kind::Dead {
            d.at + self.config.settle
        } else {
            d.at + self.config.settle - self.config.window
        };
    }
}
