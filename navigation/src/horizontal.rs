//! Horizontal position: DVL dead reckoning between fixes, fixes fused at their time
//! of validity by replaying a fixed-capacity history of filter steps.
//!
//! IMU samples are accumulated into steps of about `period` seconds (the heading
//! integrals `C`, `S`, the heading change and the acceleration integrals, see
//! [`crate::kalman`]); a DVL sample closes the step at once and is fused at its end.
//! Each closed step is kept in a ring: its inputs ([`Inputs`], the DVL velocity and
//! the fix fused at its end) and the state and covariance after it. A fix valid at
//! `t_v` inside step k is fused by splitting k at `t_v` (the inputs in proportion,
//! [`Inputs::split`]), putting the fix at
//! the end of the first half and recomputing every step from there to the newest:
//! the estimate now is exactly the one a filter would have given had the fix arrived
//! on time. The ring is allocated once, at construction. Fixes must come in the
//! order of their time of validity; the method and its cost: `docs/navigation.md`.

use std::collections::VecDeque;

use crate::gate::Streak;
use crate::kalman::{self, Cov, Inputs, Noise, State};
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
    /// What the IMU gave over the step.
    inp: Inputs,
    /// DVL velocity fused at the end (heading frame).
    dvl: Option<Meas>,
    /// Fix fused at the end, after the DVL.
    fix: Option<Meas>,
    /// State and covariance after the step.
    x: State,
    p: Cov,
}

impl Step {
    fn run(&mut self, x: &State, p: &Cov, q: Noise, aided: bool) {
        let (mut x, mut p) = kalman::predict(x, p, &self.inp, q, aided);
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

/// How a fix is gated.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FixGate {
    /// Chi-square threshold of the innovation (2 dof).
    pub(crate) chi2: f64,
    /// Consecutive agreeing refusals that re-acquire.
    pub(crate) reacquire: u32,
    /// The position is not initialized: every fix is refused as unconfirmed and only
    /// the run of `reacquire` agreeing fixes starts it.
    pub(crate) confirm: bool,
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
    /// Inputs accumulated since the last step, up to `t_acc`, the heading there and
    /// the last acceleration (earth frame, m/s^2).
    t_acc: f64,
    acc: Inputs,
    psi_acc: f64,
    a_last: [f64; 2],
    started: bool,
    noise: Noise,
    /// Accelerometer-aided propagation (else constant velocity).
    aided: bool,
    dvl_streak: Streak,
    fix_streak: Streak,
}

impl Horizontal {
    /// A filter whose history holds at least `window` seconds of `period` steps.
    pub(crate) fn new(
        period: f64,
        window: f64,
        noise: Noise,
        aided: bool,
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
            acc: Inputs::default(),
            psi_acc: 0.0,
            a_last: [0.0; 2],
            started: false,
            noise,
            aided,
            dvl_streak: Streak::default(),
            fix_streak: Streak::default(),
        }
    }

    pub(crate) fn started(&self) -> bool {
        self.started
    }

