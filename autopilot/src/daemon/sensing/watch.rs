//! [`Watch`]: the navigator's health once the loop flies on it, as episodes. Pure: fed
//! the health, the estimate's 1-sigma and the ages at each flown tick, it says what
//! changed ([`Change`]) and what can still be closed ([`Axes`]); the `Autopilot`
//! decides what a change does (`step.rs`, FS_EKF_ACTION and FS_DEPTH_ACTION).
//!
//! * Dead reckoning: no fix accepted for the navigator's `dead_reckoning_after` (3 s).
//!   It ends with the next accepted fix, whose position correction is the drift
//!   reported ([`Watch::fix_back`]).
//! * DVL: no velocity for the navigator's `dvl_timeout` (1 s; lost bottom lock or
//!   silence), until the next one.
//! * Position lost: the larger horizontal 1-sigma over FS_EKF_THRESH, or the
//!   navigator's `position_ok` false (its own 1 m bound, no IMU); good again at 90 % of
//!   the threshold (no flapping at the crossing).
//! * Depth lost: the navigator's `depth_ok` false (no pressure accepted for 1 s, the
//!   very same value for 1 s, or a depth 1-sigma over 0.2 m).

use serde::Serialize;

use navigation::Kind;

use super::{Flying, Note, Sensing};

/// Good again below this share of FS_EKF_THRESH.
pub const HYSTERESIS: f64 = 0.9;

/// Why the depth is lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DepthLoss {
    /// The pressure reads the very same value for 1 s (`navigation`'s stuck check).
    Stuck,
    /// No pressure sample accepted for the pressure timeout (silent, or refused: NaN,
    /// out of range, out of the gate).
    Silent,
    /// The depth's 1-sigma over its bound.
    Uncertain,
}

impl DepthLoss {
    /// As the texts say it.
    pub fn text(self) -> &'static str {
        match self {
            DepthLoss::Stuck => "pressure stuck",
            DepthLoss::Silent => "no pressure accepted for 1 s",
            DepthLoss::Uncertain => "depth uncertain",
        }
    }
}

/// A change of the navigator's state worth a STATUSTEXT (and maybe a failsafe).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// No fix accepted for `since` s (time of validity of the last one to now).
    NoFix { since: f64 },
    /// A fix accepted after a gap of `after` s (between the two fixes' times of
    /// validity); the position moved by `drift` m when it was fused.
    FixBack { after: f64, drift: f64 },
    /// No DVL velocity for the DVL timeout.
    DvlLost,
    /// A DVL velocity after `after` s.
    DvlBack { after: f64 },
    /// The position 1-sigma (m) went over the threshold (m).
    PositionLost { sigma: f64, threshold: f64 },
    /// The position 1-sigma (m) came back under 90 % of the threshold.
    PositionBack { sigma: f64 },
    /// The depth is lost.
    DepthLost(DepthLoss),
    /// The depth is healthy again after `after` s.
    DepthBack { after: f64 },
}

/// What the navigator can still hold: x and y (the position), z (the depth).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Axes {
    /// The horizontal position is good.
    pub position: bool,
    /// The depth is good.
    pub depth: bool,
}

impl Default for Axes {
    fn default() -> Self {
        Axes {
            position: true,
            depth: true,
        }
    }
}

/// The counters of `--stats` (`sensing.failsafes`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct WatchReport {
    /// Episodes of dead reckoning (no fix for 3 s).
    pub dead_reckoning: u64,
    /// The longest gap between two accepted fixes that ended one (s).
    pub longest_gap_s: f64,
    /// The position correction of the fix that ended the latest episode (m).
    pub last_drift_m: f64,
    /// The largest such correction (m).
    pub largest_drift_m: f64,
    /// Losses of the DVL velocity.
    pub dvl_lost: u64,
    /// Losses of the position (over FS_EKF_THRESH).
    pub position_lost: u64,
    /// The largest horizontal 1-sigma seen while flown (m).
    pub largest_sigma_m: f64,
    /// Losses of the depth.
    pub depth_lost: u64,
}

/// What one flown tick tells the watch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The tick (s).
    pub t: f64,
    /// The navigator's flags at the tick.
    pub health: navigation::Health,
    /// The larger horizontal 1-sigma (m).
    pub sigma: f64,
    /// Since the last accepted fix's time of validity (s).
    pub since_fix: Option<f64>,
    /// The pressure is stuck.
    pub pressure_stuck: bool,
    /// Since the last accepted pressure (s).
    pub since_pressure: Option<f64>,
    /// A DVL has been heard from.
    pub has_dvl: bool,
}

