//! The daemon flies the one control loop. This test is the daemon's plant (lockstep over
//! TCP, PX4's simulator convention) and its ground station (TCP): a plant-sim `Plant`
//! with its seeded noisy sensor dives the fault scenario, and each measurement goes
//! both to the daemon process over MAVLink and to an in-process `control::ControlLoop`
//! given the same decoded measurement, the same reference (a `guidance::Shaper` held
//! from the estimate at arming, as POSHOLD does) and the same time step (the same
//! `control::gate::Gate`). The thrust sequences must be the same, to the bit of the f32
//! commands on the wire, through the fault, the detector's declaration, reallocation
//! and the null-space probe.
#![allow(deprecated)] // SET_MODE-era commands are still what ground stations send

use std::net::TcpListener;

use autopilot::daemon::io::Measurement;
use autopilot::daemon::targets::shaper_limits;
use autopilot::daemon::wire::inbound::measurement;
use autopilot::daemon::{AutopilotConfig, DaemonConfig};
use control::control_loop::{Detection, Manual};
use control::gate::{Gate, Verdict};
use control::{ControlLoop, Estimate};
use guidance::shaper::{Limits, Shaper};
use mavlink::dialects::common::{self as mav, MavCmd, MavMessage, MavModeFlag, MavResult};
use model::{Vector4, Vector6, wrap_angle};
use plant_sim::{Plant, Scenario, Sensor};

mod process;
use process::{Daemon, Peer, config};

/// Seconds of vehicle time flown.
const DURATION: f64 = 25.0;
/// Arming after this many seconds disarmed (the estimate converges in 1 s).
const ARM_AT: f64 = 3.0;
/// POSHOLD's custom mode (ArduSub's numbering).
const POSHOLD: f32 = 16.0;

/// COMMAND_LONG parameters with the first two given.
fn arg2(a: f32, b: f32) -> [f32; 7] {
    [a, b, 0.0, 0.0, 0.0, 0.0, 0.0]
}

/// The in-process loop, stepped as the daemon steps its own on clean measurements.
struct Replica {
    gate: Gate,
    control: ControlLoop,
    limits: Limits,
    shaper: Option<Shaper>,
    last: Option<(f64, Estimate)>,
    armed: bool,
}

impl Replica {
    fn new(cfg: &DaemonConfig) -> Replica {
        let spec = cfg.controllers[cfg.active].validate().unwrap();
        let detection = Detection {
            enabled: cfg.file.fdi.enabled,
            reallocate: cfg.file.fdi.reallocate,
        };
        Replica {
            gate: Gate::new(cfg.file.navigation.gate()),
            control: ControlLoop::new(&spec, cfg.vehicle, &cfg.frame, Some((cfg.fdi, detection))),
            limits: shaper_limits(&cfg.file.reference),
            shaper: None,
            last: None,
            armed: false,
        }
    }

    /// The thrusts (N) for `m`; `armed`: the daemon's answer to it was armed.
    fn step(&mut self, m: &Measurement, armed: bool) -> Vector6 {
        let est_yaw = self.control.estimate().pos[3];
        let yaw = match self.last {
            Some(_) => est_yaw + wrap_angle(m.yaw - est_yaw),
            None => m.yaw,
        };
        let y = Vector4::new(m.pos[0], m.pos[1], m.pos[2], yaw);
        let control = &self.control;
        let (t, dt) = match self.gate.check(m.time_usec, &y, |dt| control.predicted(dt)) {
            Verdict::Accept {
                t, dt, shift: None, ..
            } => (t, dt),
            v => panic!("a clean measurement was refused: {v:?}"),
        };
        let dt = if self.control.estimate().bandwidth == Vector4::zeros() || dt <= 0.0 {
            1e-3
        } else {
            dt
        };
        if armed && !self.armed {
            // Armed between the previous measurement and this one, at its time: the law
            // and the detector's window restart, and POSHOLD holds from the estimate.
            let (t0, est) = self.last.expect("armed after a first measurement");
            self.control.restart_law(t0);
            let limits = self.limits;
            self.shaper
                .get_or_insert_with(|| Shaper::new(limits, t0, est.pos))
                .start_from(t0, &est.pos, &est.vel);
        }
        self.armed = armed;
        if !armed {
            let est = self.control.observe(t, &y, dt).unwrap_or_default();
            self.last = Some((t, est));
            if self.shaper.is_none() && self.control.estimate().bandwidth != Vector4::zeros() {
                self.shaper = Some(Shaper::new(self.limits, t, est.pos));
            }
            if let Some(s) = &mut self.shaper {
                s.start_from(t, &est.pos, &Vector4::zeros());
            }
            return Vector6::zeros();
        }
        let r = self.shaper.as_mut().expect("shaper").step(t);
        let a = self
            .control
            .step(t, &y, &r, dt, &Manual::default())
            .expect("control step");
        self.last = Some((t, a.output.estimate));
        a.thrust
    }
}

