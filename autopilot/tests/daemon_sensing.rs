//! The daemon's core on the sensor suite alone, in process: plant-sim's session (the
//! plant, its sensors and its lockstep, pure) and its MAVLink encoding (`bridge`)
//! drive the core through the daemon's own decoders, tick by tick, as the two
//! processes do over a socket. Without ODOMETRY each HIL_SENSOR is the tick and the
//! loop flies on the navigator's fused estimate; with it, nothing changes.

use std::time::Duration;

use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::{Actuation, SystemState};
use autopilot::daemon::modes::FlightMode;
use mavlink::dialects::common::MavMessage;
use model::wrap_angle;

mod sensing_rig;

use sensing_rig::{SensorRig, scenario};

/// Station keeping 2 m deep in realistic_current.toml without the ideal pose.
#[test]
fn station_keeping_in_a_current_on_the_fused_estimate() {
    let mut r = SensorRig::new(&scenario("realistic_current.toml", false), None);
    r.run(0.2);
    assert_eq!(r.ap.state(), SystemState::Uninit);
    assert_eq!(r.arm(), AckResult::Denied, "nothing flown yet");
    r.run(4.0);
    let said = |r: &SensorRig, s: &str| r.all_texts.iter().any(|t| t.contains(s));
    assert!(said(&r, "fused estimate"), "{:?}", r.all_texts);
    assert!(said(&r, "Navigation ready"), "{:?}", r.all_texts);
    assert_eq!(r.arm_within(20.0), AckResult::Accepted, "{:?}", r.all_texts);
    println!("armed at {:.1} s: {:?}", r.truth_time(), r.all_texts);
    assert_eq!(r.mode(FlightMode::AltHold), AckResult::Accepted);
    r.depth_setpoint(2.0);
    r.run(10.0);
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
    r.run(5.0);
    // The true pose's error from the reference held.
    let errors = r.run_collect(40.0, |eta, reference| {
        (
            (eta[0] - reference[0]).hypot(eta[1] - reference[1]),
            eta[2] - reference[2],
            wrap_angle(eta[3] - reference[3]),
        )
    });
    let rms = |f: &dyn Fn(&(f64, f64, f64)) -> f64| {
        (errors.iter().map(|e| f(e).powi(2)).sum::<f64>() / errors.len() as f64).sqrt()
    };
    let h_rms = rms(&|e| e.0);
    let h_max = errors.iter().map(|e| e.0).fold(0.0, f64::max);
    let z_rms = rms(&|e| e.1);
    let psi_rms = rms(&|e| e.2).to_degrees();
    println!(
        "in process, 40 s of POSHOLD: horizontal RMS {h_rms:.3} m, max {h_max:.3} m, depth RMS {z_rms:.4} m, heading RMS {psi_rms:.3} deg"
    );
    assert!(r.ap.is_armed(), "{:?}", r.texts());
    assert!(h_rms < 0.3 && h_max < 1.0, "{h_rms} {h_max}");
    assert!(z_rms < 0.05, "{z_rms}");
    assert!(psi_rms < 2.0, "{psi_rms}");
    // Every tick was answered, and flown from the first healthy one on.
    let report = r.ap.sensing_report();
    assert_eq!(report.flying, "fused");
    assert!(report.ticks_flown > 14_000, "{report:?}");
    assert_eq!(r.unanswered, 0);
    // The telemetry says so: SYS_STATUS's sensor bits and ESTIMATOR_STATUS.
    r.outs.clear();
    r.run(2.5);
    let (present, health) = r.last_sys_status();
    use mavlink::dialects::common::MavSysStatusSensor as S;
    let suite = S::MAV_SYS_STATUS_SENSOR_3D_GYRO
        | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | S::MAV_SYS_STATUS_SENSOR_3D_MAG
        | S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        | S::MAV_SYS_STATUS_SENSOR_GPS
        | S::MAV_SYS_STATUS_AHRS;
    assert!(present.contains(suite), "{present:?}");
    assert!(!present.contains(S::MAV_SYS_STATUS_SENSOR_VISION_POSITION));
    let e = r.last_estimator_status().expect("ESTIMATOR_STATUS");
    assert!(e.attitude && e.vertical && e.pos_horiz_rel, "{e:?}");
    assert!(
        e.pos_horiz_accuracy > 0.005 && e.pos_horiz_accuracy < 0.3,
        "{e:?}"
    );
    assert!(e.pos_vert_accuracy < 0.02, "{e:?}");
    println!("SYS_STATUS health {health:?}; {e:?}");
}

/// With the ideal pose on (realistic.toml as shipped), the sensor messages change
/// nothing: the same controls, bit for bit, as when they are not delivered at all.
#[test]
fn with_the_ideal_pose_the_sensors_change_no_control() {
    let run = |deliver: bool| {
        let mut r = SensorRig::new(&scenario("realistic.toml", true), None);
        r.deliver_sensors = deliver;
        r.run(1.5);
        assert_eq!(r.arm(), AckResult::Accepted);
        assert_eq!(r.mode(FlightMode::AltHold), AckResult::Accepted);
        r.depth_setpoint(1.0);
        r.run(5.0);
        (r.answers, r.ap.sensing_report())
    };
    let (with, report) = run(true);
    let (without, _) = run(false);
    assert_eq!(with.len(), without.len());
    assert!(with == without, "the controls differ");
    assert_eq!(report.flying, "ideal");
    assert_eq!(report.ticks_flown, 0);
    let imu = &report.kinds[0].1;
    assert!(
        imu.accepted > 1000,
        "the navigator ran meanwhile: {report:?}"
    );
}

