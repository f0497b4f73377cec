//! Thruster faults in the daemon's core, in the loop with the in-process plant: a
//! station-keeping dive in a current loses 75 % of thruster 3 at 15 s; the daemon names
//! it, reallocates and keeps the vehicle on station.

use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::{GcsInput, SetpointUse, SystemState};
use autopilot::daemon::modes::FlightMode;

mod common;

use common::Rig;

fn dive(r: &mut Rig) {
    r.run(1.5);
    assert_eq!(r.arm(), AckResult::Accepted);
    assert_eq!(r.mode(FlightMode::AltHold), AckResult::Accepted);
    r.setpoint(
        [0.0, 0.0, 2.0],
        0.0,
        SetpointUse {
            pos: [false, false, true],
            yaw: true,
            ..Default::default()
        },
    );
    r.run(1.0);
    assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
}

#[test]
fn a_thruster_losing_thrust_is_named_and_flown_around() {
    let mut r = Rig::new("fault_dive.toml");
    dive(&mut r);
    r.run(15.0 - r.t());
    assert!(
        !r.ap.fault_active(),
        "no false alarm before the fault: {:?}",
        r.texts()
    );
    let held = r.plant.state().eta;
    r.outs.clear();
    let mut named_at = None;
    let mut worst: f64 = 0.0;
    while r.t() < 30.0 {
        r.run(0.01);
        if named_at.is_none() && r.texts().iter().any(|t| t.starts_with("Thruster 3 ")) {
            named_at = Some(r.t());
        }
        let eta = r.plant.state().eta;
        worst = worst.max((eta[0] - held[0]).hypot(eta[1] - held[1]));
    }
    let at = named_at.unwrap_or_else(|| panic!("thruster 3 not named: {:?}", r.texts()));
    println!(
        "thruster 3 named {:.3} s after the fault; texts {:?}",
        at - 15.0,
        r.texts()
    );
    assert!(at - 15.0 <= 1.0, "named {:.3} s after the fault", at - 15.0);
    let e = r.ap.thruster_effectiveness();
    assert!((e[2] - 0.25).abs() < 0.15, "estimated effectiveness {e:?}");
    assert!(
        e.iter().enumerate().all(|(k, v)| k == 2 || *v == 1.0),
        "{e:?}"
    );
    assert_eq!(
        r.ap.state(),
        SystemState::Critical,
        "CRITICAL while a fault is active"
    );
    println!("largest horizontal excursion after the fault: {worst:.3} m");
    assert!(worst < 0.3, "stayed on station within {worst} m");
    // The operator resets: every thruster back in the allocation, reported; the fault,
    // still there, is found again as a new one (the reset reads as a recovery now, and
    // the loss shows again through the observer).
    r.outs.clear();
    r.gcs(GcsInput::ParamSet {
        id: "FD_RESET".into(),
        value: 1.0,
    });
    r.run(0.01);
    assert!(
        r.texts().iter().any(|t| t.contains("reset")),
        "{:?}",
        r.texts()
    );
    assert_eq!(r.ap.thruster_effectiveness(), model::Vector6::repeat(1.0));
    assert!(!r.ap.fault_active());
    r.run(1.0);
    println!("after the reset: {:?}", r.texts());
    assert!(
        r.texts().iter().any(|t| t.starts_with("Thruster 3 fault")),
        "{:?}",
        r.texts()
    );
    assert!((r.ap.thruster_effectiveness()[2] - 0.25).abs() < 0.15);
}

/// The shipped dive with its fault replaced by `fault` (a `[[faults]]` table).
fn with_fault(fault: &str) -> Rig {
    let dir = common::config_dir();
    let text = std::fs::read_to_string(dir.join("scenarios/fault_dive.toml")).unwrap();
    let text = text[..text.find("[[faults]]").unwrap()].to_string() + fault;
    let path = std::env::temp_dir().join(format!(
        "fault-variant-{}-{}.toml",
        std::process::id(),
        fault.len()
    ));
    std::fs::write(
        &path,
        text.replace("\"../", &format!("\"{}/", dir.display())),
    )
    .unwrap();
    let cfg = autopilot::daemon::AutopilotConfig::load(&dir.join("autopilot.toml")).unwrap();
    let s = plant_sim::Scenario::load(&path).unwrap();
    Rig::with(&cfg, &s)
}

#[test]
fn a_stuck_thruster_is_reported() {
    // Stuck at 0 N: as good as dead while it is asked for thrust.
    let mut r =
        with_fault("[[faults]]\nkind = \"stuck\"\nthruster = 3\nvalue = 0.0\nstart = 15.0\n");
    dive(&mut r);
    r.run(20.0 - r.t());
    println!("stuck: {:?}", r.texts());
    assert!(
        r.texts().iter().any(|t| t.starts_with("Thruster 3 ")),
        "{:?}",
        r.texts()
    );
    assert!(r.ap.thruster_effectiveness()[2] < 0.3);
}

#[test]
fn an_intermittent_thruster_is_switched_off_at_its_first_drop_out() {
    // Off for 1 s of every 4 s: declared dead at the first drop-out and left out of the
    // allocation from then on (never commanded again, so its returns cannot be seen: an
    // unreliable thruster stays off until the operator's FD_RESET). The vehicle keeps
    // station on the other five.
    let mut r = with_fault(
        "[[faults]]\nkind = \"intermittent\"\nthruster = 3\nperiod = 4.0\nduty = 0.25\nstart = 15.0\n",
    );
    dive(&mut r);
    r.run(15.0 - r.t());
    let held = r.plant.state().eta;
    r.run(16.0);
    let texts = r.texts();
    assert!(
        texts.iter().any(|t| t.starts_with("Thruster 3 dead")),
        "{texts:?}"
    );
    assert_eq!(r.ap.thruster_effectiveness()[2], 0.0);
    assert_eq!(r.ap.last_thrust()[2], 0.0, "left out of the allocation");
    let eta = r.plant.state().eta;
    assert!((eta[0] - held[0]).hypot(eta[1] - held[1]) < 0.1, "{eta:?}");
}

#[test]
fn with_the_probe_a_vertical_thruster_is_told_from_its_twin() {
    // Thruster 6 (vertical left) dies at 15 s, carrying 3 N. Without the probe the
    // two vertical thrusters cannot be told apart ("5 or 6"), and a fault this small is
    // not even seen; with an 8 N probe (FD_PROBE) the daemon declares the pair, then
    // names 6 and switches it off.
    let mut r =
        with_fault("[[faults]]\nkind = \"loss\"\nthruster = 6\nfraction = 1.0\nstart = 15.0\n");
    r.gcs(GcsInput::ParamSet {
        id: "FD_PROBE".into(),
        value: 8.0,
    });
    dive(&mut r);
    r.run(15.0 - r.t());
    assert!(!r.ap.fault_active(), "no false alarm: {:?}", r.texts());
    let depth = r.plant.state().eta[2];
    r.outs.clear();
    let mut worst: f64 = 0.0;
    while r.t() < 25.0 {
        r.run(0.01);
        worst = worst.max((r.plant.state().eta[2] - depth).abs());
    }
    let texts = r.texts();
    println!("probe: {texts:?}, depth excursion {worst:.3} m");
    assert!(
        texts.iter().any(|t| t.starts_with("Thruster 6 dead")),
        "{texts:?}"
    );
    let e = r.ap.thruster_effectiveness();
    assert_eq!(e[5], 0.0, "{e:?}");
    // The group's declaration measured the pair's total; thruster 5 keeps what 6 lost.
    assert!(e[4] >= 0.7, "{e:?}");
    assert!(worst < 0.1, "depth held within {worst} m");
}