#[test]
fn the_daemon_over_mavlink_gives_the_in_process_loops_thrusts() {
    let cfg = AutopilotConfig::load(&config("autopilot.toml")).unwrap();
    let scenario = Scenario::load(&config("scenarios/fault_dive.toml")).unwrap();
    assert_eq!(
        scenario.frame, cfg.frame,
        "the daemon flies the scenario's frame"
    );
    assert!(cfg.file.links.lockstep);

    let plant_port = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = plant_port.local_addr().unwrap().port();
    let daemon = Daemon::start(&format!("tcpout:127.0.0.1:{port}"));
    let mut plant_link = Peer::on(plant_port.accept().unwrap().0, (1, 197));
    let mut gcs = Peer::gcs(daemon.gcs_port);
    gcs.heartbeat();
    // The null-space probe on, so that its path is compared too.
    let mut id = [0u8; 16];
    id[..8].copy_from_slice(b"FD_PROBE");
    gcs.send(&MavMessage::PARAM_SET(mav::PARAM_SET_DATA {
        param_value: 8.0,
        target_system: 1,
        target_component: 1,
        param_id: id.into(),
        param_type: mav::MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    let probe = gcs.wait(2.0, |m| match m {
        MavMessage::PARAM_VALUE(p) if p.param_id.to_str().is_ok_and(|s| s == "FD_PROBE") => {
            Some(p.param_value)
        }
        _ => None,
    });
    assert_eq!(probe, Some(8.0));
    let mut replica = Replica::new(&cfg);
    replica.control.set_detection(
        replica.control.detection(),
        replica.control.detector().unwrap().config().threshold,
        8.0,
    );
    let mut plant = Plant::new(&scenario);
    let mut sensor = Sensor::new(&scenario.noise, 7);
    let h = scenario.sensor_period;
    let n = (DURATION / h).round() as usize;
    let (mut armed_steps, mut declarations) = (0, 0);
    for k in 0..n {
        if k == (ARM_AT / h) as usize {
            let r = gcs.command(MavCmd::MAV_CMD_DO_SET_MODE, arg2(1.0, POSHOLD), 1);
            assert_eq!(r, Some(MavResult::MAV_RESULT_ACCEPTED), "POSHOLD");
            let r = gcs.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arg2(1.0, 0.0), 1);
            assert_eq!(r, Some(MavResult::MAV_RESULT_ACCEPTED), "arming");
        }
        if k % 1000 == 0 {
            gcs.heartbeat();
        }
        let time_usec = (k as f64 * h * 1e6).round() as u64;
        let sent = plant_sim::session::Measurement {
            time_usec,
            eta: sensor.measure(&plant.state().eta),
            sigma: sensor.sigma(),
        };
        let odometry = plant_sim::bridge::odometry(&sent);
        plant_link.send(&odometry);
        let (commands, armed) = plant_link
            .wait(5.0, |m| match m {
                MavMessage::HIL_ACTUATOR_CONTROLS(a) if a.time_usec == time_usec => Some((
                    a.controls,
                    a.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                )),
                _ => None,
            })
            .expect("the daemon answers every measurement");
        let MavMessage::ODOMETRY(o) = &odometry else {
            unreachable!()
        };
        let thrust = replica.step(&measurement(o).unwrap(), armed);
        for j in 0..6 {
            let mine = cfg.frame.command_of_thrust(j, thrust[j]) as f32;
            assert_eq!(
                commands[j].to_bits(),
                mine.to_bits(),
                "thruster {} at step {k} (t = {:.3} s): daemon {} in-process {mine}",
                j + 1,
                k as f64 * h,
                commands[j]
            );
        }
        armed_steps += usize::from(armed);
        while replica.control.poll_event().is_some() {
            declarations += 1;
        }
        let f = Vector6::from_fn(|j, _| cfg.frame.thrust_of_command(j, f64::from(commands[j])));
        plant.advance(h, &f);
    }
    assert!(
        armed_steps as f64 * h > DURATION - ARM_AT - 0.5,
        "armed {armed_steps} steps"
    );
    assert!(declarations > 0, "the scenario's fault was declared");
    assert!(replica.control.fault_active(), "and flown around");
}
