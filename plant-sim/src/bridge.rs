//! The one place where MAVLink messages become the simulator's own types and back.
//!
//! Plant to autopilot: ODOMETRY (331) in MAV_FRAME_LOCAL_NED with the measured position
//! and a yaw-only quaternion; velocities and rates NaN (not measured: output feedback);
//! pose covariance from the noise sigma; BATTERY_STATUS (147) with the battery's
//! state; with a `[sensors]` table, HIL_SENSOR (107), VISION_SPEED_ESTIMATE (103) and
//! GPS_INPUT (232) ([`sensor_message`], docs/sensors.md). Autopilot to plant:
//! HIL_ACTUATOR_CONTROLS (93), `controls[0..6]` in [-1, 1].

use mavlink::dialects::common::{
    BATTERY_STATUS_DATA, GPS_INPUT_DATA, GpsFixType, GpsInputIgnoreFlags,
    HIL_ACTUATOR_CONTROLS_DATA, HIL_SENSOR_DATA, HilActuatorControlsFlags, HilSensorUpdatedFlags,
    MavBatteryChargeState, MavBatteryFault, MavBatteryFunction, MavBatteryMode, MavBatteryType,
    MavEstimatorType, MavFrame, MavMessage, MavModeFlag, ODOMETRY_DATA, VISION_SPEED_ESTIMATE_DATA,
};

use crate::battery::BatteryState;
use crate::sensors::{DvlReading, FixReading, HilSample, Reading};
use crate::session::{Controls, Measurement};

