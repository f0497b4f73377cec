//! What the sub-state reports, in the daemon's vocabulary (the wire encodes it):
//! [`EstimatorReport`] for ESTIMATOR_STATUS, [`SuiteHealth`] for SYS_STATUS's sensor
//! bits, [`SensingReport`] for the statistics written at exit (`--stats`).

use navigation::{Kind, Reason};
use serde::Serialize;

use super::fitness::MAG_TIMEOUT;
use super::input::WireRefusal;
use super::watch::WatchReport;
use super::{Flying, Sensing, UNHEALTHY_FOR, add, kind_name};

/// Presence and health of one sensor (SYS_STATUS), as ArduPilot's
/// `GCS::update_sensor_status_flags` fills them: present (and enabled) once it has
/// been heard from, healthy while it is fused.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SensorBit {
    /// A reading of it has come (enabled too: the daemon uses every sensor it has).
    pub present: bool,
    /// Fused recently and not refused within the last second of vehicle time.
    pub healthy: bool,
}

/// The sensor suite's SYS_STATUS bits.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SuiteHealth {
    /// MAV_SYS_STATUS_SENSOR_3D_GYRO.
    pub gyro: SensorBit,
    /// MAV_SYS_STATUS_SENSOR_3D_ACCEL.
    pub accel: SensorBit,
    /// MAV_SYS_STATUS_SENSOR_3D_MAG.
    pub mag: SensorBit,
    /// MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE.
    pub pressure: SensorBit,
    /// MAV_SYS_STATUS_SENSOR_GPS: the acoustic fixes.
    pub fix: SensorBit,
    /// MAV_SYS_STATUS_AHRS: the navigator's attitude.
    pub ahrs: SensorBit,
    /// The loop flies on the fused estimate (then no ideal position sensor is
    /// present: SYS_STATUS leaves out its VISION_POSITION bit).
    pub fused: bool,
}

/// ESTIMATOR_STATUS: the navigator's state at its latest sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EstimatorReport {
    /// The latest tick's stamp (us, the plant's clock).
    pub time_usec: u64,
    /// ESTIMATOR_ATTITUDE: aligned, IMU recent, heading 1-sigma under its bound.
    pub attitude: bool,
    /// ESTIMATOR_VELOCITY_HORIZ: a DVL velocity within the DVL timeout.
    pub velocity_horiz: bool,
    /// ESTIMATOR_VELOCITY_VERT and ESTIMATOR_POS_VERT_ABS: the depth filter is fed and
    /// its 1-sigma under its bound.
    pub vertical: bool,
    /// ESTIMATOR_POS_HORIZ_REL: the position is initialized, propagated and its
    /// 1-sigma under its bound (dead reckoning included).
    pub pos_horiz_rel: bool,
    /// ESTIMATOR_POS_HORIZ_ABS: that, and a fix accepted within the dead-reckoning
    /// time.
    pub pos_horiz_abs: bool,
    /// ESTIMATOR_GPS_GLITCH: the latest fix was refused by its gate.
    pub fix_glitch: bool,
    /// Test ratios, `sqrt(NIS / gate)` (ArduPilot's EKF_STATUS_REPORT convention: 1 is
    /// at the gate, above it the sample is refused); 0 before the first sample.
    pub vel_ratio: f64,
    /// Of the last fix.
    pub pos_horiz_ratio: f64,
    /// Of the last pressure depth.
    pub pos_vert_ratio: f64,
    /// Of the last magnetometer heading.
    pub mag_ratio: f64,
    /// Horizontal position 1-sigma, `sqrt(sigma_n^2 + sigma_e^2)` (m), as PX4's EKF
    /// reports its `eph`.
    pub pos_horiz_accuracy: f64,
    /// Depth 1-sigma (m).
    pub pos_vert_accuracy: f64,
}

