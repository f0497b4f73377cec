//! Measurement integrity: every pose measurement is checked against time and against
//! the estimate before the observer takes it in.
//!
//! Pure code: no I/O, no clock (times come with the measurements), no allocation.
//!
//! # Time
//! A measurement's own time stamp (`time_usec`, us) must move forward, by at most
//! `max_dt`. The same stamp again is a repeat (the plant re-sent it) and is answered as
//! before. A stamp that goes back, or forward by more than `max_dt`, is refused for its
//! time: nothing changes, the previous answer is held.
//!
//! The loop's own clock is `t = time_usec * 1e-6 + offset`, with `offset` 0 until a time
//! base is re-anchored, so the loop's time is the plant's time as long as the plant's time
//! is sound.
//!
//! # Value
//! A measurement whose time is sound is compared with the estimate's prediction for its
//! instant (the a-priori measurement `y_hat`). Channel `i` is refused when
//! `|y_i - y_hat_i| > max(sigmas * s_i, floor_i)`, where `s_i` is the mean absolute
//! innovation of the accepted measurements over the last `scale_time` seconds (each
//! innovation clipped to the gate before it is averaged, so an outlier that passes does
//! not widen the gate much). A measurement refused for its value is replaced by the
//! prediction: the loop steps on the estimate alone (dead reckoning through the
//! observer's model, the applied force and the estimated disturbance).
//!
//! # Persistent inconsistency
//! A sensor can really move (a new position fix frame) or restart its clock. Refusals
//! that agree with each other (time stamps moving forward by at most `max_dt` from one
//! refused measurement to the next; values within the gate of each other) for `persist`
//! seconds of their own time and at least [`MIN_STREAK`] measurements are taken as the
//! sensor's new truth:
//! * a new time base: `offset` is re-anchored so that the newest measurement falls one
//!   measurement period after the loop's last step; the estimate is kept;
//! * a new position: the estimate is shifted by the jump (velocity and disturbance kept),
//!   and the caller holds position where the vehicle is in the new frame (never at the
//!   origin).
//!
//! Refusals that do not agree with each other for `timeout` seconds (their own time, or
//! one measurement period per time-refused measurement) mean that navigation is lost.

mod settings;

pub use settings::{GateSettings, NavigationSection, TUNABLES, Tunable};

use model::{Vector4, wrap_angle};

/// Fewest agreeing refused measurements before a new time base or position is taken.
pub const MIN_STREAK: u32 = 3;

/// Why a measurement was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Refusal {
    /// Its time stamp is earlier than the previous one's, by this much (s).
    TimeBackwards(f64),
    /// Its time stamp is later than the previous one's by more than `max_dt`: this (s).
    TimeJump(f64),
    /// A component is NaN or infinite, or the attitude is not a rotation (refused by
    /// the decoder before the gate).
    NotFinite,
    /// Not in the local NED frame (refused by the decoder before the gate).
    Frame,
    /// Channel `axis` (x, y, z, yaw) is `off` (m, rad) from the prediction.
    Value {
        /// 0 x, 1 y, 2 z, 3 yaw.
        axis: usize,
        /// Measurement minus prediction (m, rad).
        off: f64,
    },
}

impl std::fmt::Display for Refusal {
    /// At most 36 characters.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let num = |v: f64| {
            if v.abs() < 1e4 {
                format!("{v:.2}")
            } else {
                format!("{v:.1e}")
            }
        };
        match *self {
            Refusal::TimeBackwards(s) => write!(f, "time back {} s", num(s)),
            Refusal::TimeJump(s) => write!(f, "time jump +{} s", num(s)),
            Refusal::NotFinite => write!(f, "not finite"),
            Refusal::Frame => write!(f, "not local NED"),
            Refusal::Value { axis, off } => {
                let (name, unit) = [("x", "m"), ("y", "m"), ("z", "m"), ("yaw", "rad")][axis];
                write!(f, "{name} off by {} {unit}", num(off))
            }
        }
    }
}

/// What the loop does with a measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// The same time stamp as the previous measurement: answer as before.
    Repeat,
    /// Refused for its time: change nothing, hold the previous answer.
    Hold(Refusal),
    /// Refused for its value: step at loop time `t` (s), `dt` (s) after the previous
    /// step, on the prediction instead of the measurement.
    Predict {
        /// Loop time (s).
        t: f64,
        /// Since the previous step (s).
        dt: f64,
        /// Why.
        why: Refusal,
        /// A new time base was taken with this measurement.
        rebased: bool,
    },
    /// Take the measurement in at loop time `t` (s), `dt` (s) after the previous step.
    Accept {
        /// Loop time (s).
        t: f64,
        /// Since the previous step (s); 0 for the first measurement.
        dt: f64,
        /// The position jumped for good: shift the estimate by this (m, rad) first.
        shift: Option<Vector4>,
        /// A new time base was taken with this measurement.
        rebased: bool,
    },
    /// Refusals have lasted `timeout`: navigation is lost (the gate has restarted).
    Lost(Refusal),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum StreakKind {
    Time,
    Value,
}