/// What a received message means to the simulator.
#[derive(Debug, Clone, PartialEq)]
pub enum Inbound {
    /// A HEARTBEAT: the client is alive (the first one starts the simulation).
    Heartbeat,
    /// Actuator controls, with what had to be repaired.
    Controls {
        /// The validated controls.
        controls: Controls,
        /// How many of the six commands were NaN or infinite (read as 0).
        not_finite: u8,
        /// How many were outside [-1, 1] (clamped).
        out_of_range: u8,
    },
    /// Any other message: not for the simulator.
    Other(&'static str),
}

/// Classifies and validates a received message.
pub fn inbound(msg: &MavMessage) -> Inbound {
    match msg {
        MavMessage::HEARTBEAT(_) => Inbound::Heartbeat,
        MavMessage::HIL_ACTUATOR_CONTROLS(d) => controls(d),
        other => Inbound::Other(mavlink::Message::message_name(other)),
    }
}

fn controls(d: &HIL_ACTUATOR_CONTROLS_DATA) -> Inbound {
    let mut commands = [0.0; 6];
    let (mut not_finite, mut out_of_range) = (0, 0);
    for (c, &raw) in commands.iter_mut().zip(&d.controls) {
        let v = f64::from(raw);
        *c = if !v.is_finite() {
            not_finite += 1;
            0.0
        } else if !(-1.0..=1.0).contains(&v) {
            out_of_range += 1;
            v.clamp(-1.0, 1.0)
        } else {
            v
        };
    }
    Inbound::Controls {
        controls: Controls {
            time_usec: d.time_usec,
            commands,
            armed: d.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            lockstep: d
                .flags
                .contains(HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP),
        },
        not_finite,
        out_of_range,
    }
}

/// The ODOMETRY message of a measurement.
pub fn odometry(m: &Measurement) -> MavMessage {
    let (s, c) = (0.5 * m.eta[3]).sin_cos();
    // Upper-right triangle of the 6x6 pose covariance (x, y, z, roll, pitch, yaw), row
    // major: the diagonal sits at indices 0, 6, 11, 15, 18, 20. Roll and pitch are
    // exactly zero in the 4-DOF model.
    let mut pose_covariance = [0.0f32; 21];
    for (i, idx) in [(0, 0), (1, 6), (2, 11), (3, 20)] {
        pose_covariance[idx] = (m.sigma[i] * m.sigma[i]) as f32;
    }
    let mut velocity_covariance = [0.0f32; 21];
    velocity_covariance[0] = f32::NAN; // unknown: velocities are not measured
    MavMessage::ODOMETRY(ODOMETRY_DATA {
        time_usec: m.time_usec,
        x: m.eta[0] as f32,
        y: m.eta[1] as f32,
        z: m.eta[2] as f32,
        q: [c as f32, 0.0, 0.0, s as f32],
        vx: f32::NAN,
        vy: f32::NAN,
        vz: f32::NAN,
        rollspeed: f32::NAN,
        pitchspeed: f32::NAN,
        yawspeed: f32::NAN,
        pose_covariance,
        velocity_covariance,
        frame_id: MavFrame::MAV_FRAME_LOCAL_NED,
        child_frame_id: MavFrame::MAV_FRAME_BODY_FRD,
        reset_counter: 0,
        estimator_type: MavEstimatorType::MAV_ESTIMATOR_TYPE_MOCAP,
        quality: 100,
    })
}

/// The BATTERY_STATUS of a battery state, as a power-sense module reports a pack whose
/// cells are not measured one by one: the pack voltage in `voltages[0]` (mV, at most
/// 65534) and UINT16_MAX in the other nine (the common.xml convention, and
/// ArduPilot's); `current_battery` (cA), `current_consumed` (mAh), `energy_consumed`
/// (hJ), `battery_remaining` (%, the state of charge); id 0, MAV_BATTERY_FUNCTION_ALL,
/// MAV_BATTERY_TYPE_LION. Unknown: temperature (INT16_MAX), time remaining (0); the
/// charge state is UNDEFINED (the failsafe levels are the autopilot's), no fault.
pub fn battery_status(b: &BatteryState) -> MavMessage {
    let mut voltages = [u16::MAX; 10];
    voltages[0] = (b.voltage_v * 1000.0).round().clamp(0.0, 65534.0) as u16;
    MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
        current_consumed: b.consumed_mah.round().min(f64::from(i32::MAX)) as i32,
        energy_consumed: (b.energy_j / 100.0).round().min(f64::from(i32::MAX)) as i32,
        temperature: i16::MAX,
        voltages,
        current_battery: (b.current_a * 100.0)
            .round()
            .clamp(0.0, f64::from(i16::MAX)) as i16,
        id: 0,
        battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
        mavtype: MavBatteryType::MAV_BATTERY_TYPE_LION,
        battery_remaining: b.remaining_pct() as i8,
        time_remaining: 0,
        charge_state: MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_UNDEFINED,
        voltages_ext: [0; 4],
        mode: MavBatteryMode::MAV_BATTERY_MODE_UNKNOWN,
        // Not `default()`: rust-mavlink's default of a bitmask is its first flag.
        fault_bitmask: MavBatteryFault::empty(),
    })
}

/// The MAVLink message of a sensor reading.
pub fn sensor_message(r: &Reading) -> MavMessage {
    match r {
        Reading::Hil(h) => hil_sensor(h),
        Reading::Dvl(d) => vision_speed_estimate(d),
        Reading::Fix(f) => gps_input(f),
    }
}

