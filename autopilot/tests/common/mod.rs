//! The daemon's core in the loop with the in-process plant, time simulated (shared by
//! the core-level test files).
#![allow(dead_code)] // each test file uses part of it

pub mod commands;
pub mod missions;

use std::path::PathBuf;
use std::time::Duration;

use autopilot::daemon::commands::{AckResult, Command, CommandRequest};
use autopilot::daemon::io::{GcsInput, Measurement, Out, Setpoint, SetpointUse};
use autopilot::daemon::modes::FlightMode;
use autopilot::daemon::{Autopilot, AutopilotConfig, DaemonConfig};
use mavlink::dialects::common::MavCmd;
use model::Vector6;
use plant_sim::{Plant, Scenario, Sensor};

pub fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config")
}

pub struct Rig {
    pub ap: Autopilot,
    pub plant: Plant,
    pub sensor: Sensor,
    pub k: u64,
    /// Wall clock = simulation time here, unless a test freezes the plant.
    pub wall: Duration,
    pub gcs_alive: bool,
    pub outs: Vec<Out>,
    /// The parameter writer's outcome, as the I/O layer reports it after each input:
    /// `None` writes succeed, `Some(reason)` they fail.
    pub write_fails: Option<String>,
    /// The missions written (the I/O layer's part, emulated by `drain`).
    pub written_missions: Vec<autopilot::daemon::mission_state::Stored>,
}

pub const GCS: (u8, u8) = (255, 190);

impl Rig {
    /// The shipped configuration against a shipped scenario.
    pub fn new(scenario: &str) -> Rig {
        let cfg = AutopilotConfig::load(&config_dir().join("autopilot.toml")).unwrap();
        let s = Scenario::load(&config_dir().join("scenarios").join(scenario)).unwrap();
        Rig::with(&cfg, &s)
    }

    /// A configuration against a scenario.
    pub fn with(cfg: &DaemonConfig, s: &Scenario) -> Rig {
        Rig {
            ap: Autopilot::new(cfg, Duration::ZERO),
            plant: Plant::new(s),
            sensor: Sensor::new(&s.noise, 1),
            k: 0,
            wall: Duration::ZERO,
            gcs_alive: true,
            outs: Vec::new(),
            write_fails: None,
            written_missions: Vec::new(),
        }
    }

    pub fn t(&self) -> f64 {
        self.k as f64 * 1e-3
    }

    pub fn gcs(&mut self, input: GcsInput) {
        self.ap.handle_gcs(1, GCS, input, self.wall);
        self.drain();
    }

    /// Lets `seconds` of wall time pass with the plant frozen and a GCS heartbeat at the
    /// end (the next `run` step refreshes the plant link): spaces out inputs whose
    /// STATUSTEXTs a test reads, past the daemon's rate limit of low-severity texts.
    pub fn later(&mut self, seconds: f64) {
        self.wall += Duration::from_secs_f64(seconds);
        self.ap
            .handle_gcs(1, GCS, GcsInput::Heartbeat { gcs: true }, self.wall);
        self.drain();
    }

    pub fn drain(&mut self) {
        while let Some(snapshot) = self.ap.poll_persist() {
            let result = self.write_fails.clone().map_or(Ok(()), Err);
            self.ap.handle_persisted(snapshot.generation, result);
        }
        while let Some(stored) = self.ap.poll_persist_mission() {
            let result = self.write_fails.clone().map_or(Ok(()), Err);
            self.written_missions.push(stored);
            self.ap.handle_mission_persisted(result);
        }
        while let Some((_, o)) = self.ap.poll_transmit() {
            self.outs.push(o);
        }
    }

    pub fn command(&mut self, command: Command, cmd: MavCmd, confirmation: u8) -> AckResult {
        self.outs.clear();
        self.gcs(GcsInput::Command(CommandRequest {
            cmd: cmd.into(),
            command,
            params: [0.0; 7],
            confirmation,
        }));
        self.outs
            .iter()
            .find_map(|o| match o {
                Out::CommandAck { cmd: c, result, .. } if *c == cmd.into() => Some(*result),
                _ => None,
            })
            .expect("every command is acknowledged")
    }

    pub fn arm(&mut self) -> AckResult {
        self.command(
            Command::ArmDisarm {
                arm: true,
                force: false,
            },
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            0,
        )
    }

    pub fn mode(&mut self, m: FlightMode) -> AckResult {
        self.command(
            Command::SetMode {
                custom_mode: Some(m.custom_mode()),
            },
            MavCmd::MAV_CMD_DO_SET_MODE,
            0,
        )
    }

    /// Runs `seconds` of simulation, one measurement per millisecond.
    pub fn run(&mut self, seconds: f64) {
        self.run_with(seconds, |_, _| {});
    }

    /// Runs `seconds` of simulation, each measurement passed through `glitch` (with the
    /// step number) before the autopilot gets it.
    pub fn run_with(&mut self, seconds: f64, mut glitch: impl FnMut(u64, &mut Measurement)) {
        let frame = self.plant.frame().clone();
        for _ in 0..(seconds * 1000.0).round() as u64 {
            if self.gcs_alive && self.k % 1000 == 0 {
                self.ap
                    .handle_gcs(1, GCS, GcsInput::Heartbeat { gcs: true }, self.wall);
            }
            let y = self.sensor.measure(&self.plant.state().eta);
            let mut m = Measurement {
                time_usec: self.k * 1000,
                pos: [y[0], y[1], y[2]].map(|v| v as f32 as f64),
                yaw: y[3],
            };
            glitch(self.k, &mut m);
            let act = self
                .ap
                .handle_measurement(&m, self.wall)
                .expect("lockstep answers");
            assert_eq!(act.time_usec, m.time_usec);
            self.ap.handle_timeout(self.wall);
            self.drain();
            let thrust = Vector6::from_fn(|i, _| {
                if act.armed {
                    frame.thrust_of_command(i, f64::from(act.commands[i] as f32))
                } else {
                    0.0
                }
            });
            self.plant.advance(1e-3, &thrust);
            self.k += 1;
            self.wall += Duration::from_millis(1);
        }
    }

    pub fn texts(&self) -> Vec<String> {
        self.outs
            .iter()
            .filter_map(|o| match o {
                Out::StatusText { text, .. } => Some(text.clone()),
                _ => None,
            })
            .collect()
    }

    pub fn setpoint(&mut self, pos: [f64; 3], yaw: f64, used: SetpointUse) {
        self.gcs(GcsInput::Setpoint(Setpoint {
            local_ned: true,
            used,
            pos,
            vel: [0.0; 3],
            acc: [0.0; 3],
            yaw,
            yaw_rate: 0.0,
        }));
    }
}
