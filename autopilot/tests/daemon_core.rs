//! The daemon's logic in the loop with the in-process plant, time simulated: modes,
//! setpoints, failsafes, parameters, commands (the same code the daemon runs; the
//! socket tests are in `daemon_e2e.rs` and `tests/acceptance`).

use std::path::Path;
use std::time::Duration;

use autopilot::daemon::AutopilotConfig;
use autopilot::daemon::commands::{AckResult, Command};
use autopilot::daemon::io::{GcsInput, Out, Setpoint, SetpointUse, Sticks, SystemState};
use autopilot::daemon::modes::FlightMode;
use mavlink::dialects::common::MavCmd;
use model::wrap_angle;
use plant_sim::Scenario;

mod common;

use common::{Rig, config_dir};

fn z_and_yaw() -> SetpointUse {
    SetpointUse {
        pos: [false, false, true],
        yaw: true,
        ..Default::default()
    }
}

#[test]
fn arming_needs_a_plant_and_a_converged_estimate() {
    let mut r = Rig::new("dive.toml");
    assert_eq!(r.arm(), AckResult::Denied);
    assert!(
        r.texts().iter().any(|t| t.contains("plant link down")),
        "{:?}",
        r.texts()
    );
    r.run(0.2);
    assert_eq!(r.arm(), AckResult::Denied);
    assert!(r.texts().iter().any(|t| t.contains("not converged")));
    r.run(1.0);
    assert_eq!(r.arm(), AckResult::Accepted);
    assert!(r.ap.is_armed());
    assert_eq!(r.ap.state(), SystemState::Active);
}

#[test]
fn alt_hold_reaches_depth_and_heading() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    assert_eq!(r.arm(), AckResult::Accepted);
    assert_eq!(r.mode(FlightMode::AltHold), AckResult::Accepted);
    r.setpoint([0.0, 0.0, 2.0], std::f64::consts::FRAC_PI_2, z_and_yaw());
    r.run(20.0);
    let eta = r.plant.state().eta;
    assert!((eta[2] - 2.0).abs() < 0.05, "depth {}", eta[2]);
    assert!(
        wrap_angle(eta[3] - std::f64::consts::FRAC_PI_2).abs() < 2f64.to_radians(),
        "yaw {}",
        eta[3]
    );
}