/// The counters of one input kind.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct KindReport {
    /// Refused at the wire, by reason (only the reasons seen).
    pub wire_refused: Vec<(&'static str, u64)>,
    /// Fused by the navigator (re-acquisitions included).
    pub accepted: u64,
    /// Refused by the navigator, by reason (only the reasons seen).
    pub refused: Vec<(&'static str, u64)>,
    /// Re-acquisitions.
    pub reacquired: u64,
    /// DVL samples without bottom lock; GPS_INPUT without a fix.
    pub lost: u64,
}

/// Everything the sub-state counted (the `sensing` object of `--stats`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SensingReport {
    /// What the loop flies on: "undecided", "ideal" or "fused".
    pub flying: &'static str,
    /// Lockstep ticks (HIL_SENSOR) flown on the fused estimate.
    pub ticks_flown: u64,
    /// HIL_SENSOR ticks answered with the held controls (refused, or the navigator
    /// not ready).
    pub ticks_held: u64,
    /// ODOMETRY not flown (the source is the fused estimate).
    pub odometry_not_flown: u64,
    /// Per kind: imu, mag, pressure, dvl, fix.
    pub kinds: Vec<(&'static str, KindReport)>,
    /// IMU samples whose accelerometer clipped (used for the attitude only).
    pub accel_clipped: u64,
    /// The episodes once flown: dead reckoning, DVL, position and depth lost.
    pub failsafes: WatchReport,
}

impl Sensing {
    /// SYS_STATUS's sensor bits at the latest tick.
    pub fn suite_health(&self) -> SuiteHealth {
        let t = self.t;
        let h = self.navigator.health(t);
        let q = self.navigator.quality(t);
        let calm = |k: Kind| t - self.refused_at[k as usize] >= UNHEALTHY_FOR;
        let bit = |k: Kind, healthy: bool| SensorBit {
            present: self.seen[k as usize],
            healthy: self.seen[k as usize] && healthy && calm(k),
        };
        let imu_ok = q
            .since_imu
            .is_some_and(|a| a <= self.config.health.imu_timeout);
        SuiteHealth {
            gyro: bit(Kind::Imu, imu_ok),
            accel: bit(Kind::Imu, imu_ok),
            mag: bit(
                Kind::Mag,
                h.attitude_ok && t - self.mag_fused_at <= MAG_TIMEOUT,
            ),
            pressure: bit(Kind::Pressure, h.depth_ok),
            fix: bit(Kind::Fix, h.position_ok && !h.dead_reckoning),
            ahrs: SensorBit {
                present: self.seen[Kind::Imu as usize],
                healthy: h.attitude_ok,
            },
            fused: self.flying == Flying::Fused,
        }
    }

    /// ESTIMATOR_STATUS at the latest tick; `None` before any sample reached the
    /// navigator.
    pub fn estimator_report(&self) -> Option<EstimatorReport> {
        if !self.fed {
            return None;
        }
        let e = self.navigator.estimate(self.t);
        let q = self.navigator.quality(self.t);
        let h = e.health;
        let c = &self.config;
        let ratio = |nis: Option<f64>, gate: f64| nis.map_or(0.0, |n| (n.max(0.0) / gate).sqrt());
        let i = q.innovations;
        Some(EstimatorReport {
            time_usec: self.time_usec,
            attitude: h.attitude_ok,
            velocity_horiz: h.velocity_ok,
            vertical: h.depth_ok,
            pos_horiz_rel: h.position_ok,
            pos_horiz_abs: h.position_ok && !h.dead_reckoning,
            fix_glitch: self.fix_glitch,
            vel_ratio: ratio(i.dvl, c.horizontal.dvl_gate_chi2),
            pos_horiz_ratio: ratio(i.fix, c.horizontal.fix_gate_chi2),
            pos_vert_ratio: ratio(i.depth, c.depth.gate_sigmas.powi(2)),
            mag_ratio: ratio(i.mag, c.ahrs.mag_gate_sigmas.powi(2)),
            pos_horiz_accuracy: e.eta_sigma[0].hypot(e.eta_sigma[1]),
            pos_vert_accuracy: e.eta_sigma[2],
        })
    }

    /// Everything counted so far.
    pub fn report(&self) -> SensingReport {
        let q = self.navigator.quality(self.t);
        let kinds = Kind::ALL
            .iter()
            .map(|k| {
                let mut c = self.past[*k as usize];
                add(&mut c, q.counters.of(*k));
                let wire = &self.wire[*k as usize];
                let lost = if *k == Kind::Fix { self.no_fix } else { c.lost };
                let report = KindReport {
                    wire_refused: (WireRefusal::ALL.iter().zip(wire))
                        .filter(|(_, n)| **n > 0)
                        .map(|(r, n)| (r.name(), *n))
                        .collect(),
                    accepted: c.accepted,
                    refused: (Reason::ALL.iter())
                        .map(|r| (reason_name(*r), c.refused_for(*r)))
                        .filter(|(_, n)| *n > 0)
                        .collect(),
                    reacquired: c.reacquired,
                    lost,
                };
                (kind_name(*k), report)
            })
            .collect();
        SensingReport {
            flying: match self.flying {
                Flying::Undecided => "undecided",
                Flying::Ideal => "ideal",
                Flying::Fused => "fused",
            },
            ticks_flown: self.ticks_flown,
            ticks_held: self.ticks_held,
            odometry_not_flown: self.odometry_not_flown,
            kinds,
            accel_clipped: self.past_clipped + q.counters.clipped,
            failsafes: self.watch.report(),
        }
    }
}

fn reason_name(r: Reason) -> &'static str {
    match r {
        Reason::NotFinite => "not_finite",
        Reason::OutOfRange => "out_of_range",
        Reason::OutOfOrder => "out_of_order",
        Reason::Stale => "stale",
        Reason::Future => "future",
        Reason::Innovation => "innovation",
        Reason::Stuck => "stuck",
        Reason::NotReady => "not_ready",
        Reason::Unconfirmed => "unconfirmed",
    }
}