/// The episodes (see the module header).
#[derive(Debug, Clone, Default)]
pub struct Watch {
    /// Since when (s) there is no fix; `None`: fixes are coming.
    dead_reckoning: Option<f64>,
    /// Since when (s) the DVL is lost.
    dvl_lost: Option<f64>,
    position_lost: bool,
    /// Since when (s) the depth is lost.
    depth_lost: Option<f64>,
    /// The first flown tick has set the state (no change reported before it).
    started: bool,
    report: WatchReport,
}

impl Watch {
    /// What can still be closed.
    pub fn axes(&self) -> Axes {
        Axes {
            position: !self.position_lost,
            depth: self.depth_lost.is_none(),
        }
    }

    /// In an episode of dead reckoning.
    pub fn dead_reckoning(&self) -> bool {
        self.dead_reckoning.is_some()
    }

    /// The counters.
    pub fn report(&self) -> WatchReport {
        self.report
    }

    /// Back to nothing known (the navigator is rebuilt); the counters are kept.
    pub fn restart(&mut self) {
        *self = Watch {
            report: self.report,
            ..Watch::default()
        };
    }

    /// A fix was fused while dead reckoning: `gap` s after the previous one, moving
    /// the position by `drift` m. Ends the episode.
    pub fn fix_back(&mut self, gap: f64, drift: f64) -> Option<Change> {
        self.dead_reckoning.take()?;
        let r = &mut self.report;
        r.longest_gap_s = r.longest_gap_s.max(gap);
        r.last_drift_m = drift;
        r.largest_drift_m = r.largest_drift_m.max(drift);
        Some(Change::FixBack { after: gap, drift })
    }

    /// A flown tick, the position lost above `threshold` (m): the changes into `out`
    /// (at most four), in the order dead reckoning, DVL, position, depth.
    pub fn tick(&mut self, s: &Sample, threshold: f64, out: &mut impl FnMut(Change)) {
        let h = &s.health;
        let first = !self.started;
        self.started = true;
        self.report.largest_sigma_m = self.report.largest_sigma_m.max(s.sigma);
        match (self.dead_reckoning, h.dead_reckoning) {
            (None, true) => {
                self.dead_reckoning = Some(s.t);
                self.report.dead_reckoning += 1;
                let since = s.since_fix.unwrap_or(0.0);
                if !first {
                    out(Change::NoFix { since });
                }
            }
            // A fix ended it without going through `fix_back` (a rebuilt navigator).
            (Some(_), false) => self.dead_reckoning = None,
            _ => {}
        }
        let dvl_ok = h.velocity_ok || !s.has_dvl;
        match (self.dvl_lost, dvl_ok) {
            (None, false) => {
                self.dvl_lost = Some(s.t);
                self.report.dvl_lost += 1;
                out(Change::DvlLost);
            }
            (Some(since), true) => {
                self.dvl_lost = None;
                out(Change::DvlBack { after: s.t - since });
            }
            _ => {}
        }
        let over = !h.position_ok || s.sigma.is_nan() || s.sigma > threshold;
        let under = h.position_ok && s.sigma <= HYSTERESIS * threshold;
        if !self.position_lost && over {
            self.position_lost = true;
            self.report.position_lost += 1;
            out(Change::PositionLost {
                sigma: s.sigma,
                threshold,
            });
        } else if self.position_lost && under {
            self.position_lost = false;
            out(Change::PositionBack { sigma: s.sigma });
        }
        match (self.depth_lost, h.depth_ok) {
            (None, false) => {
                self.depth_lost = Some(s.t);
                self.report.depth_lost += 1;
                let why = if s.pressure_stuck {
                    DepthLoss::Stuck
                } else if s.since_pressure.is_none_or(|a| a > 0.5) {
                    DepthLoss::Silent
                } else {
                    DepthLoss::Uncertain
                };
                out(Change::DepthLost(why));
            }
            (Some(since), true) => {
                self.depth_lost = None;
                out(Change::DepthBack { after: s.t - since });
            }
            _ => {}
        }
    }
}

impl Sensing {
    /// FS_EKF_THRESH (m): the position is lost above this 1-sigma.
    pub fn set_position_threshold(&mut self, threshold: f64) {
        self.threshold = threshold;
    }

    /// What the loop may close: everything unless it flies on the fused estimate and
    /// the watch says the position or the depth is lost.
    pub fn axes(&self) -> Axes {
        if self.flying == Flying::Fused && self.ready {
            self.watch.axes()
        } else {
            Axes::default()
        }
    }