#[test]
fn guided_streams_eq34_like_the_paper() {
    // The paper's frame and Scenario 1's disturbance, starting after the arming.
    let text = std::fs::read_to_string(config_dir().join("scenarios/paper_s1.toml"))
        .unwrap()
        .replace("scale = 200.0", "scale = 200.0\nstart = 10.0")
        .replace("duration = 100.0\n", "")
        .replace("\"../", &format!("\"{}/", config_dir().display()));
    let path = std::env::temp_dir().join(format!("core-s1-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let cfg_text = std::fs::read_to_string(config_dir().join("autopilot.toml"))
        .unwrap()
        .replace("frames/vectored6.toml", "frames/paper.toml")
        // The paper's plant has no surface; eq (34) rises to z = -3 m.
        .replace("min_depth = 0.0", "min_depth = -5.0")
        .replace(
            "\"vehicle.toml\"",
            &format!("\"{}\"", config_dir().join("vehicle.toml").display()),
        )
        .replace(
            "\"frames/paper.toml\"",
            &format!("\"{}\"", config_dir().join("frames/paper.toml").display()),
        )
        .replace(
            "\"controllers.toml\"",
            &format!("\"{}\"", config_dir().join("controllers.toml").display()),
        )
        .replace(
            "\"fdi.toml\"",
            &format!("\"{}\"", config_dir().join("fdi.toml").display()),
        );
    let cfg_path = std::env::temp_dir().join(format!("core-ap-{}.toml", std::process::id()));
    std::fs::write(&cfg_path, cfg_text).unwrap();
    let cfg = AutopilotConfig::load(&cfg_path).unwrap();
    let s = Scenario::load(Path::new(&path)).unwrap();
    let mut r = Rig::with(&cfg, &s);
    for (id, v) in [
        ("REF_BW", 3.0),
        ("REF_VEL_XY", 2.0),
        ("REF_VEL_Z", 2.0),
        ("REF_ACC_XY", 10.0),
        ("REF_ACC_Z", 10.0),
        ("REF_JERK", 100.0),
        ("REF_YAW_RATE", 2.0),
        ("REF_YAW_ACC", 10.0),
    ] {
        r.gcs(GcsInput::ParamSet {
            id: id.into(),
            value: v as f32,
        });
    }
    r.run(2.0);
    assert_eq!(r.arm(), AckResult::Accepted);
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
    r.run(7.5);
    assert_eq!(r.mode(FlightMode::Guided), AckResult::Accepted);
    r.run(0.5);
    let traj = guidance::PaperTrajectory;
    let mut sq = 0.0;
    let all = SetpointUse {
        pos: [true; 3],
        vel: [true; 3],
        acc: [true; 3],
        yaw: true,
        yaw_rate: true,
    };
    for _ in 0..5000 {
        let tau = r.t() - 10.0;
        let ref_ = guidance::ReferenceSource::sample(&traj, tau);
        r.gcs(GcsInput::Setpoint(Setpoint {
            local_ned: true,
            used: all,
            pos: [ref_.pos[0], ref_.pos[1], ref_.pos[2]],
            vel: [ref_.vel[0], ref_.vel[1], ref_.vel[2]],
            acc: [ref_.acc[0], ref_.acc[1], ref_.acc[2]],
            yaw: ref_.pos[3],
            yaw_rate: ref_.vel[3],
        }));
        for _ in 0..20 {
            let tau = r.t() - 10.0;
            let x = guidance::ReferenceSource::sample(&traj, tau).pos;
            let mut e = r.plant.state().eta - x;
            e[3] = wrap_angle(e[3]);
            sq += (e[0] * e[0]
                + e[1] * e[1]
                + e[2] * e[2]
                + 18.0 / std::f64::consts::PI * e[3] * e[3])
                * 1e-3;
            r.run(0.001);
        }
    }
    let rmset = sq.sqrt();
    // The in-process figure of the default, FADSC+NRESO, in Scenario 1 is 1.451
    // (docs/controller-research.md); the daemon shapes the initial step, and must stay
    // within 25%.
    assert!((rmset - 1.451).abs() < 0.25 * 1.451, "RMSET {rmset}");
}

#[test]
fn gcs_heartbeat_loss_triggers_the_configured_failsafe() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    r.arm();
    r.mode(FlightMode::AltHold);
    r.run(2.0);
    // The last heartbeat went out at t = 3 s.
    r.gcs_alive = false;
    r.outs.clear();
    r.run(4.45);
    assert_eq!(
        r.ap.mode(),
        FlightMode::AltHold,
        "not before FS_GCS_TIMEOUT (5 s)"
    );
    r.run(0.1);
    assert_eq!(r.ap.mode(), FlightMode::Surface);
    assert_eq!(r.ap.state(), SystemState::Critical);
    assert!(
        r.texts().iter().any(|t| t.contains("GCS heartbeat lost")),
        "{:?}",
        r.texts()
    );
    r.gcs(GcsInput::Heartbeat { gcs: true });
    assert!(r.texts().iter().any(|t| t.contains("failsafe cleared")));
    assert_eq!(r.ap.state(), SystemState::Active);
    // POSHOLD does not need a GCS: no failsafe there.
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    r.arm();
    r.mode(FlightMode::PosHold);
    r.gcs_alive = false;
    r.run(8.0);
    assert_eq!(r.ap.mode(), FlightMode::PosHold);
}

#[test]
fn plant_loss_disarms_and_reports_emergency() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    r.arm();
    r.outs.clear();
    // No more measurements: wall time goes on.
    r.wall += Duration::from_millis(200);
    r.ap.handle_timeout(r.wall);
    assert!(r.ap.is_armed(), "within FS_PLANT_TIMEOUT");
    r.wall += Duration::from_millis(60);
    r.ap.handle_timeout(r.wall);
    r.drain();
    assert!(!r.ap.is_armed());
    assert_eq!(r.ap.state(), SystemState::Emergency);
    assert!(r.texts().iter().any(|t| t.contains("Plant link lost")));
    r.run(0.01);
    assert_eq!(r.ap.state(), SystemState::Standby, "recovered, disarmed");
    assert!(r.texts().iter().any(|t| t.contains("recovered")));
}

