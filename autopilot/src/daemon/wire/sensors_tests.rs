//! Tests of `sensors`: the plant's own encoding (plant-sim's bridge) decoded back to
//! SI units, fields whose bits are clear not read, bad values refused with the reason,
//! and the outgoing ESTIMATOR_STATUS and SYS_STATUS bits.

use plant_sim::bridge;
use plant_sim::sensors::{DvlReading, FixReading, HilSample};

use super::*;

fn sample() -> HilSample {
    HilSample {
        time_usec: 7_496_000,
        accel: [0.05, -0.03, -9.78],
        gyro: [0.001, -0.0015, 0.102],
        mag: [0.2, -0.1, 0.43],
        pressure_pa: 101_325.0 + 1025.0 * 9.80665 * 2.0,
        depth: 2.0,
        temperature: 15.0,
        updated: [true; 4],
    }
}

fn hil(h: &HilSample) -> mav::HIL_SENSOR_DATA {
    match bridge::hil_sensor(h) {
        MavMessage::HIL_SENSOR(d) => d,
        m => panic!("{m:?}"),
    }
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn hil_sensor_decodes_to_si_units() {
    let s = sample();
    let t = tick(&hil(&s));
    assert_eq!(t.time_usec, 7_496_000);
    assert!(t.primary);
    let Part::Sample(imu) = t.imu else {
        panic!("{:?}", t.imu)
    };
    assert!((imu.t - 7.496).abs() < 1e-12);
    assert!(close(imu.accel, s.accel, 1e-6), "{:?}", imu.accel);
    assert!(close(imu.gyro, s.gyro, 1e-7), "{:?}", imu.gyro);
    assert!(close(imu.mag.unwrap(), s.mag, 1e-7));
    let Part::Sample(p) = t.pressure else {
        panic!("{:?}", t.pressure)
    };
    // hPa in an f32 on the wire: 0.01 Pa of 121 kPa is f32's resolution.
    assert!((p.pascal - s.pressure_pa).abs() < 0.01, "{}", p.pascal);
}

#[test]
fn fields_whose_bits_are_clear_are_not_read() {
    let mut s = sample();
    s.updated = [true, true, false, false];
    let t = tick(&hil(&s));
    let Part::Sample(imu) = t.imu else { panic!() };
    assert_eq!(imu.mag, None);
    assert_eq!(t.pressure, Part::Absent);
    // Gyro without accelerometer: no IMU sample (the filter needs both).
    s.updated = [false, true, true, true];
    let t = tick(&hil(&s));
    assert_eq!(t.imu, Part::Absent);
    assert_eq!(t.mag_refused, None);
    assert!(matches!(t.pressure, Part::Sample(_)));
    // A stale NaN in a field whose bits are clear is not read either.
    let mut d = hil(&sample());
    d.fields_updated.remove(
        HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_XMAG
            | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_YMAG
            | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_ZMAG,
    );
    d.xmag = f32::NAN;
    let t = tick(&d);
    assert!(matches!(t.imu, Part::Sample(i) if i.mag.is_none()));
    assert_eq!(t.mag_refused, None);
}

#[test]
fn bad_hil_values_are_refused_with_the_reason() {
    let base = hil(&sample());
    let mut d = base.clone();
    d.ygyro = f32::NAN;
    assert_eq!(tick(&d).imu, Part::Refused(WireRefusal::NotFinite));
    let mut d = base.clone();
    d.zacc = 1e30;
    assert_eq!(tick(&d).imu, Part::Refused(WireRefusal::OutOfRange));
    let mut d = base.clone();
    d.xmag = f32::INFINITY;
    let t = tick(&d);
    assert_eq!(t.mag_refused, Some(WireRefusal::NotFinite));
    assert!(
        matches!(t.imu, Part::Sample(i) if i.mag.is_none()),
        "the IMU stays"
    );
    let mut d = base.clone();
    d.abs_pressure = -5.0;
    assert_eq!(tick(&d).pressure, Part::Refused(WireRefusal::OutOfRange));
    let mut d = base.clone();
    d.abs_pressure = f32::NAN;
    assert_eq!(tick(&d).pressure, Part::Refused(WireRefusal::NotFinite));
    let mut d = base;
    d.id = 1;
    assert!(!tick(&d).primary);
}

fn vse(r: &DvlReading) -> mav::VISION_SPEED_ESTIMATE_DATA {
    match bridge::vision_speed_estimate(r) {
        MavMessage::VISION_SPEED_ESTIMATE(d) => d,
        m => panic!("{m:?}"),
    }
}

#[test]
fn dvl_velocity_is_body_frame_and_nan_is_lost_lock() {
    let r = DvlReading {
        time_usec: 7_480_000,
        velocity: [0.5, -0.02, 0.01],
        sigma: 0.01,
        locked: true,
    };
    let d = dvl(&vse(&r));
    assert_eq!(d.time_usec, 7_480_000);
    let s = d.sample.unwrap();
    assert!((s.t - 7.48).abs() < 1e-12);
    assert!(close(s.vel_body.unwrap(), r.velocity, 1e-7));
    let lost = DvlReading {
        velocity: [f64::NAN; 3],
        locked: false,
        ..r
    };
    assert_eq!(dvl(&vse(&lost)).sample.unwrap().vel_body, None);
    let mut m = vse(&r);
    m.y = f32::NAN;
    assert_eq!(dvl(&m).sample, Err(WireRefusal::NotFinite), "partly NaN");
    m.y = 100.0;
    assert_eq!(dvl(&m).sample, Err(WireRefusal::OutOfRange));
}

fn gps(r: &FixReading) -> mav::GPS_INPUT_DATA {
    match bridge::gps_input(r) {
        MavMessage::GPS_INPUT(d) => d,
        m => panic!("{m:?}"),
    }
}

fn reading() -> FixReading {
    FixReading {
        time_usec: 7_000_000,
        week: 2400,
        week_ms: 7_000,
        lat: 43.295_01,
        lon: 5.370_02,
        sigma: 0.2,
        valid: true,
    }
}

#[test]
fn gps_input_gives_a_fix_at_its_time_of_validity_with_its_sigma() {
    let f = fix(&gps(&reading()));
    assert_eq!(f.time_usec, 7_000_000);
    let g = f.fix.unwrap().unwrap();
    assert!((g.lat - 43.295_01).abs() < 1e-9 && (g.lon - 5.370_02).abs() < 1e-9);
    assert!((g.sigma - 0.2).abs() < 1e-6);
    // Placed about the daemon's origin: 1.1 m north, 1.6 m east.
    let (n, e) = mission::Origin {
        lat: 43.2950,
        lon: 5.3700,
    }
    .to_local(g.lat, g.lon);
    assert!(
        (n - 1.113).abs() < 0.01 && (e - 1.621).abs() < 0.01,
        "{n} {e}"
    );
    let none = FixReading {
        valid: false,
        ..reading()
    };
    assert_eq!(fix(&gps(&none)).fix, Ok(None));
}

#[test]
fn a_fix_takes_hdop_when_its_accuracy_is_ignored_and_refuses_without_either() {
    let mut m = gps(&reading());
    m.ignore_flags |= GpsInputIgnoreFlags::GPS_INPUT_IGNORE_FLAG_HORIZONTAL_ACCURACY;
    m.hdop = 1.5;
    let g = fix(&m).fix.unwrap().unwrap();
    assert!((g.sigma - 1.5 * SIGMA_PER_HDOP).abs() < 1e-6);
    m.hdop = f32::from(u16::MAX);
    assert_eq!(fix(&m).fix, Err(WireRefusal::NoAccuracy));
    let mut m = gps(&reading());
    m.horiz_accuracy = f32::NAN;
    m.ignore_flags |= GpsInputIgnoreFlags::GPS_INPUT_IGNORE_FLAG_HDOP;
    assert_eq!(fix(&m).fix, Err(WireRefusal::NoAccuracy));
    let mut m = gps(&reading());
    m.lat = 950_000_000;
    assert_eq!(fix(&m).fix, Err(WireRefusal::OutOfRange));
    let mut m = gps(&reading());
    m.gps_id = 2;
    assert_eq!(fix(&m).fix, Err(WireRefusal::NotPrimary));
}

#[test]
fn estimator_status_and_sys_status_bits() {
    let r = EstimatorReport {
        time_usec: 5,
        attitude: true,
        vertical: true,
        pos_horiz_rel: true,
        vel_ratio: 0.5,
        pos_horiz_accuracy: 0.07,
        pos_vert_accuracy: f64::NAN,
        ..Default::default()
    };
    let MavMessage::ESTIMATOR_STATUS(m) = estimator_status(&r) else {
        panic!()
    };
    use EstimatorStatusFlags as E;
    assert_eq!(
        m.flags,
        E::ESTIMATOR_ATTITUDE
            | E::ESTIMATOR_VELOCITY_VERT
            | E::ESTIMATOR_POS_VERT_ABS
            | E::ESTIMATOR_POS_HORIZ_REL
    );
    assert_eq!((m.time_usec, m.vel_ratio), (5, 0.5));
    assert!((m.pos_horiz_accuracy - 0.07).abs() < 1e-7);
    assert_eq!(m.pos_vert_accuracy, f32::MAX, "never NaN on the wire");
    let on = SensorBit {
        present: true,
        healthy: true,
    };
    let s = SuiteHealth {
        gyro: on,
        accel: on,
        mag: SensorBit {
            present: true,
            healthy: false,
        },
        fix: SensorBit {
            present: false,
            healthy: true,
        },
        ..Default::default()
    };
    use MavSysStatusSensor as S;
    let (present, health) = suite_bits(&s);
    assert_eq!(
        present,
        S::MAV_SYS_STATUS_SENSOR_3D_GYRO
            | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | S::MAV_SYS_STATUS_SENSOR_3D_MAG
    );
    assert_eq!(
        health,
        S::MAV_SYS_STATUS_SENSOR_3D_GYRO | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
    );
}