/// HIL_SENSOR as PX4's simulator sends it (SimulatorMavlink.cpp): `time_usec` the
/// lockstep tick; accelerations (m/s^2), rates (rad/s), field (gauss) in body FRD;
/// `abs_pressure` (hPa), `pressure_alt` (m, minus the depth), `temperature` (deg C);
/// `diff_pressure` 0; `fields_updated` the bits of the sensors sampled at this tick
/// (accel 0-2, gyro 3-5, mag 6-8, and PX4's baro group 9, 11, 12); `id` 0 (PX4's
/// primary IMU, the one that drives lockstep).
pub fn hil_sensor(h: &HilSample) -> MavMessage {
    use HilSensorUpdatedFlags as F;
    let groups = [
        F::HIL_SENSOR_UPDATED_XACC | F::HIL_SENSOR_UPDATED_YACC | F::HIL_SENSOR_UPDATED_ZACC,
        F::HIL_SENSOR_UPDATED_XGYRO | F::HIL_SENSOR_UPDATED_YGYRO | F::HIL_SENSOR_UPDATED_ZGYRO,
        F::HIL_SENSOR_UPDATED_XMAG | F::HIL_SENSOR_UPDATED_YMAG | F::HIL_SENSOR_UPDATED_ZMAG,
        F::HIL_SENSOR_UPDATED_ABS_PRESSURE
            | F::HIL_SENSOR_UPDATED_PRESSURE_ALT
            | F::HIL_SENSOR_UPDATED_TEMPERATURE,
    ];
    let fields_updated = (0..4)
        .filter(|&i| h.updated[i])
        .fold(F::empty(), |f, i| f | groups[i]);
    let [xacc, yacc, zacc] = h.accel.map(|v| v as f32);
    let [xgyro, ygyro, zgyro] = h.gyro.map(|v| v as f32);
    let [xmag, ymag, zmag] = h.mag.map(|v| v as f32);
    MavMessage::HIL_SENSOR(HIL_SENSOR_DATA {
        time_usec: h.time_usec,
        xacc,
        yacc,
        zacc,
        xgyro,
        ygyro,
        zgyro,
        xmag,
        ymag,
        zmag,
        abs_pressure: (h.pressure_pa / 100.0) as f32,
        diff_pressure: 0.0,
        pressure_alt: (-h.depth) as f32,
        temperature: h.temperature as f32,
        fields_updated,
        id: 0,
    })
}

/// VISION_SPEED_ESTIMATE of a DVL reading: `usec` its time of validity, `x`, `y`, `z`
/// the velocity over ground in the *body* frame (m/s, FRD: what a DVL measures, as
/// BlueOS's DVL extension sends it in its speed-estimate mode; common.xml calls the
/// fields "global" speeds, so a receiver must know this convention); `covariance` the
/// 3x3 diagonal sigma^2; without bottom lock the velocity and the covariance are NaN
/// (common.xml's "unknown" is a NaN first element); `reset_counter` 0.
pub fn vision_speed_estimate(d: &DvlReading) -> MavMessage {
    let covariance = if d.locked {
        let v = (d.sigma * d.sigma) as f32;
        [v, 0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0, v]
    } else {
        [f32::NAN; 9]
    };
    let [x, y, z] = d.velocity.map(|v| v as f32);
    MavMessage::VISION_SPEED_ESTIMATE(VISION_SPEED_ESTIMATE_DATA {
        usec: d.time_usec,
        x,
        y,
        z,
        covariance,
        reset_counter: 0,
    })
}

/// GPS_INPUT of an acoustic fix, as the Water Linked Underwater GPS reaches ArduSub
/// (blueos-ugps-extension) and as ArduPilot reads it (AP_GPS_MAV.cpp): `time_usec` the
/// time of validity (simulation time, the clock of HIL_SENSOR and ODOMETRY; the
/// message goes out `latency` later), `time_week` and `time_week_ms` the same instant
/// in GPS time (ArduPilot timestamps a fix from these when `time_week` > 0 and the fix
/// is 3D); `lat`, `lon` (degE7) on the daemon's flat earth; `ignore_flags` alt, vdop,
/// velocities and their accuracies (the fix is horizontal, the depth comes from the
/// pressure sensor); `hdop` 1, `horiz_accuracy` the sigma (m), `satellites_visible` 10
/// (the topside receiver's); a lost fix: GPS_FIX_TYPE_NO_FIX, lat, lon 0, hdop unknown
/// (UINT16_MAX), `horiz_accuracy` 300 m (the extension's), no satellites.
pub fn gps_input(f: &FixReading) -> MavMessage {
    use GpsInputIgnoreFlags as I;
    let deg_e7 = |d: f64| (d * 1e7).round() as i32;
    MavMessage::GPS_INPUT(GPS_INPUT_DATA {
        time_usec: f.time_usec,
        time_week_ms: f.week_ms,
        lat: if f.valid { deg_e7(f.lat) } else { 0 },
        lon: if f.valid { deg_e7(f.lon) } else { 0 },
        alt: 0.0,
        hdop: if f.valid { 1.0 } else { f32::from(u16::MAX) },
        vdop: f32::from(u16::MAX),
        vn: 0.0,
        ve: 0.0,
        vd: 0.0,
        speed_accuracy: 0.0,
        horiz_accuracy: if f.valid { f.sigma as f32 } else { 300.0 },
        vert_accuracy: 0.0,
        ignore_flags: I::GPS_INPUT_IGNORE_FLAG_ALT
            | I::GPS_INPUT_IGNORE_FLAG_VDOP
            | I::GPS_INPUT_IGNORE_FLAG_VEL_HORIZ
            | I::GPS_INPUT_IGNORE_FLAG_VEL_VERT
            | I::GPS_INPUT_IGNORE_FLAG_SPEED_ACCURACY
            | I::GPS_INPUT_IGNORE_FLAG_VERTICAL_ACCURACY,
        time_week: f.week,
        gps_id: 0,
        fix_type: if f.valid {
            GpsFixType::GPS_FIX_TYPE_3D_FIX
        } else {
            GpsFixType::GPS_FIX_TYPE_NO_FIX
        },
        satellites_visible: if f.valid { 10 } else { 0 },
        yaw: 0,
    })
}