/// Refused measurements that agree with each other.
#[derive(Debug, Clone, Copy)]
struct Streak {
    kind: StreakKind,
    last_stamp: u64,
    last_y: Vector4,
    duration: f64,
    count: u32,
}

/// Counts of what the gate did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GateCounts {
    /// Measurements accepted.
    pub accepted: u64,
    /// Refused for their time.
    pub refused_time: u64,
    /// Refused for their value.
    pub refused_value: u64,
    /// New time bases taken.
    pub rebased: u64,
    /// Position jumps taken.
    pub shifted: u64,
    /// Navigation losses.
    pub lost: u64,
}

/// The measurement gate.
#[derive(Debug, Clone)]
pub struct Gate {
    settings: GateSettings,
    /// Stamp of the last measurement whose time was sound (us).
    last_stamp: Option<u64>,
    /// Loop time minus stamp time (s).
    offset: f64,
    /// Loop time of the last step (s).
    t: f64,
    /// Mean step between measurements (s), each step counted at most twice the mean.
    period: f64,
    /// Mean absolute innovation per channel (m, rad).
    scale: Vector4,
    /// Refused time since the last accepted measurement (s).
    refused_for: f64,
    streak: Option<Streak>,
    /// Loop time of the last refusal (s).
    last_refusal: Option<f64>,
    counts: GateCounts,
}

impl Gate {
    /// A gate that takes the next measurement as the first.
    pub fn new(settings: GateSettings) -> Self {
        Gate {
            settings,
            last_stamp: None,
            offset: 0.0,
            t: 0.0,
            period: 1e-3,
            scale: Vector4::zeros(),
            refused_for: 0.0,
            streak: None,
            last_refusal: None,
            counts: GateCounts::default(),
        }
    }

    /// Changes the settings (the state is kept).
    pub fn set_settings(&mut self, settings: GateSettings) {
        self.settings = settings;
    }

    /// The settings in use.
    pub fn settings(&self) -> &GateSettings {
        &self.settings
    }

    /// Forgets the time base and the innovation scale: the next measurement is the first
    /// (after a link loss). The loop time goes on from where it was; counts are kept.
    pub fn restart(&mut self) {
        let (t, counts, settings) = (self.t, self.counts, self.settings);
        *self = Gate::new(settings);
        self.t = t;
        self.offset = f64::NAN;
        self.counts = counts;
    }

    /// What the gate did so far.
    pub fn counts(&self) -> GateCounts {
        self.counts
    }

    /// Loop time of the last step (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The gate per channel now (m, m, m, rad).
    pub fn width(&self) -> Vector4 {
        let s = &self.settings;
        Vector4::from_fn(|i, _| {
            let floor = if i == 3 {
                s.floor_yaw
            } else {
                s.floor_position
            };
            (s.sigmas * self.scale[i]).max(floor)
        })
    }

    /// No refusal in the last `within` seconds of loop time.
    pub fn healthy(&self, within: f64) -> bool {
        self.last_refusal.is_none_or(|r| self.t - r > within)
    }

