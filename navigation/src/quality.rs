//! What the front end says about itself: the verdict on each sample, counters per
//! input kind and reason, health flags, the last normalized innovations and events.
//! These feed pre-arm checks and failsafes.

/// The kinds of input, each with its own counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Gyro and accelerometer part of an [`Imu`](crate::Imu) sample.
    Imu,
    /// Magnetometer part of an [`Imu`](crate::Imu) sample.
    Mag,
    /// [`Pressure`](crate::Pressure) samples.
    Pressure,
    /// [`Dvl`](crate::Dvl) samples (a "lost" sample is counted apart, not refused).
    Dvl,
    /// Position [`Fix`](crate::Fix)es.
    Fix,
}

impl Kind {
    /// Every kind, in counter order.
    pub const ALL: [Kind; 5] = [Kind::Imu, Kind::Mag, Kind::Pressure, Kind::Dvl, Kind::Fix];

    fn index(self) -> usize {
        self as usize
    }
}

/// Why a sample was refused. A refused sample is never fused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reason {
    /// A value (or `now`) is NaN or infinite.
    NotFinite,
    /// A finite value outside its physical range (e.g. 1e38, a pressure below the
    /// configured minimum, a zero or absurd sigma, a time stamp beyond 1e9 s).
    OutOfRange,
    /// Its time stamp is not after the previous sample of the same kind.
    OutOfOrder,
    /// Older than allowed (`now - t` beyond the kind's age limit, or a fix before the
    /// stored history).
    Stale,
    /// Later than `now` (beyond a small tolerance).
    Future,
    /// Its innovation is outside the gate.
    Innovation,
    /// The pressure sensor repeats the very same value (stuck).
    Stuck,
    /// The filter it feeds is not running yet (no attitude: the IMU has not aligned).
    NotReady,
    /// A fix while the position is not initialized, that no earlier fix agrees with
    /// yet: the position starts from two consecutive fixes that agree, so that one
    /// outlier cannot place it.
    Unconfirmed,
}

impl Reason {
    /// Every reason, in counter order.
    pub const ALL: [Reason; 9] = [
        Reason::NotFinite,
        Reason::OutOfRange,
        Reason::OutOfOrder,
        Reason::Stale,
        Reason::Future,
        Reason::Innovation,
        Reason::Stuck,
        Reason::NotReady,
        Reason::Unconfirmed,
    ];
}

/// The answer to one `handle_*` call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Fused (a fix at its time of validity, the estimate now brought up to date).
    Accepted,
    /// Fused as a re-acquisition: the estimate was reset to it after a streak of
    /// consistent refusals (see `docs/navigation.md`, "Gates").
    Reacquired,
    /// A DVL sample that says bottom lock is lost: nothing to fuse, counted apart.
    Lost,
    /// Not fused.
    Refused(Reason),
}

/// Counters of one input kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct KindCounters {
    /// Samples fused (re-acquisitions included).
    pub accepted: u64,
    /// Samples refused, indexed as [`Reason::ALL`].
    pub refused: [u64; 9],
    /// Re-acquisitions (resets to the measurement), a subset of `accepted`.
    pub reacquired: u64,
    /// DVL samples that reported loss of bottom lock.
    pub lost: u64,
}

impl KindCounters {
    /// Refusals for `reason`.
    pub fn refused_for(&self, reason: Reason) -> u64 {
        self.refused[reason as usize]
    }

    /// All refusals.
    pub fn refused_total(&self) -> u64 {
        self.refused.iter().sum()
    }
}

/// Counters of every kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    kinds: [KindCounters; 5],
    /// IMU samples whose accelerometer clipped (a component at `limits.accel_clip`):
    /// used for the attitude, not for the tilt, and at a noise of
    /// [`crate::navigator::CLIPPED_ACCEL_NOISE`] for the velocity.
    pub clipped: u64,
}

impl Counters {
    /// The counters of one kind.
    pub fn of(&self, kind: Kind) -> &KindCounters {
        &self.kinds[kind.index()]
    }

    /// Records a verdict for `kind`.
    pub(crate) fn record(&mut self, kind: Kind, verdict: Verdict) {
        let c = &mut self.kinds[kind.index()];
        match verdict {
            Verdict::Accepted => c.accepted += 1,
            Verdict::Reacquired => {
                c.accepted += 1;
                c.reacquired += 1;
            }
            Verdict::Lost => c.lost += 1,
            Verdict::Refused(r) => c.refused[r as usize] += 1,
        }
    }
}

/// Health flags, evaluated at the `now` of the query.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Health {
    /// Aligned, IMU samples recent, heading 1-sigma under its bound.
    pub attitude_ok: bool,
    /// Pressure recent, not stuck, depth 1-sigma under its bound.
    pub depth_ok: bool,
    /// Horizontal position initialized and its 1-sigma (larger axis) under the bound.
    pub position_ok: bool,
    /// DVL velocity recent.
    pub velocity_ok: bool,
    /// No fix accepted for longer than the configured time (or never): the position is
    /// dead-reckoned.
    pub dead_reckoning: bool,
}

/// Normalized innovation squared (`nu^T S^-1 nu`) of the last sample of each kind
/// that reached its gate, accepted or not; `None` before the first.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Innovations {
    /// Last fix (2 degrees of freedom).
    pub fix: Option<f64>,
    /// Last DVL sample (2 degrees of freedom).
    pub dvl: Option<f64>,
    /// Last pressure depth (1 degree of freedom).
    pub depth: Option<f64>,
    /// Last magnetometer heading (1 degree of freedom).
    pub mag: Option<f64>,
}

/// Quality of the estimate at the `now` of the query.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Quality {
    /// Counters per kind and reason.
    pub counters: Counters,
    /// Last normalized innovations.
    pub innovations: Innovations,
    /// Time since the time of validity of the last accepted fix (s); `None`: never.
    pub since_fix: Option<f64>,
    /// Time since the last accepted DVL velocity (s); `None`: never.
    pub since_dvl: Option<f64>,
    /// Time since the last accepted pressure (s); `None`: never.
    pub since_pressure: Option<f64>,
    /// Time since the last accepted IMU sample (s); `None`: never.
    pub since_imu: Option<f64>,
    /// The pressure sensor is considered stuck.
    pub pressure_stuck: bool,
    /// Estimated gyro bias (rad/s, body).
    pub gyro_bias: [f64; 3],
    /// Events dropped because the event queue was full.
    pub events_dropped: u64,
}

/// Something that happened, for [`Navigator::poll_event`](crate::Navigator::poll_event).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// The attitude was initialized from the accelerometer and magnetometer.
    Aligned,
    /// The estimate of `kind` was reset to its measurement after consistent refusals;
    /// `jump` is measurement minus prediction (m, m/s or rad; second component 0 for
    /// 1-D kinds).
    Reacquired {
        /// Which input.
        kind: Kind,
        /// Measurement minus prediction.
        jump: [f64; 2],
    },
    /// The pressure sensor started repeating the same value.
    PressureStuck,
}
