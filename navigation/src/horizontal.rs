//! Horizontal position: DVL dead reckoning between fixes, fixes fused at their time
//! of validity by replaying a fixed-capacity history of filter steps.
//!
//! IMU samples are accumulated into steps of about `period` seconds (the heading
//! integrals `C`, `S`, see [`crate::kalman`]); a DVL sample closes the step
//! at once and is fused at its end. Each closed step is kept in a
//! ring: its inputs (length, `C`, `S`, the DVL velocity and the fix fused at its end)
//! and the state and covariance after it. A fix valid at `t_v` inside step k is fused
//! by splitting k at `t_v` (the heading integrals in proportion), putting the fix at
//! the end of the first half and recomputing every step from there to the newest:
//! the estimate now is exactly the one a filter would have given had the fix arrived
//! on time. The ring is allocated once, at construction. Fixes must come in the
//! order of their time of validity; the method and its cost: `docs/navigation.md`.

use std::collections::VecDeque;

use crate::gate::Streak;
use crate::kalman::{self, Cov, Noise, State};
use crate::quality::{Reason, Verdict};

/// A measurement fused at the end of a step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Meas {
    /// Measured states (m or m/s).
    z: [f64; 2],
    /// Variance per axis.
    var: f64,
    /// A re-acquisition: reset to `z` instead of a Kalman update.
    reset: bool,
}

/// One closed filter step.
#[derive(Debug, Clone, Copy)]
struct Step {
    /// End time (s).
    t_end: f64,
    /// Length (s).
    dt: f64,
    /// `int cos(psi) dt`, `int sin(psi) dt` over the step (s).
    c: f64,
    s: f64,
    /// DVL velocity fused at the end (heading frame).
    dvl: Option<Meas>,
    /// Fix fused at the end, after the DVL.
    fix: Option<Meas>,
    /// State and covariance after the step.
    x: State,
    p: Cov,
}

impl Step {
    fn run(&mut self, x: &State, p: &Cov, q: Noise) {
        let (mut x, mut p) = kalman::predict(x, p, self.dt, self.c, self.s, q);
        for (m, at) in [(self.dvl, 2), (self.fix, 0)] {
            if let Some(m) = m {
                if m.reset {
                    kalman::reset(&mut x, &mut p, at, m.z, m.var);
                } else {
                    kalman::update(&mut x, &mut p, at, m.z, m.var);
                }
            }
        }
        self.x = x;
        self.p = p;
    }
}

/// What a gated measurement did, with its innovation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Outcome {
    pub(crate) verdict: Verdict,
    /// Measurement minus prediction.
    pub(crate) nu: [f64; 2],
    pub(crate) nis: f64,
}

/// The horizontal filter and its history.
#[derive(Debug, Clone)]
pub(crate) struct Horizontal {
    steps: VecDeque<Step>,
    capacity: usize,
    /// State before the oldest step, at `base_t`.
    base_t: f64,
    base_x: State,
    base_p: Cov,
    /// Heading integrals accumulated since the last step, up to `t_acc`.
    t_acc: f64,
    c_acc: f64,
    s_acc: f64,
    started: bool,
    noise: Noise,
    dvl_streak: Streak,
    fix_streak: Streak,
}

impl Horizontal {
    /// A filter whose history holds at least `window` seconds of `period` steps.
    pub(crate) fn new(
        period: f64,
        window: f64,
        noise: Noise,
        sigma_pos: f64,
        sigma_vel: f64,
    ) -> Self {
        // Steps close every `period`; DVL samples and fixes may add about as many
        // again (a flush before a DVL sample, a split per fix).
        let capacity = 2 * (window / period).ceil() as usize + 32;
        let p = Cov::from_diagonal(&State::new(
            sigma_pos * sigma_pos,
            sigma_pos * sigma_pos,
            sigma_vel * sigma_vel,
            sigma_vel * sigma_vel,
        ));
        Horizontal {
            steps: VecDeque::with_capacity(capacity),
            capacity,
            base_t: 0.0,
            base_x: State::zeros(),
            base_p: p,
            t_acc: 0.0,
            c_acc: 0.0,
            s_acc: 0.0,
            started: false,
            noise,
            dvl_streak: Streak::default(),
            fix_streak: Streak::default(),
        }
    }

