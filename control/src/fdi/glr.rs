//! The numeric core of the test: the background of each channel, the residual scale,
//! and per thruster the effectiveness change and statistic of the best onset.

// Index loops over samples, channels and thrusters mirror the equations.
#![allow(clippy::needless_range_loop)]

use model::{DOF, THRUSTERS, Vector4};

use super::{Detector, MAX_SAMPLES, Regressors};

/// The effectiveness a fit may imply and still be judged; outside it the regressor is
/// too small to judge by. The observer reads a change `de` as `k de`, with `k` the
/// nominal over the true inertia: up to 1 / 0.7 = 1.43 under the ±30 % parameter
/// uncertainty the controllers are designed for. A thruster lost whole can thus read as
/// -0.43, and one recovering whole as 1.43; the range leaves a margin beyond both.
const PLAUSIBLE: std::ops::RangeInclusive<f64> = -0.5..=1.5;

/// Per thruster: the largest statistic over the onsets, its change and onset index;
/// and per channel the variance along a change's time course (`projected_variance`).
pub(super) struct Evaluation {
    /// Per thruster, the largest GLR statistic over the onsets (dimensionless; 0 when
    /// not tested or not consistent with its column).
    pub statistic: [f64; THRUSTERS],
    /// Per thruster, the effectiveness change at that onset (fraction of full thrust).
    pub change: [f64; THRUSTERS],
    /// Per thruster, that onset (window sample, 0 = oldest).
    pub onset: [usize; THRUSTERS],
    /// Per channel, what the residual off its background shows along a change's time
    /// course (N^2, N^2, N^2, (N m)^2): the variance the test is calibrated with.
    pub projected_variance: Vector4,
    /// A significant change was seen that a thruster's column does not explain (and
    /// that thruster's statistic was cleared): an external change.
    pub external: bool,
    /// The best redistribution within a group (see `share`).
    pub share: Option<super::share::Share>,
}

impl Detector {
    /// `x` (the newest `window_len` samples) less its projection on the polynomial background
    /// and on channel `c`'s regressors `g`.
    pub(super) fn without_background(
        &self,
        x: &[f64; MAX_SAMPLES],
        g: &Regressors,
        c: usize,
    ) -> [f64; MAX_SAMPLES] {
        let n = self.window_len;
        let mut p = [0.0; 6];
        for j in 0..n {
            for m in 0..4 {
                p[m] += self.background_basis[j][m] * x[j];
            }
            p[4] += g[0][j][c] * x[j];
            p[5] += g[1][j][c] * x[j];
        }
        let mut v = [0.0; MAX_SAMPLES];
        for j in 0..n {
            v[j] = x[j]
                - (0..4)
                    .map(|m| self.background_basis[j][m] * p[m])
                    .sum::<f64>()
                - g[0][j][c] * p[4]
                - g[1][j][c] * p[5];
        }
        v
    }

    /// A change from sample `j0` on, of time course `input(j)` seen through the
    /// observer, fitted to the residual `rt` (already off the background) per channel.
    fn fit(
        &self,
        rt: &[[f64; DOF]; MAX_SAMPLES],
        g: &Regressors,
        j0: usize,
        a: f64,
        input: impl Fn(usize) -> f64,
    ) -> Fit {
        let mut filter = Filter3::default();
        let mut uu = 0.0;
        let mut qu = [0.0; 4];
        let mut gu = [[0.0; DOF]; 2];
        let mut nc = [0.0; DOF];
        for j in j0..self.window_len {
            let y = filter.push(input(j), a);
            uu += y * y;
            for m in 0..4 {
                qu[m] += self.background_basis[j][m] * y;
            }
            for c in 0..DOF {
                gu[0][c] += g[0][j][c] * y;
                gu[1][c] += g[1][j][c] * y;
                nc[c] += y * rt[j][c];
            }
        }
        let left = uu - qu.iter().map(|x| x * x).sum::<f64>();
        Fit {
            energy_left: std::array::from_fn(|c| left - gu[0][c] * gu[0][c] - gu[1][c] * gu[1][c]),
            residual_product: nc,
        }
    }