    /// Starts the clock at `t` (s), the first aligned IMU sample, heading `psi`.
    pub(crate) fn start(&mut self, t: f64, psi: f64) {
        self.started = true;
        self.base_t = t;
        self.t_acc = t;
        self.psi_acc = psi;
        self.acc = Inputs::at_heading(psi);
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

    /// Accumulates the IMU interval up to `t`: heading `psi_mid` (rad, the
    /// interval's mid-point) and `psi` at `t`, earth-frame horizontal acceleration
    /// `a` (m/s^2) with the extra noise density `qa` (m^2/s^3); closes a step once
    /// it is `period` long.
    pub(crate) fn advance(&mut self, t: f64, psi: [f64; 2], a: [f64; 2], qa: f64, period: f64) {
        if t <= self.t_acc {
            return;
        }
        let [psi_mid, psi] = psi;
        let dpsi = model::wrap_angle(psi - self.psi_acc);
        self.acc.extend(t - self.t_acc, psi_mid, dpsi, a, qa);
        self.t_acc = t;
        self.psi_acc = psi;
        self.a_last = a;
        if self.t_acc - self.live().0 >= period {
            self.close();
        }
    }

    /// Closes the pending step at `t_acc`.
    fn close(&mut self) {
        let (t0, x, p) = self.live();
        let (x, p) = (*x, *p);
        let mut inp = self.acc;
        inp.dt = self.t_acc - t0;
        let mut step = Step {
            t_end: self.t_acc,
            inp,
            dvl: None,
            fix: None,
            x,
            p,
        };
        step.run(&x, &p, self.noise, self.aided);
        self.make_room();
        self.steps.push_back(step);
        self.acc = Inputs::at_heading(self.psi_acc);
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

    /// Extends the pending interval to `t` with the heading `psi` (and the last
    /// acceleration) and closes it.
    fn flush_to(&mut self, t: f64, psi: f64) {
        if t > self.t_acc {
            let dpsi = model::wrap_angle(psi - self.psi_acc);
            self.acc.extend(t - self.t_acc, psi, dpsi, self.a_last, 0.0);
            self.t_acc = t;
            self.psi_acc = psi;
        }
        self.close();
    }

    /// Position, velocity and covariance extrapolated to `t` with the heading `psi`
    /// (past the last IMU sample at constant velocity).
    pub(crate) fn at(&self, t: f64, psi: f64) -> (State, Cov) {
        let (t0, x, p) = self.live();
        if !self.started {
            return (*x, *p);
        }
        let mut inp = self.acc;
        let extra = (t - self.t_acc).max(0.0);
        let dpsi = model::wrap_angle(psi - self.psi_acc);
        inp.extend(extra, psi, dpsi, [0.0; 2], 0.0);
        inp.dt = (self.t_acc - t0).max(0.0) + extra;
        kalman::predict(x, p, &inp, self.noise, self.aided)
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

    /// A fix `z` (m) valid at `t_v` with variance `var`, fused at `t_v` through `gate`;
    /// `psi` is the current heading (used only if `t_v` is past the last IMU sample).
    pub(crate) fn fix(
        &mut self,
        t_v: f64,
        z: [f64; 2],
        var: f64,
        psi: f64,
        gate: FixGate,
    ) -> Result<Outcome, Reason> {
        let FixGate {
            chi2,
            reacquire,
            confirm,
        } = gate;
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
        let frac = if step.inp.dt > 0.0 {
            ((t_v - t0) / step.inp.dt).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let attach = step.t_end - t_v < 1e-9 && step.fix.is_none();
        // The prediction at t_v: the whole step (with its DVL) when the fix falls at
        // its end, else its first part.
        let (x, p) = if attach {
            let mut whole = Step { fix: None, ..step };
            whole.run(&x0, &p0, self.noise, self.aided);
            (whole.x, whole.p)
        } else {
            let mut first = step.inp.split(frac).0;
            first.dt = t_v - t0;
            kalman::predict(&x0, &p0, &first, self.noise, self.aided)
        };
        let (nu, s) = kalman::innovation(&x, &p, 0, z, var);
        let nis = kalman::nis(&nu, &s);
        let nu = [nu[0], nu[1]];
        let reset = if nis <= chi2 && !confirm {
            self.fix_streak.clear();
            false
        } else if self.fix_streak.refuse(nu, var, chi2, reacquire) {
            true
        } else {
            let why = if confirm {
                Reason::Unconfirmed
            } else {
                Reason::Innovation
            };
            let verdict = Verdict::Refused(why);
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
            let (mut a, mut b) = step.inp.split(frac);
            a.dt = t_v - t0;
            b.dt = step.t_end - t_v;
            let first = Step {
                t_end: t_v,
                inp: a,
                dvl: None,
                fix: meas,
                x: step.x,
                p: step.p,
            };
            let second = Step { inp: b, ..step };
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
        let aided = self.aided;
        for step in self.steps.range_mut(k..) {
            step.run(&x, &p, self.noise, aided);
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
#[path = "horizontal_tests.rs"]
mod tests;