    pub(crate) fn started(&self) -> bool {
        self.started
    }

    /// Starts the clock at `t` (s), the first aligned IMU sample.
    pub(crate) fn start(&mut self, t: f64) {
        self.started = true;
        self.base_t = t;
        self.t_acc = t;
    }

    /// Time, state and covariance after the newest step.
    fn live(&self) -> (f64, &State, &Cov) {
        match self.steps.back() {
            Some(s) => (s.t_end, &s.x, &s.p),
            None => (self.base_t, &self.base_x, &self.base_p),
        }
    }

    /// Heading-frame velocity after the newest step (m/s).
    pub(crate) fn velocity(&self) -> [f64; 2] {
        let (_, x, _) = self.live();
        [x[2], x[3]]
    }

    /// Accumulates the heading `psi` (rad, the interval's mid-point) up to `t`, and
    /// closes a step once it is `period` long.
    pub(crate) fn advance(&mut self, t: f64, psi: f64, period: f64) {
        if t <= self.t_acc {
            return;
        }
        let dt = t - self.t_acc;
        let (s, c) = psi.sin_cos();
        self.c_acc += c * dt;
        self.s_acc += s * dt;
        self.t_acc = t;
        if self.t_acc - self.live().0 >= period {
            self.close();
        }
    }

    /// Closes the pending step at `t_acc`.
    fn close(&mut self) {
        let (t0, x, p) = self.live();
        let (x, p) = (*x, *p);
        let dt = self.t_acc - t0;
        let mut step = Step {
            t_end: self.t_acc,
            dt,
            c: self.c_acc,
            s: self.s_acc,
            dvl: None,
            fix: None,
            x,
            p,
        };
        step.run(&x, &p, self.noise);
        self.make_room();
        self.steps.push_back(step);
        self.c_acc = 0.0;
        self.s_acc = 0.0;
    }

    /// Drops the oldest step into the base when the ring is full.
    fn make_room(&mut self) {
        if self.steps.len() >= self.capacity {
            if let Some(old) = self.steps.pop_front() {
                self.base_t = old.t_end;
                self.base_x = old.x;
                self.base_p = old.p;
            }
        }
    }

    /// Extends the pending interval to `t` with the heading `psi` and closes it.
    fn flush_to(&mut self, t: f64, psi: f64) {
        if t > self.t_acc {
            let (s, c) = psi.sin_cos();
            self.c_acc += c * (t - self.t_acc);
            self.s_acc += s * (t - self.t_acc);
            self.t_acc = t;
        }
        self.close();
    }

    /// Position, velocity and covariance extrapolated to `t` with the heading `psi`.
    pub(crate) fn at(&self, t: f64, psi: f64) -> (State, Cov) {
        let (t0, x, p) = self.live();
        if !self.started {
            return (*x, *p);
        }
        let (s, c) = psi.sin_cos();
        let extra = (t - self.t_acc).max(0.0);
        let dt = (self.t_acc - t0).max(0.0) + extra;
        kalman::predict(
            x,
            p,
            dt,
            self.c_acc + c * extra,
            self.s_acc + s * extra,
            self.noise,
        )
    }

