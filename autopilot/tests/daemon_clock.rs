//! One control loop, two clocks: not in lockstep, the real-time thread's deadlines
//! (`Clock::Between` for the measurements in between, `Clock::Deadline` for the
//! newest) step the loop exactly as the measurement clock does when the deadlines fall
//! on the measurements it would have stepped on (plant-sim's 1 kHz, control at 200 Hz).

use std::time::Duration;

use autopilot::daemon::AutopilotConfig;
use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::{GcsInput, Measurement, SetpointUse};
use autopilot::daemon::modes::FlightMode;
use autopilot::daemon::step::Clock;
use model::Vector6;
use plant_sim::Scenario;

mod common;

use common::{GCS, Rig, config_dir};

fn rig() -> Rig {
    let mut cfg = AutopilotConfig::load(&config_dir().join("autopilot.toml")).unwrap();
    cfg.file.links.lockstep = false;
    let s = Scenario::load(&config_dir().join("scenarios/dive.toml")).unwrap();
    Rig::with(&cfg, &s)
}

/// `seconds` of 1 kHz measurements of `a`'s plant to both: `a` on the measurement
/// clock, `b` on deadlines where `a` stepped. Returns the steps.
fn run(a: &mut Rig, b: &mut Rig, seconds: f64, held: &mut Vector6) -> u64 {
    let frame = a.plant.frame().clone();
    let mut steps = 0;
    for _ in 0..(seconds * 1000.0).round() as u64 {
        if a.k % 1000 == 0 {
            for r in [&mut *a, &mut *b] {
                r.ap.handle_gcs(1, GCS, GcsInput::Heartbeat { gcs: true }, r.wall);
            }
        }
        let y = a.sensor.measure(&a.plant.state().eta);
        let m = Measurement {
            time_usec: a.k * 1000,
            pos: [y[0], y[1], y[2]].map(|v| v as f32 as f64),
            yaw: y[3],
        };
        let wall = a.wall;
        let act = a.ap.handle_measurement(&m, wall);
        let clock = if act.is_some() {
            Clock::Deadline
        } else {
            Clock::Between
        };
        assert_eq!(
            b.ap.handle_measurement_on(&m, wall, clock),
            act,
            "at {} ms",
            a.k
        );
        for r in [&mut *a, &mut *b] {
            r.ap.handle_timeout(wall);
            r.drain();
            r.k += 1;
            r.wall += Duration::from_millis(1);
        }
        if let Some(act) = act {
            steps += 1;
            *held = Vector6::from_fn(|i, _| {
                if act.armed {
                    frame.thrust_of_command(i, f64::from(act.commands[i] as f32))
                } else {
                    0.0
                }
            });
        }
        a.plant.advance(1e-3, held);
    }
    steps
}

#[test]
fn deadlines_step_the_same_loop_as_the_measurement_clock() {
    let (mut a, mut b) = (rig(), rig());
    let mut held = Vector6::zeros();
    assert_eq!(run(&mut a, &mut b, 1.5, &mut held), 300);
    for r in [&mut a, &mut b] {
        assert_eq!(r.arm(), AckResult::Accepted);
        assert_eq!(r.mode(FlightMode::AltHold), AckResult::Accepted);
        let z = SetpointUse {
            pos: [false, false, true],
            ..Default::default()
        };
        r.setpoint([0.0, 0.0, 1.0], 0.0, z);
    }
    assert_eq!(run(&mut a, &mut b, 5.0, &mut held), 1000);
    assert!(held.iter().any(|f| *f != 0.0), "armed, the thrusters push");
    assert!(
        a.plant.state().eta[2] > 0.3,
        "diving: {}",
        a.plant.state().eta
    );
}
