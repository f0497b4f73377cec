//! The numeric core of the test: the background of each channel, the residual scale,
//! and per thruster the effectiveness change and statistic of the best onset.

// Index loops over samples, channels and thrusters mirror the equations.
#![allow(clippy::needless_range_loop)]

use model::{DOF, THRUSTERS, Vector4};

use super::{Detector, MAX_SAMPLES};

/// Per thruster: the largest statistic over the onsets, its change and onset index;
/// and per channel the variance along a change's time course (`projected_scale`).
pub(super) struct Evaluation {
    pub stat: [f64; THRUSTERS],
    pub change: [f64; THRUSTERS],
    pub onset: [usize; THRUSTERS],
    pub ms: Vector4,
    /// A significant change was seen that a thruster's column does not explain (and
    /// that thruster's statistic was cleared): an external change.
    pub external: bool,
    /// The best redistribution within a group (see `share`).
    pub share: Option<super::share::Share>,
}

impl Detector {
    /// `x` (the newest `n` samples) less its projection on the polynomial background
    /// and on channel `c`'s model-error regressor `g`.
    pub(super) fn without_background(
        &self,
        x: &[f64; MAX_SAMPLES],
        g: &[[f64; DOF]; MAX_SAMPLES],
        c: usize,
    ) -> [f64; MAX_SAMPLES] {
        let n = self.n;
        let mut p = [0.0; 5];
        for j in 0..n {
            for m in 0..4 {
                p[m] += self.q[j][m] * x[j];
            }
            p[4] += g[j][c] * x[j];
        }
        let mut v = [0.0; MAX_SAMPLES];
        for j in 0..n {
            v[j] = x[j] - (0..4).map(|m| self.q[j][m] * p[m]).sum::<f64>() - g[j][c] * p[4];
        }
        v
    }

    /// A change from sample `j0` on, of time course `input(j)` seen through the
    /// observer, fitted to the residual `rt` (already off the background) per channel.
    fn fit(
        &self,
        rt: &[[f64; DOF]; MAX_SAMPLES],
        g: &[[f64; DOF]; MAX_SAMPLES],
        j0: usize,
        a: f64,
        input: impl Fn(usize) -> f64,
    ) -> Fit {
        let mut filter = Filter3::default();
        let mut uu = 0.0;
        let mut qu = [0.0; 4];
        let mut gu = [0.0; DOF];
        let mut nc = [0.0; DOF];
        for j in j0..self.n {
            let y = filter.push(input(j), a);
            uu += y * y;
            for m in 0..4 {
                qu[m] += self.q[j][m] * y;
            }
            for c in 0..DOF {
                gu[c] += g[j][c] * y;
                nc[c] += y * rt[j][c];
            }
        }
        let left = uu - qu.iter().map(|x| x * x).sum::<f64>();
        Fit {
            left: std::array::from_fn(|c| left - gu[c] * gu[c]),
            dot: nc,
        }
    }

    /// The statistic of `fit` with every channel its own coefficient (a change of
    /// free direction).
    fn free_statistic(&self, fit: &Fit) -> f64 {
        (0..DOF)
            .filter(|&c| fit.left[c] > 1e-12)
            .map(|c| self.weight[c] * fit.dot[c] * fit.dot[c] / fit.left[c])
            .sum()
    }

    /// The largest statistic, over the onsets `first..=last`, of a step of free
    /// direction seen through the observer: what an external change explains, whatever
    /// the thrusters did.
    fn step_statistic(
        &self,
        rt: &[[f64; DOF]; MAX_SAMPLES],
        g: &[[f64; DOF]; MAX_SAMPLES],
        first: usize,
        last: usize,
        a: f64,
    ) -> f64 {
        (first..=last)
            .map(|j0| self.free_statistic(&self.fit(rt, g, j0, a, |_| 1.0)))
            .fold(0.0, f64::max)
    }

