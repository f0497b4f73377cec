//! The sensor readings from the plant as the wire decodes them (SI units, the
//! navigation crate's samples), before the sub-state checks their time order and the
//! navigator fuses them. No MAVLink type: `wire::sensors` converts the messages.
//!
//! Times are the plant's stamps (us of its clock: simulation time in lockstep), the
//! clock of ODOMETRY; the sub-state turns them into the navigator's seconds.

use navigation::{Dvl, Imu, Pressure};

/// Why a reading was refused before the navigator (counted per kind and reason; the
/// navigator's own refusals are counted apart, by its `Reason`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WireRefusal {
    /// A value is NaN or infinite (a DVL velocity partly NaN included).
    NotFinite,
    /// A finite value beyond any sensor's full scale (`wire::sensors` has the bounds),
    /// or a stamp beyond `navigation::MAX_TIME`.
    OutOfRange,
    /// Its stamp is not after the previous reading of its kind that passed.
    OutOfOrder,
    /// Not the primary sensor (HIL_SENSOR `id`, GPS_INPUT `gps_id` other than 0).
    NotPrimary,
    /// A fix with neither a usable `horiz_accuracy` nor a usable `hdop`.
    NoAccuracy,
    /// A fix while the daemon has no origin to place it about.
    NoOrigin,
}

impl WireRefusal {
    /// Every reason, in counter order.
    pub const ALL: [WireRefusal; 6] = [
        WireRefusal::NotFinite,
        WireRefusal::OutOfRange,
        WireRefusal::OutOfOrder,
        WireRefusal::NotPrimary,
        WireRefusal::NoAccuracy,
        WireRefusal::NoOrigin,
    ];

    /// Its name in the statistics.
    pub fn name(self) -> &'static str {
        match self {
            WireRefusal::NotFinite => "not_finite",
            WireRefusal::OutOfRange => "out_of_range",
            WireRefusal::OutOfOrder => "out_of_order",
            WireRefusal::NotPrimary => "not_primary",
            WireRefusal::NoAccuracy => "no_accuracy",
            WireRefusal::NoOrigin => "no_origin",
        }
    }
}

/// One part of a reading: absent (its `fields_updated` bits clear: the field holds an
/// old value and is not read), a sample, or refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Part<T> {
    /// Not updated in this message.
    Absent,
    /// A sample that passed the wire's checks.
    Sample(T),
    /// Refused at the wire.
    Refused(WireRefusal),
}

/// A HIL_SENSOR: the lockstep tick when the plant sends no ideal pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorTick {
    /// The tick's stamp (us), which the controls answering it echo.
    pub time_usec: u64,
    /// From the primary IMU (PX4's `id` 0, the one that drives lockstep).
    pub primary: bool,
    /// Gyro and accelerometer (all six axes updated), with the field when the three
    /// magnetometer axes were updated and passed.
    pub imu: Part<Imu>,
    /// Why the magnetometer part was refused alone (the IMU sample then carries none).
    pub mag_refused: Option<WireRefusal>,
    /// Absolute pressure (Pa).
    pub pressure: Part<Pressure>,
}

/// A VISION_SPEED_ESTIMATE: the DVL's body-frame velocity over ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DvlInput {
    /// Its time of validity (us).
    pub time_usec: u64,
    /// The sample (`vel_body` None: bottom lock lost), or why it was refused.
    pub sample: Result<Dvl, WireRefusal>,
}

/// A GPS_INPUT: an acoustic position fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixInput {
    /// Its time of validity (us): GPS_INPUT's `time_usec`, as plant-sim and the
    /// Water Linked extension stamp it.
    pub time_usec: u64,
    /// The fix, no fix (`fix_type` below 2D), or why it was refused.
    pub fix: Result<Option<GlobalFix>, WireRefusal>,
}

/// A fix in latitude and longitude, to be placed about the daemon's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalFix {
    /// Latitude (deg).
    pub lat: f64,
    /// Longitude (deg).
    pub lon: f64,
    /// 1-sigma of each horizontal component (m).
    pub sigma: f64,
}