    /// The statistic of `fit` with every channel its own coefficient (a change of
    /// free direction).
    fn free_statistic(&self, fit: &Fit) -> f64 {
        (0..DOF)
            .filter(|&c| fit.energy_left[c] > 1e-12)
            .map(|c| {
                self.channel_weight[c] * fit.residual_product[c] * fit.residual_product[c]
                    / fit.energy_left[c]
            })
            .sum()
    }

    /// The largest statistic, over the onsets `first..=last`, of a step of free
    /// direction seen through the observer: what an external change explains, whatever
    /// the thrusters did.
    fn step_statistic(
        &self,
        rt: &[[f64; DOF]; MAX_SAMPLES],
        g: &Regressors,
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
    fn projected_variance(
        &self,
        rt: &[[f64; DOF]; MAX_SAMPLES],
        g: &Regressors,
        first: usize,
        last: usize,
        a: f64,
    ) -> Vector4 {
        let mut v = Vector4::zeros();
        for j0 in [first, (first + last) / 2, last] {
            let fit = self.fit(rt, g, j0, a, |_| 1.0);
            for c in 0..DOF {
                if fit.energy_left[c] > 1e-12 {
                    v[c] += fit.residual_product[c] * fit.residual_product[c]
                        / fit.energy_left[c]
                        / 3.0;
                }
            }
        }
        v
    }

    /// Evaluates the window (the newest `window_len` samples).
    pub(super) fn evaluate(&mut self) -> Evaluation {
        let n = self.window_len;
        let h = self.config.sample_period;
        let a = (-self.config.observer_bandwidth * h).exp();
        // Per channel, the background: a polynomial in time (`degree`), and the applied
        // wrench seen through the observer (a model error, a wrong mass above all, shows
        // as a residual proportional to it, abrupt when the command is), and on the
        // inertial residual the velocity through it: `Regressors`.
        //
        // The residual scale per channel: the configured floor, or what the measured
        // noise puts in the residual as the test sees it (see `noise`), whichever is
        // larger, under the one learned from healthy windows.
        let noise = self.noise_variance();
        for c in 0..DOF {
            let floor = (self.config.sigma[c] * self.config.sigma[c])
                .max(self.config.noise_margin * noise[c]);
            self.channel_weight[c] = 1.0 / self.learned_variance[c].max(floor);
        }
        // The residual less the faults already known, `B F_w[(e_hat(t) - 1) f]`.
        let mut rc = [[0.0; DOF]; MAX_SAMPLES];
        for (j, row) in rc.iter_mut().enumerate().take(n) {
            let i = self.at(j);
            for c in 0..DOF {
                row[c] = self.residuals[i][c] - self.known_residuals[i][c];
            }
        }
        let mut g: Regressors = [[[0.0; DOF]; MAX_SAMPLES]; 2];
        for c in 0..DOF {
            let told = |j: usize| self.told_wrenches[self.at(j)][c];
            let scale = self.config.sigma[c].max(1e-9);
            let mut shrink = 1.0;
            if self.config.model_error_term {
                let norm = self.regressor(&mut g, 0, c, told, a, 1e-3 * scale);
                shrink = self.model_error_shrink(norm, c);
            }
            if self.inertial_in_use {
                // m/s: a velocity that changes by less tells nothing of a slope.
                let velocity = |j: usize| self.velocities[self.at(j)][c];
                let norm = self.regressor(&mut g, 1, c, velocity, a, 1e-6);
                let level = (0..n).map(|j| rc[j][c]).sum::<f64>().abs() / n as f64;
                let v = self.velocity_shrink(norm, level, c);
                for row in g[1].iter_mut().take(n) {
                    row[c] *= v.sqrt();
                }
            }
            // After the velocity's column is made orthogonal to the unit one.
            for row in g[0].iter_mut().take(n) {
                row[c] *= shrink.sqrt();
            }
        }
        // Residual without its background.
        let mut rt = [[0.0; DOF]; MAX_SAMPLES];
        for c in 0..DOF {
            let x = std::array::from_fn(|j| rc[j][c]);
            let v = self.without_background(&x, &g, c);
            for (j, row) in rt.iter_mut().enumerate().take(n) {
                row[c] = v[j];
            }
        }
        let (first, last) = self.onsets();
        let ms = self.projected_variance(&rt, &g, first, last, a);
        let mut stat = [0.0f64; THRUSTERS];
        let mut change = [0.0f64; THRUSTERS];
        let mut onset = [0usize; THRUSTERS];
        // Per thruster, the column's best statistic over every onset, whatever the
        // effectiveness it implies, and the fit there (for the consistency test).
        let mut column = [(0.0f64, Fit::default()); THRUSTERS];
        for k in 0..THRUSTERS {
            let beta: f64 = (0..DOF)
                .map(|c| self.channel_weight[c] * self.effectiveness_matrix[(c, k)].powi(2))
                .sum();
            // A group with a shared loss still to sort out is the share test's.
            if beta <= 0.0 || self.belief[k] == 0.0 || self.unresolved(k) {
                continue;
            }
            // A thruster believed healthy cannot get better: only losses are tested.
            let healthy = self.belief[k] >= 1.0;
            for j0 in first..=last {
                let fit = self.fit(&rt, &g, j0, a, |j| self.thrusts[self.at(j)][k]);
                // The change along the column (`num / den`).
                let (mut num, mut den) = (0.0, 0.0);
                for c in 0..DOF {
                    num += self.channel_weight[c]
                        * self.effectiveness_matrix[(c, k)]
                        * fit.residual_product[c];
                    den += self.channel_weight[c]
                        * self.effectiveness_matrix[(c, k)].powi(2)
                        * fit.energy_left[c];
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
                let e_new = self.belief[k] + num / den;
                if !PLAUSIBLE.contains(&e_new) {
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
        if self.config.consistency > 0.0 && stat.iter().any(|&s| s >= self.config.threshold) {
            let step = self.step_statistic(&rt, &g, first, last, a);
            for k in 0..THRUSTERS {
                let alternative = self.free_statistic(&column[k].1).max(step);
                if stat[k] >= self.config.threshold
                    && column[k].0 < self.config.consistency * alternative - self.config.threshold
                {
                    external = true;
                    stat[k] = 0.0;
                    change[k] = 0.0;
                }
            }
        }
        Evaluation {
            statistic: stat,
            change,
            onset,
            projected_variance: ms,
            external,
            share: self.share_test(&rt, &g),
        }
    }
}

/// A time course fitted per channel: its energy left by the background, and its
/// product with the residual.
#[derive(Debug, Clone, Copy, Default)]
struct Fit {
    /// Per channel, the time course's energy `u' u` left after the background is
    /// projected out (the time course's unit squared: 1 for a step, N^2 for a thrust).
    energy_left: [f64; DOF],
    /// Per channel, its product with the residual off its background, `u' r` (the
    /// time course's unit times the channel's: N or N m for a step).
    residual_product: [f64; DOF],
}

/// The observer's response to a disturbance, `w^3 / (s + w)^3`, as three first-order
/// stages `a = exp(-w h)` on samples `h` apart, each with a trapezoidal input: the
/// plain recursion `y = a y + (1 - a) v` lags the continuous filter by about `h / 2`
/// per stage, 18 % of the response at 4 Hz (30 rad/s, 5 ms), this one 0.6 %.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Filter3 {
    /// Each stage's last output (the input's unit).
    outputs: [f64; 3],
    /// Each stage's last input (the input's unit).
    inputs: [f64; 3],
}

impl Filter3 {
    /// At rest at `v`.
    pub fn steady(v: f64) -> Self {
        Filter3 {
            outputs: [v; 3],
            inputs: [v; 3],
        }
    }

    /// Adds `s` times the state of `other` (the filter is linear: the response to the
    /// sum of the inputs).
    pub fn add_scaled(&mut self, other: &Filter3, s: f64) {
        for i in 0..3 {
            self.outputs[i] += s * other.outputs[i];
            self.inputs[i] += s * other.inputs[i];
        }
    }

    /// Takes the next sample; returns the output.
    #[inline]
    pub fn push(&mut self, v: f64, a: f64) -> f64 {
        let mut x = v;
        for i in 0..3 {
            let y = a * self.outputs[i] + (1.0 - a) * 0.5 * (x + self.inputs[i]);
            self.inputs[i] = x;
            self.outputs[i] = y;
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

impl Detector {
    /// The onset candidates, as window samples (0 = oldest).
    pub(super) fn onsets(&self) -> (usize, usize) {
        let h = self.config.sample_period;
        let n = self.window_len;
        (
            n.saturating_sub((self.config.max_lag / h).round() as usize + 1),
            n.saturating_sub((self.config.min_lag / h).round() as usize + 1),
        )
    }

    /// The ring slot of window sample `j` (0 = oldest) of the last `window_len`.
    pub(super) fn at(&self, j: usize) -> usize {
        (self.next_slot + MAX_SAMPLES - self.window_len + j) % MAX_SAMPLES
    }

    /// Column `r` of channel `c`'s regressors: `x(j)` through the observer's filter
    /// (at rest at its first value), made orthonormal to the polynomial and the columns
    /// before it; left zero when its part beyond them is under `min` per sample (the
    /// unit of `x`).
    fn regressor(
        &self,
        g: &mut Regressors,
        r: usize,
        c: usize,
        x: impl Fn(usize) -> f64,
        a: f64,
        min: f64,
    ) -> f64 {
        let n = self.window_len;
        let mut col = [0.0; MAX_SAMPLES];
        let mut filter = Filter3::steady(x(0));
        for (j, v) in col.iter_mut().enumerate().take(n) {
            *v = filter.push(x(j), a);
        }
        let mut p = [0.0; 4];
        let mut q = [0.0; 2];
        for j in 0..n {
            for (m, pm) in p.iter_mut().enumerate() {
                *pm += self.background_basis[j][m] * col[j];
            }
            for (k, qk) in q.iter_mut().enumerate().take(r) {
                *qk += g[k][j][c] * col[j];
            }
        }
        let mut norm = 0.0;
        for j in 0..n {
            col[j] -= (0..4)
                .map(|m| self.background_basis[j][m] * p[m])
                .sum::<f64>()
                + (0..r).map(|k| g[k][j][c] * q[k]).sum::<f64>();
            norm += col[j] * col[j];
        }
        if norm.sqrt() > min * (n as f64).sqrt() {
            for j in 0..n {
                g[r][j][c] = col[j] / norm.sqrt();
            }
            return norm.sqrt();
        }
        0.0
    }

    /// The factor `s` on the model-error term's projection in channel `c`, its column
    /// of norm `norm` (N): the term's coefficient has the prior `N(0, p^2)`
    /// (`model_error_prior`), so along the unit column the residual carries
    /// `b ~ N(0, (p norm)^2)` on top of noise of variance `v` (the channel's scale
    /// squared). Its covariance `v I + (p norm)^2 u u'` has the inverse
    /// `(I - s u u') / v` with `s = (p norm)^2 / ((p norm)^2 + v)`: scaling the unit
    /// column by `sqrt(s)` makes the projection `x - s u u' x` and the energies
    /// `y' y - s (u' y)^2` of the generalised least-squares statistic. `s -> 1` is the
    /// coefficient fitted freely, `s = 0` no term.
    fn model_error_shrink(&self, norm: f64, c: usize) -> f64 {
        self.shrink((self.config.model_error_prior * norm).powi(2), c)
    }

    /// The factor on the velocity term's projection in channel `c`, its column of norm
    /// `norm` (m/s), where the residual's mean magnitude is `level` (N, N m): as for
    /// the model error, with the prior standard deviation of the slope the drag's slope
    /// at that force, `sqrt(d_lin^2 + 4 d_quad level)` (N s/m; the nominal model's
    /// `d_lin v + d_quad v^2 = level` solved for `v`, put in `d_lin + 2 d_quad v`).
    fn velocity_shrink(&self, norm: f64, level: f64, c: usize) -> f64 {
        let (lin, quad) = (self.vehicle.linear[c], self.vehicle.quadratic[c]);
        let slope = (lin * lin + 4.0 * quad * level).sqrt();
        self.shrink((slope * norm).powi(2), c)
    }

    /// `prior / (prior + v)`, `v` channel `c`'s variance; 0 without a prior.
    fn shrink(&self, prior: f64, c: usize) -> f64 {
        let variance = 1.0 / self.channel_weight[c];
        if prior > 0.0 {
            prior / (prior + variance)
        } else {
            0.0
        }
    }
}