    /// Per channel, what the residual (off its background) shows along a change's
    /// time course: `(u' r)^2 / u' u` for a step `u` through the observer at the first,
    /// middle and last onsets, averaged. Its mean over healthy windows is the variance
    /// that calibrates the statistic, whatever the residual's spectrum (for white
    /// noise it is the per-sample variance; the observer's noise is not white).
    fn projected_scale(
        &self,
        rt: &[[f64; DOF]; MAX_SAMPLES],
        g: &[[f64; DOF]; MAX_SAMPLES],
        first: usize,
        last: usize,
        a: f64,
    ) -> Vector4 {
        let mut v = Vector4::zeros();
        for j0 in [first, (first + last) / 2, last] {
            let fit = self.fit(rt, g, j0, a, |_| 1.0);
            for c in 0..DOF {
                if fit.left[c] > 1e-12 {
                    v[c] += fit.dot[c] * fit.dot[c] / fit.left[c] / 3.0;
                }
            }
        }
        v
    }

    /// Evaluates the window (the newest `n` samples).
    pub(super) fn evaluate(&mut self) -> Evaluation {
        let n = self.n;
        let h = self.cfg.sample_period;
        let a = (-self.cfg.observer_bandwidth * h).exp();
        // Per channel, the background: a quadratic in time, and the applied wrench seen
        // through the observer (a model error, a wrong mass above all, shows as a
        // residual proportional to it, abrupt when the command is). `g[j][c]` is the
        // latter made orthonormal to the quadratic (zero when it adds nothing).
        let mut g = [[0.0; DOF]; MAX_SAMPLES];
        for c in 0..DOF {
            let mut filter = Filter3::steady(self.w[self.at(0)][c]);
            for (j, gj) in g.iter_mut().enumerate().take(n) {
                gj[c] = filter.push(self.w[self.at(j)][c], a);
            }
            let mut p = [0.0; 4];
            for (j, gj) in g.iter().enumerate().take(n) {
                for (m, pm) in p.iter_mut().enumerate() {
                    *pm += self.q[j][m] * gj[c];
                }
            }
            let mut norm = 0.0;
            for (j, gj) in g.iter_mut().enumerate().take(n) {
                gj[c] -= (0..4).map(|m| self.q[j][m] * p[m]).sum::<f64>();
                norm += gj[c] * gj[c];
            }
            let scale = self.cfg.sigma[c].max(1e-9);
            let keep = self.cfg.model_error_term && norm.sqrt() > 1e-3 * scale * (n as f64).sqrt();
            for gj in g.iter_mut().take(n) {
                gj[c] = if keep { gj[c] / norm.sqrt() } else { 0.0 };
            }
        }
        // The residual less the faults already known, `B F_w[(e_hat(t) - 1) f]`.
        let mut rc = [[0.0; DOF]; MAX_SAMPLES];
        for (j, row) in rc.iter_mut().enumerate().take(n) {
            let i = self.at(j);
            for c in 0..DOF {
                row[c] = self.r[i][c] - self.kn[i][c];
            }
        }
        // Residual without its background.
        let mut rt = [[0.0; DOF]; MAX_SAMPLES];
        // The floor: the configured one, or what the measured noise puts in the
        // residual as the test sees it (see `noise`), whichever is larger.
        let noise = self
            .noise
            .residual_variance(&self.vehicle, self.observer.estimate().pos[3]);
        for c in 0..DOF {
            let x = std::array::from_fn(|j| rc[j][c]);
            let v = self.without_background(&x, &g, c);
            for (j, row) in rt.iter_mut().enumerate().take(n) {
                row[c] = v[j];
            }
            let floor =
                (self.cfg.sigma[c] * self.cfg.sigma[c]).max(self.cfg.noise_margin * noise[c]);
            self.weight[c] = 1.0 / self.scale[c].max(floor);
        }
        let (first, last) = self.onsets();
        let ms = self.projected_scale(&rt, &g, first, last, a);
        let mut stat = [0.0f64; THRUSTERS];
        let mut change = [0.0f64; THRUSTERS];
        let mut onset = [0usize; THRUSTERS];
        // Per thruster, the column's best statistic over every onset, whatever the
        // effectiveness it implies, and the fit there (for the consistency test).
        let mut column = [(0.0f64, Fit::default()); THRUSTERS];
        for k in 0..THRUSTERS {
            let beta: f64 = (0..DOF)
                .map(|c| self.weight[c] * self.b[(c, k)].powi(2))
                .sum();
            // A group with a shared loss still to sort out is the share test's.
            if beta <= 0.0 || self.e_hat[k] == 0.0 || self.unresolved(k) {
                continue;
            }
            // A thruster believed healthy cannot get better: only losses are tested.
            let healthy = self.e_hat[k] >= 1.0;
            for j0 in first..=last {
                let fit = self.fit(&rt, &g, j0, a, |j| self.f[self.at(j)][k]);
                // The change along the column (`num / den`).
                let (mut num, mut den) = (0.0, 0.0);
                for c in 0..DOF {
                    num += self.weight[c] * self.b[(c, k)] * fit.dot[c];
                    den += self.weight[c] * self.b[(c, k)].powi(2) * fit.left[c];
                }
                if den <= 1e-12 {
                    continue;
                }
                let s = num * num / den;
                if s > column[k].0 {
                    column[k] = (s, fit);
                }
                if healthy && num > 0.0 {
                    continue;
                }
                let e_new = self.e_hat[k] + num / den;
                if !(-0.25..=1.25).contains(&e_new) {
                    // Not a physical effectiveness: a regressor too small to judge by.
                    continue;
                }
                if s > stat[k] {
                    stat[k] = s;
                    change[k] = num / den;
                    onset[k] = j0;
                }
            }
        }
        // Something changed that a thruster's column does not explain, at its best, as
        // well as a change of free direction (with the thruster's time course there, or
        // a step) would (Cauchy-Schwarz: never better): not that thruster. Fitted only
        // when a statistic passes the threshold.
        let mut external = false;
        if self.cfg.consistency > 0.0 && stat.iter().any(|&s| s >= self.cfg.threshold) {
            let step = self.step_statistic(&rt, &g, first, last, a);
            for k in 0..THRUSTERS {
                let alternative = self.free_statistic(&column[k].1).max(step);
                if stat[k] >= self.cfg.threshold
                    && column[k].0 < self.cfg.consistency * alternative - self.cfg.threshold
                {
                    external = true;
                    stat[k] = 0.0;
                    change[k] = 0.0;
                }
            }
        }
        Evaluation {
            stat,
            change,
            onset,
            ms,
            external,
            share: self.share_test(&rt, &g),
        }
    }
}