/// Readings that are not finite, out of range or out of order are refused and counted
/// before the navigator, and the vehicle flies on.
#[test]
fn bad_readings_are_refused_counted_and_never_flown() {
    let mut r = SensorRig::new(
        &scenario("realistic_current.toml", false),
        Some(Box::new(|k, msg: &mut MavMessage| match msg {
            MavMessage::HIL_SENSOR(h) if k % 97 == 0 => h.xgyro = f32::NAN,
            MavMessage::HIL_SENSOR(h) if k % 89 == 0 => h.abs_pressure = 1e12,
            MavMessage::VISION_SPEED_ESTIMATE(v) if k % 7 == 0 => v.y = f32::INFINITY,
            MavMessage::GPS_INPUT(g) if k % 5 == 0 => g.lat += 450,
            _ => {}
        })),
    );
    r.run(5.0);
    assert_eq!(r.arm_within(20.0), AckResult::Accepted, "{:?}", r.all_texts);
    assert_eq!(r.mode(FlightMode::AltHold), AckResult::Accepted);
    r.depth_setpoint(2.0);
    r.run(10.0);
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
    r.run(5.0);
    let errors = r.run_collect(20.0, |eta, reference| {
        (eta[0] - reference[0]).hypot(eta[1] - reference[1])
    });
    let drift = errors.iter().fold(0.0f64, |a, b| a.max(*b));
    println!("largest horizontal error from the reference: {drift:.3} m");
    let report = r.ap.sensing_report();
    println!("{report:#?}");
    let kind = |name: &str| &report.kinds.iter().find(|(n, _)| *n == name).unwrap().1;
    let wire = |name: &str, why: &str| {
        kind(name)
            .wire_refused
            .iter()
            .find(|(r, _)| *r == why)
            .map_or(0, |(_, n)| *n)
    };
    assert!(wire("imu", "not_finite") > 50, "{report:?}");
    assert!(wire("pressure", "out_of_range") > 10, "{report:?}");
    assert!(wire("dvl", "not_finite") > 10, "{report:?}");
    // 450e-7 deg of latitude: 5 m jumps, which the navigator's gate refuses.
    let fix = kind("fix");
    let gated = fix
        .refused
        .iter()
        .find(|(r, _)| *r == "innovation")
        .map_or(0, |(_, n)| *n);
    assert!(gated >= 3, "{fix:?}");
    assert!(drift < 0.5, "held within {drift} m");
    assert_eq!(r.unanswered, 0);
}

/// A plant that sends the ideal pose and the sensors, flown on the sensors by choice
/// (`source = "sensors"`): the HIL_SENSOR is answered, ODOMETRY counted, not flown.
#[test]
fn source_sensors_flies_the_fused_estimate_beside_odometry() {
    let mut r = SensorRig::with_source(&scenario("realistic.toml", true), "sensors", None);
    r.run(4.0);
    assert_eq!(r.arm_within(20.0), AckResult::Accepted, "{:?}", r.all_texts);
    r.run(2.0);
    let report = r.ap.sensing_report();
    assert_eq!(report.flying, "fused");
    assert!(
        report.odometry_not_flown > 1000 && report.ticks_flown > 400,
        "{report:?}"
    );
    assert_eq!(r.unanswered, 0);
}

/// The first tick of `auto` waits for an ODOMETRY; none coming, a timer answers it.
#[test]
fn the_first_tick_waits_for_the_source_then_a_timer_answers_it() {
    let mut r = SensorRig::new(&scenario("realistic.toml", false), None);
    let first = r.deliver_tick();
    assert_eq!(first, None, "not answered at once");
    let deadline = r.ap.poll_timeout().expect("a timer");
    assert!(deadline <= r.wall + Duration::from_millis(100));
    r.ap.handle_timeout(deadline);
    let act: Actuation = r.ap.poll_plant().expect("answered by the timer");
    assert!(!act.armed && act.lockstep && act.time_usec == 0);
}

/// The fault detector on the sensor suite (its residual the IMU's): station keeping in
/// the current declares nothing, then thruster 3 losing 75 % is named within a second
/// and the vehicle holds on.
#[test]
fn a_thruster_loss_is_named_on_the_fused_estimate_and_nothing_before() {
    const FAULT_T: f64 = 35.0;
    let mut s = scenario("realistic_current.toml", false);
    s.faults = vec![plant_sim::fault::Fault::loss(2, 0.75, FAULT_T)];
    let mut r = SensorRig::holding(&s, None);
    while r.truth_time() < FAULT_T - 0.01 {
        r.step();
    }
    let before: Vec<_> = r
        .all_texts
        .iter()
        .filter(|t| t.starts_with("Thruster"))
        .cloned()
        .collect();
    assert!(before.is_empty(), "declared before the fault: {before:?}");
    r.run(3.0);
    let named = r
        .all_texts
        .iter()
        .find(|t| t.starts_with("Thruster"))
        .cloned()
        .unwrap_or_default();
    println!("after the loss at {FAULT_T} s: {named:?}");
    let m = named
        .strip_prefix("Thruster 3 fault: ")
        .and_then(|rest| rest.split_once("% effective (t="))
        .expect("thruster 3 named alone");
    let eff: f64 = m.0.parse().expect("a percentage");
    let at: f64 = m.1.trim_end_matches("s)").parse().expect("a time");
    assert!((eff / 100.0 - 0.25).abs() <= 0.15, "{named}");
    assert!((0.0..=1.0).contains(&(at - FAULT_T)), "{named}");
    assert!(r.ap.is_armed() && r.ap.mode() == FlightMode::PosHold);
}