/// Yaw (rad) of a yaw-only quaternion `[w, x, y, z]`, as a client decodes ODOMETRY.
pub fn yaw_of(q: &[f32; 4]) -> f64 {
    let (w, x, y, z) = (q[0] as f64, q[1] as f64, q[2] as f64, q[3] as f64);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::Vector4;

    #[test]
    fn controls_are_repaired_and_flags_read() {
        let mut d = HIL_ACTUATOR_CONTROLS_DATA {
            time_usec: 5000,
            ..Default::default()
        };
        d.controls[..6].copy_from_slice(&[0.5, f32::NAN, 2.0, -3.0, f32::INFINITY, -0.25]);
        d.mode = MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
            | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        d.flags = HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP;
        let Inbound::Controls {
            controls,
            not_finite,
            out_of_range,
        } = inbound(&MavMessage::HIL_ACTUATOR_CONTROLS(d.clone()))
        else {
            panic!("not controls");
        };
        assert_eq!(controls.commands, [0.5, 0.0, 1.0, -1.0, 0.0, -0.25]);
        assert_eq!((not_finite, out_of_range), (2, 2));
        assert!(controls.armed && controls.lockstep);
        assert_eq!(controls.time_usec, 5000);
        d.mode = MavModeFlag::empty();
        d.flags = HilActuatorControlsFlags::empty();
        let Inbound::Controls { controls, .. } = inbound(&MavMessage::HIL_ACTUATOR_CONTROLS(d))
        else {
            panic!()
        };
        assert!(!controls.armed && !controls.lockstep);
    }

    #[test]
    fn battery_status_follows_the_spec() {
        let b = BatteryState {
            voltage_v: 15.2345,
            current_a: 42.126,
            consumed_mah: 1234.4,
            energy_j: 65_432.0,
            soc: 0.876,
        };
        let MavMessage::BATTERY_STATUS(d) = battery_status(&b) else {
            panic!()
        };
        assert_eq!(d.voltages[0], 15235);
        assert!(d.voltages[1..].iter().all(|v| *v == u16::MAX));
        assert_eq!((d.current_battery, d.current_consumed), (4213, 1234));
        assert_eq!((d.energy_consumed, d.battery_remaining), (654, 87));
        assert_eq!(d.mavtype, MavBatteryType::MAV_BATTERY_TYPE_LION);
        assert_eq!(
            d.battery_function,
            MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL
        );
        assert_eq!((d.id, d.temperature, d.time_remaining), (0, i16::MAX, 0));
        assert!(d.fault_bitmask.is_empty());
    }

    #[test]
    fn odometry_carries_pose_only() {
        let m = Measurement {
            time_usec: 123_000,
            eta: Vector4::new(1.5, -2.0, 3.25, -2.5),
            sigma: Vector4::repeat(1e-5),
        };
        let MavMessage::ODOMETRY(o) = odometry(&m) else {
            panic!()
        };
        assert_eq!((o.x, o.y, o.z), (1.5, -2.0, 3.25));
        assert!((yaw_of(&o.q) + 2.5).abs() < 1e-6);
        assert!(o.vx.is_nan() && o.yawspeed.is_nan() && o.velocity_covariance[0].is_nan());
        assert!((o.pose_covariance[0] - 1e-10).abs() < 1e-15 && o.pose_covariance[20] > 0.0);
        assert_eq!(o.frame_id, MavFrame::MAV_FRAME_LOCAL_NED);
        assert_eq!(o.time_usec, 123_000);
    }

    #[test]
    fn hil_sensor_fields_units_and_bits() {
        let h = HilSample {
            time_usec: 4000,
            accel: [0.1, -0.2, -9.8],
            gyro: [0.0, 0.0, 0.3],
            mag: [0.25, 0.0, 0.433],
            pressure_pa: 121_428.5,
            depth: 2.0,
            temperature: 15.0,
            updated: [true, true, false, true],
        };
        let MavMessage::HIL_SENSOR(d) = hil_sensor(&h) else {
            panic!()
        };
        assert_eq!((d.time_usec, d.id), (4000, 0));
        assert_eq!((d.xacc, d.zacc, d.zgyro, d.xmag), (0.1, -9.8, 0.3, 0.25));
        assert_eq!(
            (d.abs_pressure, d.pressure_alt, d.temperature),
            (1214.285, -2.0, 15.0)
        );
        // accel 0-2, gyro 3-5, no mag (6-8), baro 9, 11, 12 (PX4's SensorSource).
        assert_eq!(d.fields_updated.bits(), 0b1_1010_0011_1111);
        let none = HilSample {
            updated: [false; 4],
            ..h
        };
        let MavMessage::HIL_SENSOR(d) = hil_sensor(&none) else {
            panic!()
        };
        assert!(d.fields_updated.is_empty());
    }

    #[test]
    fn vision_speed_estimate_marks_a_lost_lock_with_nan() {
        let mut r = DvlReading {
            time_usec: 200_000,
            velocity: [0.5, -0.1, 0.02],
            sigma: 0.01,
            locked: true,
        };
        let MavMessage::VISION_SPEED_ESTIMATE(v) = vision_speed_estimate(&r) else {
            panic!()
        };
        assert_eq!((v.usec, v.x, v.y, v.z), (200_000, 0.5, -0.1, 0.02));
        assert_eq!(
            v.covariance,
            [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4]
        );
        (r.locked, r.velocity) = (false, [f64::NAN; 3]);
        let MavMessage::VISION_SPEED_ESTIMATE(v) = vision_speed_estimate(&r) else {
            panic!()
        };
        assert!(v.x.is_nan() && v.z.is_nan() && v.covariance.iter().all(|c| c.is_nan()));
    }

    #[test]
    fn gps_input_carries_the_time_of_validity() {
        let mut f = FixReading {
            time_usec: 7_000_000,
            week: 2400,
            week_ms: 7000,
            lat: 43.295_044_9,
            lon: 5.370_061_7,
            sigma: 0.2,
            valid: true,
        };
        let MavMessage::GPS_INPUT(g) = gps_input(&f) else {
            panic!()
        };
        assert_eq!(
            (g.time_usec, g.time_week, g.time_week_ms),
            (7_000_000, 2400, 7000)
        );
        assert_eq!((g.lat, g.lon), (432_950_449, 53_700_617));
        assert_eq!(
            (g.fix_type, g.horiz_accuracy, g.hdop),
            (GpsFixType::GPS_FIX_TYPE_3D_FIX, 0.2, 1.0)
        );
        // The Underwater GPS extension's flags (alt, velocities, speed and vertical
        // accuracy) and vdop.
        assert_eq!(g.ignore_flags.bits(), 1 | 4 | 8 | 16 | 32 | 128);
        f.valid = false;
        let MavMessage::GPS_INPUT(g) = gps_input(&f) else {
            panic!()
        };
        assert_eq!(
            (g.fix_type, g.lat, g.satellites_visible),
            (GpsFixType::GPS_FIX_TYPE_NO_FIX, 0, 0)
        );
        assert_eq!(g.time_usec, 7_000_000);
    }
}
