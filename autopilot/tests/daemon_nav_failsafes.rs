//! The failsafes of the fused estimate, in process (plant-sim's session and MAVLink
//! encoding driving the core, as `daemon_sensing.rs`): a 30 s fix dropout is dead
//! reckoning on the DVL, said and survived; losing the DVL as well loses the position
//! and FS_EKF_ACTION acts; a failed pressure sensor releases the vertical axis and
//! FS_DEPTH_ACTION surfaces; 5 m fix spikes are refused by the gate and never flown.
//! Scenarios: `realistic.toml` without the ideal pose, its sensor tables changed.

use autopilot::daemon::commands::AckResult;
use autopilot::daemon::modes::FlightMode;
use mavlink::dialects::common::MavMessage;

mod sensing_rig;

use plant_sim::sensors::config::{PressureFailure, SensorsConfig};
use sensing_rig::{SensorRig, scenario};

/// realistic.toml without the ideal pose, its sensors' tables changed by `f`.
fn variant(f: impl FnOnce(&mut SensorsConfig)) -> plant_sim::Scenario {
    let mut s = scenario("realistic.toml", false);
    f(s.sensors.as_mut().expect("a sensor suite"));
    s
}

/// The fault detector, on throughout, declared nothing: no thruster failed.
fn no_fault_declared(r: &SensorRig) {
    let declared: Vec<_> = r
        .all_texts
        .iter()
        .filter(|t| t.starts_with("Thruster"))
        .collect();
    assert!(declared.is_empty(), "{declared:?} {:?}", r.all_texts);
}

/// Armed, 2 m deep in POSHOLD from about 16 s (the fault detector on, its default:
/// on the sensor suite its residual is the IMU's).
fn holding(s: &plant_sim::Scenario) -> SensorRig {
    SensorRig::holding(s, None)
}

fn said(r: &SensorRig, s: &str) -> Option<String> {
    r.all_texts.iter().find(|t| t.contains(s)).cloned()
}

/// Runs until simulation time `t`, sampling ESTIMATOR_STATUS's horizontal accuracy
/// and the truth's horizontal error from the reference every second.
fn run_until(r: &mut SensorRig, t: f64) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    while r.truth_time() < t {
        r.run(1.0);
        let eta = r.truth();
        let reference = r.ap.debug_reference().pos;
        let acc = r
            .last_estimator_status()
            .map_or(f64::NAN, |e| e.pos_horiz_accuracy);
        let err = (eta[0] - reference[0]).hypot(eta[1] - reference[1]);
        out.push((r.truth_time(), acc, err));
    }
    out
}

#[test]
fn a_thirty_second_fix_dropout_is_dead_reckoned_on_the_dvl_and_survived() {
    let s = variant(|c| c.fix.as_mut().unwrap().dropouts = vec![[25.0, 55.0]]);
    let mut r = holding(&s);
    assert!(r.truth_time() < 25.0, "{}", r.truth_time());
    let before = run_until(&mut r, 24.0);
    let at_start = before.last().unwrap().1;
    let during = run_until(&mut r, 55.0);
    let peak = during.iter().map(|x| x.1).fold(0.0, f64::max);
    let err_max = during.iter().map(|x| x.2).fold(0.0, f64::max);
    let no_fix = said(&r, "no position fix for").expect("the dead-reckoning text");
    assert!(
        r.ap.is_armed() && r.ap.mode() == FlightMode::PosHold,
        "{:?}",
        r.all_texts
    );
    assert!(said(&r, "failsafe").is_none(), "{:?}", r.all_texts);
    run_until(&mut r, 62.0);
    let back = said(&r, "position fixes back after").expect("the recovery text");
    let report = r.ap.sensing_report().failsafes;
    println!(
        "{no_fix} / {back}; horizontal 1-sigma (ESTIMATOR_STATUS, root-sum-square) {at_start:.3} m before, \
         {peak:.3} m after 30 s; truth from the held reference: max {err_max:.3} m; {report:?}"
    );
    assert!(
        no_fix.contains("for 3 s") || no_fix.contains("for 4 s"),
        "{no_fix}"
    );
    assert!(
        peak < 0.5,
        "30 s on the DVL stays far under FS_EKF_THRESH: {peak}"
    );
    assert!(err_max < 1.0, "{err_max}");
    assert_eq!(
        (report.dead_reckoning, report.position_lost),
        (1, 0),
        "{report:?}"
    );
    assert!(
        report.longest_gap_s > 29.0 && report.longest_gap_s < 33.0,
        "{report:?}"
    );
    assert!(report.last_drift_m < 1.0, "{report:?}");
    assert!(r.ap.is_armed() && r.ap.mode() == FlightMode::PosHold);
    no_fault_declared(&r);
}

