//! The front end: inputs through `handle_*(sample, now)` (`inputs.rs`), outputs by
//! query ([`Navigator::estimate`], [`Navigator::quality`]) and
//! [`Navigator::poll_event`]. Pure: no clock (every time comes with a sample or a
//! query), no I/O, no allocation after [`Navigator::new`].

mod inputs;
mod output;

pub use output::{Correction, Estimate};

use std::collections::VecDeque;

use crate::ahrs::Ahrs;
use crate::config::{Error, NavConfig};
use crate::depth::Depth;
use crate::horizontal::Horizontal;
use crate::kalman::Noise;
use crate::quality::{Counters, Event, Innovations, Kind, Quality, Reason, Verdict};

/// Largest |time| accepted (s): about 31 years of seconds.
pub const MAX_TIME: f64 = 1e9;

/// The accelerometer's noise (m/s^2, 1 sigma per sample) while it is clipped: PX4
/// EKF2's `BADACC_BIAS_PNOISE`, the noise its covariance prediction takes for an
/// accelerometer that clips. A clipped reading still points the right way and is
/// used; this says how little it is worth.
pub const CLIPPED_ACCEL_NOISE: f64 = 4.9;

/// Events kept until polled; older ones are dropped (and counted) past this.
const EVENT_CAPACITY: usize = 32;

/// The navigation front end.
#[derive(Debug, Clone)]
pub struct Navigator {
    cfg: NavConfig,
    ahrs: Ahrs,
    depth: Depth,
    horizontal: Horizontal,
    counters: Counters,
    events: VecDeque<Event>,
    events_dropped: u64,
    /// Time of the last sample of each kind that passed its time checks (s).
    last_t: [f64; 5],
    /// Last accepted IMU sample and its heading.
    t_imu: Option<f64>,
    psi_prev: f64,
    /// The last IMU sample's earth-frame acceleration (m/s^2; see `Estimate::accel`).
    accel: Option<[f64; 3]>,
    /// The corrections fused and not taken yet, and the last one.
    correction: Option<Correction>,
    last_correction: Option<Correction>,
    t_pressure: Option<f64>,
    t_dvl: Option<f64>,
    /// Time of validity of the last accepted fix.
    t_fix: Option<f64>,
    /// Two consecutive fixes agreed and the position started from them.
    position_initialized: bool,
    innovations: Innovations,
}

impl Navigator {
    /// A front end with this configuration (validated here).
    pub fn new(cfg: &NavConfig) -> Result<Self, Error> {
        cfg.validate()?;
        let h = &cfg.horizontal;
        let noise = Noise {
            position: h.position_noise,
            velocity: h.velocity_noise,
        };
        Ok(Navigator {
            cfg: *cfg,
            ahrs: Ahrs::new(&cfg.ahrs, &cfg.environment),
            depth: Depth::new(),
            horizontal: Horizontal::new(
                h.period,
                h.max_latency,
                noise,
                h.accel_aided,
                h.initial_position_sigma,
                h.initial_velocity_sigma,
            ),
            counters: Counters::default(),
            events: VecDeque::with_capacity(EVENT_CAPACITY),
            events_dropped: 0,
            last_t: [f64::NEG_INFINITY; 5],
            t_imu: None,
            psi_prev: 0.0,
            accel: None,
            correction: None,
            last_correction: None,
            t_pressure: None,
            t_dvl: None,
            t_fix: None,
            position_initialized: false,
            innovations: Innovations::default(),
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &NavConfig {
        &self.cfg
    }

    /// The oldest pending event, if any.
    pub fn poll_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }

    /// Counters, last innovations and ages at `now` (s).
    pub fn quality(&self, now: f64) -> Quality {
        let age = |t: Option<f64>| {
            t.map(|t| {
                if now.is_finite() {
                    (now - t).max(0.0)
                } else {
                    0.0
                }
            })
        };
        let b = self.ahrs.bias();
        Quality {
            counters: self.counters,
            innovations: Innovations {
                mag: self.ahrs.last_nis,
                depth: self.depth.last_nis,
                ..self.innovations
            },
            since_fix: age(self.t_fix),
            since_dvl: age(self.t_dvl),
            since_pressure: age(self.t_pressure),
            since_imu: age(self.t_imu),
            pressure_stuck: self.depth.stuck,
            gyro_bias: [b.x, b.y, b.z],
            events_dropped: self.events_dropped,
        }
    }

    fn push_event(&mut self, e: Event) {
        if self.events.len() >= EVENT_CAPACITY {
            self.events.pop_front();
            self.events_dropped += 1;
        }
        self.events.push_back(e);
    }

    /// Records and returns a verdict.
    fn record(&mut self, kind: Kind, v: Verdict) -> Verdict {
        self.counters.record(kind, v);
        v
    }

    /// The checks every sample goes through: finite values, magnitudes, time order
    /// for its kind, not in the future, not older than `max_age` (s).
    fn check_time_and_values(
        &self,
        kind: Kind,
        t: f64,
        now: f64,
        values: &[f64],
        max_age: f64,
    ) -> Result<(), Reason> {
        if !(t.is_finite() && now.is_finite() && values.iter().all(|v| v.is_finite())) {
            return Err(Reason::NotFinite);
        }
        if t.abs() > MAX_TIME || now.abs() > MAX_TIME {
            return Err(Reason::OutOfRange);
        }
        if t <= self.last_t[kind as usize] {
            return Err(Reason::OutOfOrder);
        }
        if t > now + self.cfg.limits.future_tolerance {
            return Err(Reason::Future);
        }
        if now - t > max_age {
            return Err(Reason::Stale);
        }
        Ok(())
    }
}
