//! The sensor suite at the wire, both ways: HIL_SENSOR, VISION_SPEED_ESTIMATE and
//! GPS_INPUT from the plant into the navigation crate's samples (SI units; the fields
//! docs/sensors.md maps), ESTIMATOR_STATUS and SYS_STATUS's sensor bits out.
//!
//! Everything from the plant is untrusted: a field its `fields_updated` bits leave
//! clear is not read; a NaN or infinite value, or one beyond any sensor's full scale
//! (the bounds below), is refused here and counted by `daemon::sensing` with the
//! reason, before the navigator (which has its own, tighter, checks and gates).

use mavlink::dialects::common::{
    self as mav, EstimatorStatusFlags, GpsFixType, GpsInputIgnoreFlags, HilSensorUpdatedFlags,
    MavMessage, MavSysStatusSensor,
};
use navigation::{Dvl, Imu, Pressure};

use super::super::sensing::input::{DvlInput, FixInput, GlobalFix, Part, SensorTick, WireRefusal};
use super::super::sensing::status::{EstimatorReport, SensorBit, SuiteHealth};

/// Largest specific force per axis (m/s^2): 16 g, a MEMS accelerometer's widest range.
pub const ACCEL_MAX: f64 = 160.0;
/// Largest rate per axis (rad/s): 2000 deg/s, a MEMS gyro's widest range.
pub const GYRO_MAX: f64 = 35.0;
/// Largest field per axis (gauss): a magnetometer's widest range.
pub const MAG_MAX: f64 = 16.0;
/// Largest absolute pressure (Pa): 1000 bar, beyond 9 km of water.
pub const PRESSURE_MAX: f64 = 1e8;
/// Largest DVL speed per axis (m/s).
pub const SPEED_MAX: f64 = 20.0;
/// Largest fix 1-sigma taken (m).
pub const SIGMA_MAX: f64 = 1e4;
/// The 1-sigma of a fix per unit of `hdop` when it gives no `horiz_accuracy` (m): a
/// convention (an acoustic fix's HDOP has no standard scale); the Water Linked
/// extension and plant-sim fill `horiz_accuracy`.
pub const SIGMA_PER_HDOP: f64 = 1.0;

/// Each value finite and within `max` in magnitude.
fn check(values: &[f32], max: f64) -> Result<[f64; 3], WireRefusal> {
    let v = [values[0], values[1], values[2]].map(f64::from);
    if !v.iter().all(|x| x.is_finite()) {
        return Err(WireRefusal::NotFinite);
    }
    if v.iter().any(|x| x.abs() > max) {
        return Err(WireRefusal::OutOfRange);
    }
    Ok(v)
}

/// A HIL_SENSOR (PX4's simulator message): accelerometer and gyro when the six bits
/// of their axes are set (m/s^2 and rad/s, body FRD), the field when its three are
/// (gauss), the pressure when ABS_PRESSURE is (hPa to Pa). `time_usec` is the tick.
pub fn tick(h: &mav::HIL_SENSOR_DATA) -> SensorTick {
    use HilSensorUpdatedFlags as F;
    let u = h.fields_updated;
    let imu_bits = F::HIL_SENSOR_UPDATED_XACC
        | F::HIL_SENSOR_UPDATED_YACC
        | F::HIL_SENSOR_UPDATED_ZACC
        | F::HIL_SENSOR_UPDATED_XGYRO
        | F::HIL_SENSOR_UPDATED_YGYRO
        | F::HIL_SENSOR_UPDATED_ZGYRO;
    let mag_bits =
        F::HIL_SENSOR_UPDATED_XMAG | F::HIL_SENSOR_UPDATED_YMAG | F::HIL_SENSOR_UPDATED_ZMAG;
    let t = h.time_usec as f64 * 1e-6;
    let (mag, mag_refused) = if u.contains(mag_bits) {
        match check(&[h.xmag, h.ymag, h.zmag], MAG_MAX) {
            Ok(m) => (Some(m), None),
            Err(r) => (None, Some(r)),
        }
    } else {
        (None, None)
    };
    let imu = if u.contains(imu_bits) {
        match (
            check(&[h.xacc, h.yacc, h.zacc], ACCEL_MAX),
            check(&[h.xgyro, h.ygyro, h.zgyro], GYRO_MAX),
        ) {
            (Ok(accel), Ok(gyro)) => Part::Sample(Imu {
                t,
                gyro,
                accel,
                mag,
            }),
            (Err(r), _) | (_, Err(r)) => Part::Refused(r),
        }
    } else {
        Part::Absent
    };
    let pressure = if u.contains(F::HIL_SENSOR_UPDATED_ABS_PRESSURE) {
        let pascal = f64::from(h.abs_pressure) * 100.0;
        if !pascal.is_finite() {
            Part::Refused(WireRefusal::NotFinite)
        } else if !(0.0..=PRESSURE_MAX).contains(&pascal) {
            Part::Refused(WireRefusal::OutOfRange)
        } else {
            Part::Sample(Pressure { t, pascal })
        }
    } else {
        Part::Absent
    };
    SensorTick {
        time_usec: h.time_usec,
        primary: h.id == 0,
        // A field without its IMU sample is not used: the attitude filter takes both.
        mag_refused: if matches!(imu, Part::Sample(_)) {
            mag_refused
        } else {
            None
        },
        imu,
        pressure,
    }
}