#[test]
fn losing_the_dvl_too_loses_the_position_and_the_failsafe_holds_depth_and_heading() {
    let s = variant(|c| {
        c.fix.as_mut().unwrap().dropouts = vec![[25.0, 60.0]];
        c.dvl.as_mut().unwrap().lock_losses = Some(vec![[30.0, 60.0]]);
    });
    let mut r = holding(&s);
    run_until(&mut r, 30.0);
    assert_eq!(r.ap.mode(), FlightMode::PosHold);
    let during = run_until(&mut r, 59.0);
    eprintln!(
        "1-sigma and truth error each second: {:?}",
        during
            .iter()
            .map(|x| (
                x.0.round(),
                (x.1 * 100.0).round() / 100.0,
                (x.2 * 100.0).round() / 100.0
            ))
            .collect::<Vec<_>>()
    );
    let dvl = said(&r, "DVL velocity lost").expect("the DVL text");
    let lost = said(&r, "position lost, 1-sigma").expect("the position text");
    let acted = said(
        &r,
        "Navigation failsafe: POSHOLD needs a position: ALT_HOLD",
    )
    .expect("the action");
    println!(
        "{dvl} / {lost} / {acted}; 1-sigma each second: {:?}",
        during
            .iter()
            .map(|x| (x.0.round(), (x.1 * 100.0).round() / 100.0))
            .collect::<Vec<_>>()
    );
    assert_eq!(r.ap.mode(), FlightMode::AltHold, "{:?}", r.all_texts);
    assert!(r.ap.is_armed());
    // Depth still held while the position is gone.
    assert!((r.truth()[2] - 2.0).abs() < 0.1, "{:?}", r.truth());
    // Entering POSHOLD again while it lasts is refused, with the reason.
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Denied);
    assert!(
        said(
            &r,
            "POSHOLD requires a position: the navigator's position is lost"
        )
        .is_some(),
        "{:?}",
        r.all_texts
    );
    r.run(0.1);
    assert_eq!(r.ap.mode(), FlightMode::AltHold, "{:?}", r.texts());
    run_until(&mut r, 66.0);
    assert!(
        said(&r, "position good again").is_some(),
        "{:?}",
        r.all_texts
    );
    assert!(
        said(&r, "DVL velocity back after").is_some(),
        "{:?}",
        r.all_texts
    );
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
    r.run(2.0);
    assert_eq!(r.ap.mode(), FlightMode::PosHold, "{:?}", r.all_texts);
    let rep = r.ap.sensing_report().failsafes;
    assert_eq!((rep.position_lost, rep.dvl_lost), (1, 1), "{rep:?}");
    no_fault_declared(&r);
}

#[test]
fn a_failed_pressure_sensor_surfaces_thrusting_up_without_depth_control() {
    let s = variant(|c| c.pressure.as_mut().unwrap().failures = Some(vec![[25.0, 1000.0]]));
    let mut r = holding(&s);
    run_until(&mut r, 25.0);
    let z0 = r.truth()[2];
    run_until(&mut r, 27.5);
    let lost = said(&r, "Depth sensor error").expect("the depth text");
    let acted = said(&r, "Depth failsafe: POSHOLD needs the depth: SURFACE").expect("the action");
    assert_eq!(r.ap.mode(), FlightMode::Surface);
    run_until(&mut r, 45.0);
    let z1 = r.truth()[2];
    let refused =
        r.ap.sensing_report()
            .kinds
            .iter()
            .find(|k| k.0 == "pressure")
            .unwrap()
            .1
            .clone();
    println!("{lost} / {acted}; depth {z0:.2} m -> {z1:.2} m; pressure {refused:?}");
    assert!(lost.contains("no pressure accepted"), "{lost}");
    assert!(z1 < 0.3, "surfaced: {z1}");
    assert!(r.ap.is_armed());
    assert!(
        refused
            .wire_refused
            .iter()
            .any(|(why, n)| *why == "not_finite" && *n > 100),
        "{refused:?}"
    );
    no_fault_declared(&r);
}

