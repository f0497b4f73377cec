//! The cascade guard: declarations alone never take the vehicle below what it needs.
//!
//! A loss about to be declared (a `Fault` or `Dead` that lowers a belief) is checked
//! first. It is the detector's own fault, reported as `Kind::Inconsistent` with
//! nothing changed (the allocation stays as it was), when
//!
//! * it names a thruster outside the previous loss's set less than `cascade_time` s
//!   after that loss (or after a previous inconsistency, or after a loss reported as
//!   ambiguous, whose set is the thrusters it named): independent thrusters seldom
//!   fail within seconds of each other, a detector fooled by something it does not
//!   model does;
//! * the thrusters left in use would no longer span the four degrees of freedom
//!   (`B diag(e)` of rank below 4, judged on the columns scaled per row); or
//! * a thruster is already believed faulty, and the thrusters left in use could not
//!   give, within their limits, the mean wrench the thrusters gave over the window
//!   (what holding the vehicle needs now): the allocation with the new beliefs falls
//!   short of it by more than 5 % plus the configured scale `sigma` in a channel.
//!   A first declaration is not held to this: a real loss can leave a loaded vehicle
//!   short, and reallocation is then the best it can do; declarations piling up until
//!   the vehicle cannot hold station are the cascade this rule stops.
//!
//! The window then starts over, as after an external change.

use model::{DOF, Matrix4, THRUSTERS, Vector4, Vector6};

use super::decide::Candidate;
use super::{Detector, Diagnosis, Kind};

impl Detector {
    /// Whether declaring `c` at `t` (s), which would set the beliefs to `e_new`, passes
    /// the guard (see the module header).
    pub(super) fn consistent(&self, t: f64, c: &Candidate, e_new: &Vector6) -> bool {
        let lowers = (0..THRUSTERS).any(|k| e_new[k] < self.belief[k]);
        if !lowers {
            return true;
        }
        if let Some((at, mask)) = self.last_loss {
            if t - at < self.config.cascade_time && c.set & !mask != 0 {
                return false;
            }
        }
        // Span: the Gram matrix of the rows scaled to unit norm on the full frame.
        let row_norm = Vector4::from_fn(|r, _| {
            (0..THRUSTERS)
                .map(|k| self.effectiveness_matrix[(r, k)].powi(2))
                .sum::<f64>()
                .sqrt()
                .max(1e-12)
        });
        let mut gram = Matrix4::zeros();
        for k in 0..THRUSTERS {
            let col =
                Vector4::from_fn(|r, _| self.effectiveness_matrix[(r, k)] * e_new[k] / row_norm[r]);
            gram += col * col.transpose();
        }
        let eig = gram.symmetric_eigenvalues();
        let (lo, hi) = eig.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
        if !(hi > 0.0 && lo > 1e-6 * hi) {
            return false;
        }
        if self.belief.iter().all(|e| *e >= 1.0) {
            return true;
        }
        // The recent mean wrench, with the beliefs before the change.
        let mut mean = Vector4::zeros();
        for j in 0..self.window_len {
            let f = Vector6::from_fn(|k, _| self.thrusts[self.at(j)][k] * self.belief[k]);
            mean += self.effectiveness_matrix * f;
        }
        mean /= self.window_len as f64;
        let mut alloc = self.allocator.clone();
        alloc.set_effectiveness(e_new);
        let got = alloc.allocate(&mean).achieved;
        (0..DOF).all(|i| (got[i] - mean[i]).abs() <= 0.05 * mean[i].abs() + self.config.sigma[i])
    }

    /// Reports `c` at `t` (s) as the detector's fault: nothing changes, the window
    /// starts over.
    pub(super) fn inconsistent(&mut self, t: f64, c: &Candidate) {
        let mask = self.last_loss.map_or(0, |(_, m)| m) | c.set;
        self.last_loss = Some((t, mask));
        let d = Diagnosis {
            kind: Kind::Inconsistent,
            thrusters: c.mask,
            effectiveness: (self.belief[c.thruster] + c.change).clamp(0.0, 1.0),
            onset: c.onset,
            at: t,
            statistic: c.statistic,
        };
        if self.events.len() < self.events.capacity() {
            self.events.push_back(d);
        }
        self.restart_window(t);
    }

    /// Records a declared loss of `set` at `t` (s) for the guard.
    pub(super) fn note_loss(&mut self, t: f64, set: u8) {
        let keep = self
            .last_loss
            .filter(|(at, _)| t - at < self.config.cascade_time)
            .map_or(0, |(_, m)| m);
        self.last_loss = Some((t, keep | set));
    }
}
