//! Sensor glitches: what plant-sim *emits* as ODOMETRY differs from what it measured,
//! injected at run time on the command link (see `command`). The plant's state, its
//! simulation clock, the noise draws and the truth CSV are untouched: only the message
//! leaving for the autopilot changes.
//!
//! A one-off glitch changes the next measurement released to the client only (a resend
//! of that measurement carries the same glitch); a persistent one changes it and every
//! later measurement, until cleared.

use model::Vector4;

use crate::measurement::Measurement;

/// How a glitch changes a measurement's `time_usec`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeGlitch {
    /// Later by this many microseconds (saturating at `u64::MAX`).
    Forward(u64),
    /// Earlier by this many microseconds (saturating at 0).
    Backward(u64),
    /// One-off: this stamp (us). Persistent: the time base restarts, the first
    /// glitched measurement at this stamp, the later ones advancing from there with
    /// simulation time.
    At(u64),
    /// `u64::MAX` (persistent: every later stamp, a stuck clock).
    Max,
}

/// One sensor-glitch request of the command link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorGlitch {
    /// Clears every persistent glitch and any one-off not yet emitted.
    Clear,
    /// The position is off by `metres` along `axis` (0 x, 1 y, 2 z; NED).
    Offset {
        /// 0 x, 1 y, 2 z.
        axis: usize,
        /// Offset (m).
        metres: f64,
        /// Every later measurement (the sensor moved), not only the next one.
        persistent: bool,
    },
    /// The measurement's `time_usec` is wrong.
    Time {
        /// How.
        kind: TimeGlitch,
        /// Every later measurement (the time base moved), not only the next one.
        persistent: bool,
    },
}

/// The glitches in force, applied to each measurement as it is first released.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Glitches {
    /// One-off glitches waiting for the next measurement.
    once: Vec<SensorGlitch>,
    /// Persistent position offset (m) on x, y, z.
    offset: [f64; 3],
    /// Persistent shift (us) of every stamp: emitted = true + shift, clamped to u64.
    shift_us: i128,
    /// A persistent restart of the time base at this stamp (us), resolved on the next
    /// measurement (whose true time fixes the shift).
    restart_at: Option<u64>,
}

impl Glitches {
    /// Takes a request; it acts on the next measurement released.
    pub fn inject(&mut self, g: SensorGlitch) {
        match g {
            SensorGlitch::Clear => *self = Glitches::default(),
            SensorGlitch::Offset {
                axis,
                metres,
                persistent: true,
            } => self.offset[axis] = metres,
            SensorGlitch::Time {
                kind,
                persistent: true,
            } => {
                self.restart_at = None;
                self.shift_us = match kind {
                    TimeGlitch::Forward(d) => i128::from(d),
                    TimeGlitch::Backward(d) => -i128::from(d),
                    TimeGlitch::At(at) => {
                        self.restart_at = Some(at);
                        0
                    }
                    // Every later stamp saturates: a clock stuck at the end of time.
                    TimeGlitch::Max => i128::from(u64::MAX),
                };
            }
            once => self.once.push(once),
        }
    }

    /// Whether every measurement is emitted as measured.
    pub fn is_idle(&self) -> bool {
        *self == Glitches::default()
    }

    /// The measurement `m` as it is emitted: persistent glitches, then the one-offs
    /// waiting (consumed). Call once per new measurement, not per resend.
    pub fn apply(&mut self, m: &Measurement) -> Measurement {
        if self.is_idle() {
            return *m;
        }
        if let Some(at) = self.restart_at.take() {
            self.shift_us = i128::from(at) - i128::from(m.time_usec);
        }
        let mut out = *m;
        out.eta += Vector4::new(self.offset[0], self.offset[1], self.offset[2], 0.0);
        out.time_usec = clamp_us(i128::from(m.time_usec) + self.shift_us);
        for g in std::mem::take(&mut self.once) {
            match g {
                SensorGlitch::Offset { axis, metres, .. } => out.eta[axis] += metres,
                SensorGlitch::Time { kind, .. } => {
                    out.time_usec = match kind {
                        TimeGlitch::Forward(d) => out.time_usec.saturating_add(d),
                        TimeGlitch::Backward(d) => out.time_usec.saturating_sub(d),
                        TimeGlitch::At(at) => at,
                        TimeGlitch::Max => u64::MAX,
                    }
                }
                SensorGlitch::Clear => {}
            }
        }
        out
    }
}

fn clamp_us(t: i128) -> u64 {
    t.clamp(0, i128::from(u64::MAX)) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(t: u64) -> Measurement {
        Measurement {
            time_usec: t,
            eta: Vector4::new(1.0, 2.0, 3.0, 0.5),
            sigma: Vector4::zeros(),
        }
    }

    #[test]
    fn one_off_glitches_act_once_and_persistent_ones_stay() {
        let mut g = Glitches::default();
        g.inject(SensorGlitch::Offset {
            axis: 2,
            metres: 1e3,
            persistent: false,
        });
        g.inject(SensorGlitch::Time {
            kind: TimeGlitch::Max,
            persistent: false,
        });
        let a = g.apply(&m(5000));
        assert_eq!((a.eta[2], a.time_usec), (1003.0, u64::MAX));
        assert_eq!(g.apply(&m(6000)), m(6000));
        assert!(g.is_idle());
        g.inject(SensorGlitch::Time {
            kind: TimeGlitch::At(1000),
            persistent: true,
        });
        g.inject(SensorGlitch::Offset {
            axis: 0,
            metres: 20.0,
            persistent: true,
        });
        let stamps: Vec<u64> = (7..10).map(|k| g.apply(&m(k * 1000)).time_usec).collect();
        assert_eq!(stamps, [1000, 2000, 3000]);
        assert_eq!(g.apply(&m(10_000)).eta[0], 21.0);
        g.inject(SensorGlitch::Time {
            kind: TimeGlitch::Backward(u64::MAX),
            persistent: false,
        });
        assert_eq!(g.apply(&m(11_000)).time_usec, 0, "saturates at 0");
        g.inject(SensorGlitch::Clear);
        assert_eq!(g.apply(&m(12_000)), m(12_000));
    }
}