#[test]
fn a_stuck_pressure_sensor_is_detected_and_surfaced() {
    let s = variant(|c| {
        let p = c.pressure.as_mut().unwrap();
        p.failures = Some(vec![[25.0, 1000.0]]);
        p.failure = Some(PressureFailure::Stuck);
    });
    let mut r = holding(&s);
    run_until(&mut r, 28.0);
    let lost = said(&r, "Depth sensor error").expect("the depth text");
    assert!(lost.contains("pressure stuck"), "{lost}");
    assert_eq!(r.ap.mode(), FlightMode::Surface, "{:?}", r.all_texts);
    no_fault_declared(&r);
}

#[test]
fn five_metre_fix_spikes_are_refused_and_never_flown() {
    // 5 % of the fixes are 5 m spikes (the shipped 2 %: a few a minute). Not more: the
    // navigator fuses its first fix ungated (it initializes the position), and with
    // 8 % or more the first fix of this seed is a spike; the true fixes are then
    // refused until it re-acquires, 5 m over, some 25 s later (docs/navigation.md).
    let s = variant(|c| c.fix.as_mut().unwrap().outlier_probability = Some(0.05));
    let mut r = holding(&s);
    let errs = run_until(&mut r, 130.0);
    let err_max = errs.iter().skip(3).map(|x| x.2).fold(0.0, f64::max);
    let fix =
        r.ap.sensing_report()
            .kinds
            .iter()
            .find(|k| k.0 == "fix")
            .unwrap()
            .1
            .clone();
    let innovation = fix
        .refused
        .iter()
        .find(|x| x.0 == "innovation")
        .map_or(0, |x| x.1);
    println!("fix counters {fix:?}; truth from the held reference: max {err_max:.3} m");
    assert!(innovation >= 5 && fix.reacquired == 0, "{fix:?}");
    assert!(err_max < 0.3, "{err_max}");
    assert!(said(&r, "Position jumped").is_none(), "{:?}", r.all_texts);
    assert!(said(&r, "failsafe").is_none(), "{:?}", r.all_texts);
    no_fault_declared(&r);
}

/// Stamps that go back in time are refused at the wire and counted, and change nothing:
/// a DVL sample or a fix stamped before its predecessor, a tick stamped as the previous
/// one (the navigator never sees them; the vehicle holds on).
#[test]
fn out_of_order_stamps_are_refused_and_counted() {
    let s = variant(|_| {});
    let glitch: sensing_rig::Glitch = Box::new(|k, msg: &mut MavMessage| match msg {
        MavMessage::VISION_SPEED_ESTIMATE(v) if k % 13 == 0 => {
            v.usec = v.usec.saturating_sub(300_000)
        }
        MavMessage::GPS_INPUT(g) if k % 7 == 0 => {
            g.time_usec = g.time_usec.saturating_sub(2_000_000)
        }
        _ => {}
    });
    let mut r = SensorRig::holding(&s, Some(glitch));
    let errs = run_until(&mut r, 60.0);
    let err_max = errs.iter().skip(3).map(|x| x.2).fold(0.0, f64::max);
    let report = r.ap.sensing_report();
    let wire = |name: &str| {
        let k = &report.kinds.iter().find(|k| k.0 == name).unwrap().1;
        k.wire_refused
            .iter()
            .find(|x| x.0 == "out_of_order")
            .map_or(0, |x| x.1)
    };
    println!(
        "out of order: dvl {}, fix {}; held within {err_max:.3} m",
        wire("dvl"),
        wire("fix")
    );
    assert!(wire("dvl") >= 5 && wire("fix") >= 3, "{report:?}");
    assert!(err_max < 0.5, "{err_max}");
    assert!(r.ap.is_armed() && r.ap.mode() == FlightMode::PosHold);
    no_fault_declared(&r);
}