    pub(super) fn watch_tick(&mut self, e: &navigation::Estimate) {
        let q = self.navigator.quality(e.t);
        let sample = Sample {
            t: self.t,
            health: e.health,
            sigma: e.eta_sigma[0].max(e.eta_sigma[1]),
            since_fix: q.since_fix,
            pressure_stuck: q.pressure_stuck,
            since_pressure: q.since_pressure,
            has_dvl: self.seen[Kind::Dvl as usize],
        };
        let mut changes = [None; 4];
        let mut n = 0;
        self.watch.tick(&sample, self.threshold, &mut |c| {
            if let Some(slot) = changes.get_mut(n) {
                *slot = Some(c);
                n += 1;
            }
        });
        for c in changes.into_iter().flatten() {
            self.note(Note::Watch(c));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn healthy() -> navigation::Health {
        navigation::Health {
            attitude_ok: true,
            depth_ok: true,
            position_ok: true,
            velocity_ok: true,
            dead_reckoning: false,
        }
    }

    fn sample(t: f64, f: impl FnOnce(&mut Sample)) -> Sample {
        let mut s = Sample {
            t,
            health: healthy(),
            sigma: 0.1,
            since_fix: Some(0.5),
            pressure_stuck: false,
            since_pressure: Some(0.02),
            has_dvl: true,
        };
        f(&mut s);
        s
    }

    fn changes(w: &mut Watch, s: &Sample) -> Vec<Change> {
        let mut v = Vec::new();
        w.tick(s, 1.0, &mut |c| v.push(c));
        v
    }

    #[test]
    fn an_episode_is_said_once_and_ends_with_its_fix() {
        let mut w = Watch::default();
        assert!(changes(&mut w, &sample(1.0, |_| {})).is_empty());
        let dr = |s: &mut Sample| {
            s.health.dead_reckoning = true;
            s.since_fix = Some(3.1);
        };
        let c = changes(&mut w, &sample(2.0, dr));
        assert_eq!(c, vec![Change::NoFix { since: 3.1 }]);
        assert!(changes(&mut w, &sample(3.0, dr)).is_empty(), "once");
        assert!(w.dead_reckoning());
        let back = w.fix_back(31.0, 0.4);
        assert_eq!(
            back,
            Some(Change::FixBack {
                after: 31.0,
                drift: 0.4
            })
        );
        assert_eq!(w.fix_back(1.0, 0.1), None, "not in an episode");
        assert!(changes(&mut w, &sample(4.0, |_| {})).is_empty());
        let r = w.report();
        assert_eq!(
            (r.dead_reckoning, r.longest_gap_s, r.last_drift_m),
            (1, 31.0, 0.4)
        );
    }

    #[test]
    fn the_position_is_lost_over_the_threshold_and_back_under_ninety_percent() {
        let mut w = Watch::default();
        changes(&mut w, &sample(1.0, |_| {}));
        let at = |sigma: f64| sample(2.0, move |s| s.sigma = sigma);
        let c = changes(&mut w, &at(1.01));
        assert_eq!(
            c,
            vec![Change::PositionLost {
                sigma: 1.01,
                threshold: 1.0
            }]
        );
        assert!(!w.axes().position);
        assert!(changes(&mut w, &at(0.95)).is_empty(), "hysteresis");
        assert_eq!(
            changes(&mut w, &at(0.5)),
            vec![Change::PositionBack { sigma: 0.5 }]
        );
        assert!(w.axes().position);
        let nan = changes(&mut w, &at(f64::NAN));
        assert!(
            matches!(nan[..], [Change::PositionLost { .. }]),
            "NaN is lost"
        );
    }

    #[test]
    fn dvl_and_depth_losses_say_why_and_how_long() {
        let mut w = Watch::default();
        changes(&mut w, &sample(1.0, |_| {}));
        let c = changes(&mut w, &sample(2.0, |s| s.health.velocity_ok = false));
        assert_eq!(c, vec![Change::DvlLost]);
        assert_eq!(
            changes(&mut w, &sample(5.0, |_| {})),
            vec![Change::DvlBack { after: 3.0 }]
        );
        let stuck = |s: &mut Sample| {
            s.health.depth_ok = false;
            s.pressure_stuck = true;
        };
        let c = changes(&mut w, &sample(6.0, stuck));
        assert_eq!(c, vec![Change::DepthLost(DepthLoss::Stuck)]);
        assert!(!w.axes().depth);
        assert_eq!(
            changes(&mut w, &sample(8.5, |_| {})),
            vec![Change::DepthBack { after: 2.5 }]
        );
        let silent = |s: &mut Sample| {
            s.health.depth_ok = false;
            s.since_pressure = Some(1.2);
        };
        let c = changes(&mut w, &sample(9.0, silent));
        assert_eq!(c, vec![Change::DepthLost(DepthLoss::Silent)]);
        // No DVL at all: nothing to lose.
        let mut w = Watch::default();
        let none = |s: &mut Sample| {
            s.has_dvl = false;
            s.health.velocity_ok = false;
        };
        assert!(changes(&mut w, &sample(1.0, none)).is_empty());
        assert_eq!(w.report().dvl_lost, 0);
    }
}