#[test]
fn guided_position_targets_persist_velocity_streams_go_stale_bad_ones_are_refused() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    r.arm();
    r.mode(FlightMode::Guided);
    let used = SetpointUse {
        pos: [true; 3],
        ..Default::default()
    };
    let start = r.ap.debug_reference().pos;
    r.outs.clear();
    r.setpoint([f64::NAN, 0.0, 1.0], 0.0, used);
    assert!(
        r.texts().iter().any(|t| t.contains("NaN")),
        "{:?}",
        r.texts()
    );
    // A NaN in a field the mask ignores is fine. One position target, flown along the
    // straight line and held long after SP_TIMEOUT: no stream needed.
    r.outs.clear();
    let goal = [3.0, -4.0, 1.0];
    r.setpoint(goal, f64::NAN, used);
    let mut worst = 0.0f64;
    for _ in 0..300 {
        r.run(0.1);
        let p = r.ap.debug_reference().pos;
        let d = [p[0] - start[0], p[1] - start[1], p[2] - start[2]];
        let g = [goal[0] - start[0], goal[1] - start[1], goal[2] - start[2]];
        let k =
            (d[0] * g[0] + d[1] * g[1] + d[2] * g[2]) / (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        let off = (0..3)
            .map(|i| (d[i] - k * g[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        worst = worst.max(off);
    }
    assert!(
        !r.texts().iter().any(|t| t.contains("stale")),
        "{:?}",
        r.texts()
    );
    let p = r.ap.debug_reference().pos;
    assert!((0..3).all(|i| (p[i] - goal[i]).abs() < 1e-3), "{p:?}");
    // On the line but for the motion the reference had when the target came (the
    // shaper's offset takes it out within its bandwidth).
    assert!(worst < 0.02, "the reference stays on the line: {worst}");
    // A velocity stream goes stale after SP_TIMEOUT and is held there.
    r.outs.clear();
    r.gcs(GcsInput::Setpoint(Setpoint {
        local_ned: true,
        used: SetpointUse {
            vel: [true, false, false],
            ..Default::default()
        },
        pos: [0.0; 3],
        vel: [0.2, 0.0, 0.0],
        acc: [0.0; 3],
        yaw: 0.0,
        yaw_rate: 0.0,
    }));
    r.run(1.5);
    assert!(
        r.texts().iter().any(|t| t.contains("stale")),
        "{:?}",
        r.texts()
    );
    let target = r.ap.debug_reference();
    assert!(target.pos[0] > goal[0] + 0.05, "the velocity moved it");
    r.run(5.0);
    assert!(
        (r.ap.debug_reference().pos - target.pos).norm() < 0.2,
        "held near where the stream stopped"
    );
}

#[test]
fn sticks_drive_manual_and_alt_hold() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    r.arm();
    r.mode(FlightMode::AltHold);
    r.setpoint([0.0, 0.0, 1.0], 0.0, z_and_yaw());
    for _ in 0..100 {
        r.gcs(GcsInput::Sticks(Sticks {
            x: Some(0.5),
            y: Some(0.0),
            z: Some(0.0),
            r: Some(0.0),
        }));
        r.run(0.1);
    }
    let s = r.plant.state();
    assert!(s.eta[0] > 1.0, "pushed forward: x = {}", s.eta[0]);
    assert!((s.eta[2] - 1.0).abs() < 0.05, "depth held: {}", s.eta[2]);
    // Stale sticks read as neutral.
    r.run(5.0);
    assert!(r.plant.state().nu[0].abs() < 0.05);
}

#[test]
fn parameters_are_range_checked_and_auto_needs_a_mission() {
    let mut r = Rig::new("dive.toml");
    r.outs.clear();
    r.gcs(GcsInput::ParamSet {
        id: "FADSC_K1_X".into(),
        value: -1.0,
    });
    assert!(
        r.texts().iter().any(|t| t.contains("out of range")),
        "{:?}",
        r.texts()
    );
    assert!(
        matches!(r.outs.iter().find(|o| matches!(o, Out::ParamValue { .. })), Some(Out::ParamValue { value, .. }) if *value == 3.0)
    );
    r.gcs(GcsInput::ParamSet {
        id: "FAESO_EY_MIN".into(),
        value: 0.5,
    });
    assert!(
        r.texts().iter().any(|t| t.contains("FAESO_EY_MIN")),
        "min above max refused"
    );
    r.outs.clear();
    r.gcs(GcsInput::ParamSet {
        id: "FADSC_K1_X".into(),
        value: 4.0,
    });
    assert!(matches!(r.outs.last(), Some(Out::ParamValue { value, .. }) if *value == 4.0));
    r.run(1.5);
    r.arm();
    r.outs.clear();
    r.gcs(GcsInput::ParamSet {
        id: "CTRL_SCHEME".into(),
        value: 2.0,
    });
    assert!(r.texts().iter().any(|t| t.contains("disarm first")));
    assert_eq!(r.mode(FlightMode::Auto), AckResult::Denied);
    assert_eq!(
        r.command(
            Command::Unsupported,
            MavCmd::MAV_CMD_DO_FLIGHTTERMINATION,
            0
        ),
        AckResult::Unsupported
    );
}

#[test]
fn a_repeated_command_is_answered_not_repeated() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
    r.run(0.5);
    let hold = r.ap.debug_reference();
    // The same DO_SET_MODE again with confirmation 1: same answer, no re-entry.
    assert_eq!(
        r.command(
            Command::SetMode {
                custom_mode: Some(FlightMode::PosHold.custom_mode())
            },
            MavCmd::MAV_CMD_DO_SET_MODE,
            1
        ),
        AckResult::Accepted
    );
    assert_eq!(r.ap.debug_reference().pos, hold.pos);
}