/// A time course fitted per channel: its energy left by the background, and its
/// product with the residual.
#[derive(Debug, Clone, Copy, Default)]
struct Fit {
    left: [f64; DOF],
    dot: [f64; DOF],
}

/// The observer's response to a disturbance, `w^3 / (s + w)^3`, as three first-order
/// stages `a = exp(-w h)` on samples `h` apart, each with a trapezoidal input: the
/// plain recursion `y = a y + (1 - a) v` lags the continuous filter by about `h / 2`
/// per stage, 18 % of the response at 4 Hz (30 rad/s, 5 ms), this one 0.6 %.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Filter3 {
    y: [f64; 3],
    u: [f64; 3],
}

impl Filter3 {
    /// At rest at `v`.
    pub fn steady(v: f64) -> Self {
        Filter3 {
            y: [v; 3],
            u: [v; 3],
        }
    }

    /// Adds `s` times the state of `other` (the filter is linear: the response to the
    /// sum of the inputs).
    pub fn add_scaled(&mut self, other: &Filter3, s: f64) {
        for i in 0..3 {
            self.y[i] += s * other.y[i];
            self.u[i] += s * other.u[i];
        }
    }

    /// Takes the next sample; returns the output.
    #[inline]
    pub fn push(&mut self, v: f64, a: f64) -> f64 {
        let mut x = v;
        for i in 0..3 {
            let y = a * self.y[i] + (1.0 - a) * 0.5 * (x + self.u[i]);
            self.u[i] = x;
            self.y[i] = y;
            x = y;
        }
        x
    }
}

/// Orthonormal basis of `1, s, .., s^degree` (degree <= 3) over `n` uniformly spaced
/// samples (Gram-Schmidt); the columns beyond `degree` are zero.
pub(super) fn basis(n: usize, degree: usize) -> [[f64; 4]; MAX_SAMPLES] {
    let mut q = [[0.0; 4]; MAX_SAMPLES];
    let s = |j: usize| (j as f64 - (n as f64 - 1.0) / 2.0) / n as f64;
    for m in 0..=degree.min(3) {
        let mut v: Vec<f64> = (0..n).map(|j| s(j).powi(m as i32)).collect();
        for p in 0..m {
            let d: f64 = (0..n).map(|j| v[j] * q[j][p]).sum();
            for j in 0..n {
                v[j] -= d * q[j][p];
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        for j in 0..n {
            q[j][m] = v[j] / norm;
        }
    }
    q
}