/// A VISION_SPEED_ESTIMATE from a DVL: `x, y, z` the velocity over ground in the body
/// frame (m/s, FRD; docs/sensors.md says why this message and this frame), all three
/// NaN when bottom lock is lost (common.xml's "unknown"). The covariance is not read:
/// the navigator's `dvl_sigma` is the DVL's noise.
pub fn dvl(v: &mav::VISION_SPEED_ESTIMATE_DATA) -> DvlInput {
    let t = v.usec as f64 * 1e-6;
    let raw = [v.x, v.y, v.z];
    let sample = if raw.iter().all(|x| x.is_nan()) {
        Ok(Dvl { t, vel_body: None })
    } else {
        check(&raw, SPEED_MAX).map(|vel| Dvl {
            t,
            vel_body: Some(vel),
        })
    };
    DvlInput {
        time_usec: v.usec,
        sample,
    }
}

/// A GPS_INPUT carrying an acoustic fix (as the Water Linked Underwater GPS reaches
/// ArduSub): `time_usec` its time of validity, `lat`, `lon` in degE7, a fix from
/// GPS_FIX_TYPE_2D_FIX up (the fix is horizontal; the depth is the pressure sensor's),
/// its 1-sigma per axis from `horiz_accuracy` (m), or `hdop` times [`SIGMA_PER_HDOP`]
/// when that is ignored (`ignore_flags`) or 0. Only `gps_id` 0 is used.
pub fn fix(g: &mav::GPS_INPUT_DATA) -> FixInput {
    FixInput {
        time_usec: g.time_usec,
        fix: global_fix(g),
    }
}

fn global_fix(g: &mav::GPS_INPUT_DATA) -> Result<Option<GlobalFix>, WireRefusal> {
    use GpsInputIgnoreFlags as I;
    if g.gps_id != 0 {
        return Err(WireRefusal::NotPrimary);
    }
    if matches!(
        g.fix_type,
        GpsFixType::GPS_FIX_TYPE_NO_GPS | GpsFixType::GPS_FIX_TYPE_NO_FIX
    ) {
        return Ok(None);
    }
    let (lat, lon) = (f64::from(g.lat) * 1e-7, f64::from(g.lon) * 1e-7);
    if lat.abs() > 90.0 || lon.abs() > 180.0 {
        return Err(WireRefusal::OutOfRange);
    }
    let usable = |v: f32, ignored: GpsInputIgnoreFlags| {
        let v = f64::from(v);
        (!g.ignore_flags.contains(ignored) && v.is_finite() && v > 0.0).then_some(v)
    };
    let accuracy = usable(
        g.horiz_accuracy,
        I::GPS_INPUT_IGNORE_FLAG_HORIZONTAL_ACCURACY,
    );
    // UINT16_MAX is the spec's "unknown" HDOP.
    let hdop = usable(g.hdop, I::GPS_INPUT_IGNORE_FLAG_HDOP).filter(|h| *h < f64::from(u16::MAX));
    let sigma = accuracy
        .or(hdop.map(|h| h * SIGMA_PER_HDOP))
        .ok_or(WireRefusal::NoAccuracy)?;
    if sigma > SIGMA_MAX {
        return Err(WireRefusal::OutOfRange);
    }
    Ok(Some(GlobalFix { lat, lon, sigma }))
}

/// ESTIMATOR_STATUS of a report: the flags set as its health says, the test ratios and
/// the 1-sigma accuracies; `hagl_ratio` and `tas_ratio` 0 (no range finder, no
/// airspeed).
pub fn estimator_status(r: &EstimatorReport) -> MavMessage {
    use EstimatorStatusFlags as E;
    let mut flags = E::empty();
    for (on, f) in [
        (r.attitude, E::ESTIMATOR_ATTITUDE),
        (r.velocity_horiz, E::ESTIMATOR_VELOCITY_HORIZ),
        (
            r.vertical,
            E::ESTIMATOR_VELOCITY_VERT | E::ESTIMATOR_POS_VERT_ABS,
        ),
        (r.pos_horiz_rel, E::ESTIMATOR_POS_HORIZ_REL),
        (r.pos_horiz_abs, E::ESTIMATOR_POS_HORIZ_ABS),
        (r.fix_glitch, E::ESTIMATOR_GPS_GLITCH),
    ] {
        if on {
            flags |= f;
        }
    }
    let f = |v: f64| if v.is_finite() { v as f32 } else { f32::MAX };
    MavMessage::ESTIMATOR_STATUS(mav::ESTIMATOR_STATUS_DATA {
        time_usec: r.time_usec,
        vel_ratio: f(r.vel_ratio),
        pos_horiz_ratio: f(r.pos_horiz_ratio),
        pos_vert_ratio: f(r.pos_vert_ratio),
        mag_ratio: f(r.mag_ratio),
        hagl_ratio: 0.0,
        tas_ratio: 0.0,
        pos_horiz_accuracy: f(r.pos_horiz_accuracy),
        pos_vert_accuracy: f(r.pos_vert_accuracy),
        flags,
    })
}

/// SYS_STATUS's sensor bits of the suite: (present = enabled, healthy).
pub fn suite_bits(s: &SuiteHealth) -> (MavSysStatusSensor, MavSysStatusSensor) {
    use MavSysStatusSensor as S;
    let mut present = S::empty();
    let mut health = S::empty();
    let bits: [(SensorBit, S); 6] = [
        (s.gyro, S::MAV_SYS_STATUS_SENSOR_3D_GYRO),
        (s.accel, S::MAV_SYS_STATUS_SENSOR_3D_ACCEL),
        (s.mag, S::MAV_SYS_STATUS_SENSOR_3D_MAG),
        (s.pressure, S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE),
        (s.fix, S::MAV_SYS_STATUS_SENSOR_GPS),
        (s.ahrs, S::MAV_SYS_STATUS_AHRS),
    ];
    for (b, f) in bits {
        if b.present {
            present |= f;
        }
        if b.present && b.healthy {
            health |= f;
        }
    }
    (present, health)
}

#[cfg(test)]
#[path = "sensors_tests.rs"]
mod tests;