    /// A DVL velocity `z` (heading frame, m/s) with variance `var`, valid now: the
    /// pending interval is closed and the velocity fused at its end, so that a replay
    /// fuses it at the very same instant.
    pub(crate) fn dvl(&mut self, z: [f64; 2], var: f64, chi2: f64, reacquire: u32) -> Outcome {
        if self.t_acc > self.live().0 || self.steps.back().is_none_or(|s| s.dvl.is_some()) {
            self.close();
        }
        let (_, x, p) = self.live();
        let (nu, s) = kalman::innovation(x, p, 2, z, var);
        let nis = kalman::nis(&nu, &s);
        let nu = [nu[0], nu[1]];
        let verdict = if nis <= chi2 {
            self.dvl_streak.clear();
            Verdict::Accepted
        } else if self.dvl_streak.refuse(nu, var, chi2, reacquire) {
            Verdict::Reacquired
        } else {
            return Outcome {
                verdict: Verdict::Refused(Reason::Innovation),
                nu,
                nis,
            };
        };
        let reset = verdict == Verdict::Reacquired;
        let last = self.steps.len() - 1;
        self.steps[last].dvl = Some(Meas { z, var, reset });
        self.replay_from(last);
        Outcome { verdict, nu, nis }
    }

    /// A fix `z` (m) valid at `t_v` with variance `var`, fused at `t_v`; `psi` is the
    /// current heading (used only if `t_v` is past the last IMU sample).
    pub(crate) fn fix(
        &mut self,
        t_v: f64,
        z: [f64; 2],
        var: f64,
        psi: f64,
        chi2: f64,
        reacquire: u32,
    ) -> Result<Outcome, Reason> {
        if t_v < self.base_t {
            return Err(Reason::Stale);
        }
        if t_v > self.live().0 {
            self.flush_to(t_v.max(self.t_acc), psi);
        }
        // The first step ending at or after t_v (exists: t_v <= the newest end).
        let k = self.steps.partition_point(|s| s.t_end < t_v);
        if k >= self.steps.len() || (k == 0 && self.steps.len() >= self.capacity) {
            return Err(Reason::Stale);
        }
        let (t0, x0, p0) = if k == 0 {
            (self.base_t, self.base_x, self.base_p)
        } else {
            let s = &self.steps[k - 1];
            (s.t_end, s.x, s.p)
        };
        let step = self.steps[k];
        let frac = if step.dt > 0.0 {
            ((t_v - t0) / step.dt).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let attach = step.t_end - t_v < 1e-9 && step.fix.is_none();
        // The prediction at t_v: the whole step (with its DVL) when the fix falls at
        // its end, else its first part.
        let (x, p) = if attach {
            let mut whole = Step { fix: None, ..step };
            whole.run(&x0, &p0, self.noise);
            (whole.x, whole.p)
        } else {
            kalman::predict(&x0, &p0, t_v - t0, step.c * frac, step.s * frac, self.noise)
        };
        let (nu, s) = kalman::innovation(&x, &p, 0, z, var);
        let nis = kalman::nis(&nu, &s);
        let nu = [nu[0], nu[1]];
        let reset = if nis <= chi2 {
            self.fix_streak.clear();
            false
        } else if self.fix_streak.refuse(nu, var, chi2, reacquire) {
            true
        } else {
            let verdict = Verdict::Refused(Reason::Innovation);
            return Ok(Outcome { verdict, nu, nis });
        };
        let meas = Some(Meas { z, var, reset });
        let mut k = k;
        if attach {
            self.steps[k].fix = meas;
        } else {
            if self.steps.len() >= self.capacity {
                self.make_room();
                k -= 1;
            }
            let first = Step {
                t_end: t_v,
                dt: t_v - t0,
                c: step.c * frac,
                s: step.s * frac,
                dvl: None,
                fix: meas,
                x: step.x,
                p: step.p,
            };
            let second = Step {
                dt: step.t_end - t_v,
                c: step.c * (1.0 - frac),
                s: step.s * (1.0 - frac),
                ..step
            };
            self.steps[k] = first;
            self.steps.insert(k + 1, second);
        }
        self.replay_from(k);
        let verdict = if reset {
            Verdict::Reacquired
        } else {
            Verdict::Accepted
        };
        Ok(Outcome { verdict, nu, nis })
    }

    /// Recomputes every step from `k` to the newest.
    fn replay_from(&mut self, k: usize) {
        let (mut x, mut p) = if k == 0 {
            (self.base_x, self.base_p)
        } else {
            (self.steps[k - 1].x, self.steps[k - 1].p)
        };
        for step in self.steps.range_mut(k..) {
            step.run(&x, &p, self.noise);
            x = step.x;
            p = step.p;
        }
    }

    /// Number of stored steps.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.steps.len()
    }