    /// Judges the measurement `y` (m, rad; yaw continuous with the estimate's) stamped
    /// `stamp` (us). `predict(dt)` is the estimate's prediction of the measurement `dt`
    /// seconds after the previous step.
    pub fn check(
        &mut self,
        stamp: u64,
        y: &Vector4,
        predict: impl FnOnce(f64) -> Vector4,
    ) -> Verdict {
        let Some(last) = self.last_stamp else {
            return self.first(stamp);
        };
        if stamp == last {
            return Verdict::Repeat;
        }
        let step = (i128::from(stamp) - i128::from(last)) as f64 * 1e-6;
        let mut rebased = false;
        if step < 0.0 || step > self.settings.max_dt {
            let why = if step < 0.0 {
                Refusal::TimeBackwards(-step)
            } else {
                Refusal::TimeJump(step)
            };
            let max_dt = self.settings.max_dt;
            if !self.extend(StreakKind::Time, stamp, y, |s| {
                let d = (i128::from(stamp) - i128::from(s.last_stamp)) as f64 * 1e-6;
                (d > 0.0 && d <= max_dt).then_some(d)
            }) {
                self.counts.refused_time += 1;
                return self.refuse_time(why);
            }
            // The sensor's clock restarted: the newest stamp falls one period after the
            // last step.
            self.offset = self.t + self.period - stamp as f64 * 1e-6;
            self.counts.rebased += 1;
            rebased = true;
        }
        self.last_stamp = Some(stamp);
        let t = stamp as f64 * 1e-6 + self.offset;
        let dt = t - self.t;
        let expected = predict(dt);
        let mut innov = y - expected;
        innov[3] = wrap_angle(innov[3]);
        let width = self.width();
        let worst = (0..4).find(|&i| innov[i].abs() > width[i] || !innov[i].is_finite());
        if let Some(axis) = worst {
            let why = Refusal::Value {
                axis,
                off: innov[axis],
            };
            let agrees = self.extend(StreakKind::Value, stamp, y, |s| {
                let mut d = y - s.last_y;
                d[3] = wrap_angle(d[3]);
                (0..4).all(|i| d[i].abs() <= width[i]).then_some(dt)
            });
            self.t = t;
            if !agrees {
                self.counts.refused_value += 1;
                self.refused_for += dt;
                self.last_refusal = Some(t);
                if self.refused_for >= self.settings.timeout {
                    return self.lose(why);
                }
                return Verdict::Predict {
                    t,
                    dt,
                    why,
                    rebased,
                };
            }
            self.counts.shifted += 1;
            self.accept(t, dt, &Vector4::zeros());
            return Verdict::Accept {
                t,
                dt,
                shift: Some(innov),
                rebased,
            };
        }
        self.accept(t, dt, &innov);
        Verdict::Accept {
            t,
            dt,
            shift: None,
            rebased,
        }
    }

    fn first(&mut self, stamp: u64) -> Verdict {
        let t = if self.offset.is_nan() {
            // After a restart the loop time goes on from where it was.
            self.offset = self.t + self.period - stamp as f64 * 1e-6;
            self.t + self.period
        } else {
            stamp as f64 * 1e-6 + self.offset
        };
        self.last_stamp = Some(stamp);
        self.t = t;
        self.counts.accepted += 1;
        Verdict::Accept {
            t,
            dt: 0.0,
            shift: None,
            rebased: false,
        }
    }

    /// Adds a refused measurement to the streak of its kind when `agrees` gives the time
    /// it adds (s); returns true when the streak is long enough to be taken as the truth.
    fn extend(
        &mut self,
        kind: StreakKind,
        stamp: u64,
        y: &Vector4,
        agrees: impl FnOnce(&Streak) -> Option<f64>,
    ) -> bool {
        let added = self
            .streak
            .filter(|s| s.kind == kind)
            .and_then(|s| agrees(&s));
        let s = match (self.streak, added) {
            (Some(s), Some(d)) => Streak {
                last_stamp: stamp,
                last_y: *y,
                duration: s.duration + d,
                count: s.count + 1,
                kind,
            },
            _ => Streak {
                kind,
                last_stamp: stamp,
                last_y: *y,
                duration: 0.0,
                count: 1,
            },
        };
        if s.duration >= self.settings.persist && s.count >= MIN_STREAK {
            self.streak = None;
            true
        } else {
            self.streak = Some(s);
            false
        }
    }

    fn refuse_time(&mut self, why: Refusal) -> Verdict {
        self.refused_for += self.period;
        self.last_refusal = Some(self.t);
        if self.refused_for >= self.settings.timeout {
            return self.lose(why);
        }
        Verdict::Hold(why)
    }

    fn lose(&mut self, why: Refusal) -> Verdict {
        self.counts.lost += 1;
        self.restart();
        self.last_refusal = Some(self.t);
        Verdict::Lost(why)
    }

    fn accept(&mut self, t: f64, dt: f64, innov: &Vector4) {
        let width = self.width();
        let a = (dt / self.settings.scale_time).clamp(0.0, 1.0);
        for i in 0..4 {
            let e = innov[i].abs().min(width[i]);
            self.scale[i] += a * (e - self.scale[i]);
        }
        if dt > 0.0 {
            // A gap moves the period by at most 10 %: one late measurement does not
            // make every later time refusal count as a long one.
            self.period += 0.1 * (dt.min(2.0 * self.period) - self.period);
        }
        self.t = t;
        self.refused_for = 0.0;
        self.streak = None;
        self.counts.accepted += 1;
    }
}