    /// Recomputes the whole history from the base (tests: must change nothing).
    #[cfg(test)]
    fn replay_all(&mut self) {
        self.replay_from(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filter() -> Horizontal {
        let noise = Noise {
            position: 1e-4,
            velocity: 1e-3,
        };
        let mut h = Horizontal::new(0.02, 1.5, noise, 100.0, 1.0);
        h.start(0.0);
        h
    }

    /// Moving north at 0.5 m/s, DVL every 0.2 s; returns the filter at t = 3 s.
    fn drive(h: &mut Horizontal, until: f64) {
        let mut t = 0.0;
        let mut i = 0;
        while t < until - 1e-9 {
            i += 1;
            t = i as f64 * 0.004;
            h.advance(t, 0.0, 0.02);
            if i % 50 == 0 {
                h.dvl([0.5, 0.0], 1e-4, 25.0, 10);
            }
        }
    }

    #[test]
    fn replaying_without_a_new_fix_changes_nothing() {
        let mut h = filter();
        drive(&mut h, 3.0);
        let before: Vec<_> = h.steps.iter().map(|s| (s.x, s.p)).collect();
        h.replay_all();
        let after: Vec<_> = h.steps.iter().map(|s| (s.x, s.p)).collect();
        assert_eq!(before, after);
    }

    /// A fix at t_v fused later equals the same fix fused on time (same inputs).
    #[test]
    fn a_late_fix_gives_the_on_time_answer() {
        let mut on_time = filter();
        drive(&mut on_time, 2.013);
        on_time.fix(2.013, [6.0, 3.0], 0.04, 0.0, 13.8, 5).unwrap();
        let mut late = filter();
        drive(&mut late, 2.013);
        drive_more(&mut on_time, 2.013, 2.6);
        drive_more(&mut late, 2.013, 2.6);
        let o = late.fix(2.013, [6.0, 3.0], 0.04, 0.0, 13.8, 5).unwrap();
        assert_eq!(o.verdict, Verdict::Accepted);
        let (a, pa) = on_time.at(2.6, 0.0);
        let (b, pb) = late.at(2.6, 0.0);
        assert!((a - b).norm() < 1e-9, "{a} vs {b}");
        assert!((pa - pb).norm() < 1e-9);
        // And the fix did move the estimate (far from the dead-reckoned one).
        let mut none = filter();
        drive(&mut none, 2.6);
        assert!((none.at(2.6, 0.0).0 - b).norm() > 4.0);
    }

    fn drive_more(h: &mut Horizontal, from: f64, until: f64) {
        let mut i = (from / 0.004).round() as i64;
        loop {
            i += 1;
            let t = i as f64 * 0.004;
            if t > until + 1e-9 {
                break;
            }
            h.advance(t, 0.0, 0.02);
            if i % 50 == 0 {
                h.dvl([0.5, 0.0], 1e-4, 25.0, 10);
            }
        }
    }

    #[test]
    fn the_ring_never_grows_past_its_capacity() {
        let mut h = filter();
        let cap = h.capacity;
        let allocated = h.steps.capacity();
        drive(&mut h, 20.0);
        assert_eq!(h.len(), cap);
        // Never reallocated.
        assert_eq!(h.steps.capacity(), allocated);
        assert!(matches!(
            h.fix(1.0, [0.0, 0.0], 0.04, 0.0, 13.8, 5),
            Err(Reason::Stale)
        ));
    }
}
