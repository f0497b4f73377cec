//! plant-sim's session (plant, sensor suite, lockstep) driving the daemon's core
//! through the MAVLink messages both sides encode and decode, without sockets: each
//! tick's BATTERY_STATUS, sensor messages and ODOMETRY (when the scenario sends the
//! ideal pose) in plant-sim's order, the core's answer back as HIL_ACTUATOR_CONTROLS.
#![allow(dead_code)] // each test file uses part of it

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use autopilot::daemon::commands::{AckResult, Command, CommandRequest};
use autopilot::daemon::io::{Actuation, EstimatorReport, GcsInput, Out, Setpoint, SetpointUse};
use autopilot::daemon::modes::FlightMode;
use autopilot::daemon::wire::{inbound, outbound, sensors, station};
use autopilot::daemon::{Autopilot, AutopilotConfig};
use mavlink::dialects::common::{MavCmd, MavMessage, MavSysStatusSensor};
use model::Vector4;
use plant_sim::Scenario;
use plant_sim::bridge::{self, Inbound};
use plant_sim::session::{Mode, Session};

pub fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config")
}

/// A shipped scenario with absolute paths, the ideal pose on or off.
pub fn scenario(name: &str, ideal_pose: bool) -> Scenario {
    static N: AtomicU64 = AtomicU64::new(0);
    let dir = config_dir();
    let mut text = std::fs::read_to_string(dir.join("scenarios").join(name))
        .unwrap()
        .replace("\"../", &format!("\"{}/", dir.display()));
    if !ideal_pose {
        assert!(text.contains("ideal_pose = true"));
        text = text.replace("ideal_pose = true", "ideal_pose = false");
    }
    let n = N.fetch_add(1, Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("sensing-{}-{n}-{name}", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let s = Scenario::load(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    s
}

/// Alters a sensor message before the daemon reads it (its index among them all).
pub type Glitch = Box<dyn FnMut(u64, &mut MavMessage)>;

pub struct SensorRig {
    pub ap: Autopilot,
    pub sess: Session,
    pub wall: Duration,
    pub outs: Vec<Out>,
    /// Every STATUSTEXT so far.
    pub all_texts: Vec<String>,
    /// Every answer sent to the plant.
    pub answers: Vec<Actuation>,
    /// Ticks the core left unanswered (lockstep would stall).
    pub unanswered: u64,
    /// Deliver the sensor messages (false: only ODOMETRY and BATTERY_STATUS, as
    /// before the sensor suite).
    pub deliver_sensors: bool,
    glitch: Option<Glitch>,
    ideal: bool,
    period: Duration,
    messages: u64,
    next_heartbeat: Duration,
}

pub const GCS: (u8, u8) = (255, 190);

impl SensorRig {
    /// The shipped configuration against `s`; `glitch` alters sensor messages.
    pub fn new(s: &Scenario, glitch: Option<Glitch>) -> SensorRig {
        Self::with_source(s, "auto", glitch)
    }

    /// [`SensorRig::new`] armed once the navigator is ready, ALT_HOLD 2 m deep for
    /// 10 s, then POSHOLD: about 16 s in.
    pub fn holding(s: &Scenario, glitch: Option<Glitch>) -> SensorRig {
        let mut r = Self::new(s, glitch);
        r.run(4.0);
        assert_eq!(r.arm_within(20.0), AckResult::Accepted, "{:?}", r.all_texts);
        assert_eq!(r.mode(FlightMode::AltHold), AckResult::Accepted);
        r.depth_setpoint(2.0);
        r.run(10.0);
        assert_eq!(r.mode(FlightMode::PosHold), AckResult::Accepted);
        r
    }

    /// The shipped configuration with `[sensing] source` set.
    pub fn with_source(s: &Scenario, source: &str, glitch: Option<Glitch>) -> SensorRig {
        let path = config_dir().join("autopilot.toml");
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("source = \"auto\"", &format!("source = \"{source}\""));
        let cfg: AutopilotConfig = model::config::parse_toml(&text, &path).unwrap();
        let cfg = cfg.validate(&config_dir()).unwrap();
        assert_eq!(cfg.file.sensing.source as u8 > 0, source != "auto");
        let mut sess = Session::new(s, 1, Mode::Lockstep { speed: None }, None);
        sess.handle_connect(Duration::ZERO);
        sess.handle_heartbeat(Duration::ZERO);
        SensorRig {
            ap: Autopilot::new(&cfg, Duration::ZERO),
            ideal: sess.ideal_pose(),
            sess,
            wall: Duration::ZERO,
            outs: Vec::new(),
            all_texts: Vec::new(),
            answers: Vec::new(),
            unanswered: 0,
            deliver_sensors: true,
            glitch,
            period: Duration::from_secs_f64(s.sensor_period),
            messages: 0,
            next_heartbeat: Duration::ZERO,
        }
    }

    pub fn gcs(&mut self, input: GcsInput) {
        self.ap.handle_gcs(1, GCS, input, self.wall);
        self.drain();
    }

    pub fn drain(&mut self) {
        while let Some(s) = self.ap.poll_persist() {
            self.ap.handle_persisted(s.generation, Ok(()));
        }
        while let Some((_, o)) = self.ap.poll_transmit() {
            if let Out::StatusText { text, .. } = &o {
                self.all_texts.push(text.clone());
            }
            self.outs.push(o);
        }
    }

    /// One tick's messages into the core, in plant-sim's order; the core's answer.
    pub fn deliver_tick(&mut self) -> Option<Actuation> {
        let now = self.wall;
        let mut act = None;
        if let Some(b) = self.sess.poll_battery() {
            if let MavMessage::BATTERY_STATUS(d) = bridge::battery_status(&b) {
                self.ap.handle_battery(&station::battery(&d), now);
            }
        }
        while let Some(r) = self.sess.poll_sensor() {
            let mut msg = bridge::sensor_message(&r);
            // Without the ideal pose the tick is always delivered: it is the lockstep.
            let lockstep = matches!(msg, MavMessage::HIL_SENSOR(_)) && !self.ideal;
            if !self.deliver_sensors && !lockstep {
                continue;
            }
            if let Some(g) = &mut self.glitch {
                g(self.messages, &mut msg);
            }
            self.messages += 1;
            match msg {
                MavMessage::HIL_SENSOR(h) => {
                    let a = self.ap.handle_sensor_tick(&sensors::tick(&h), now);
                    act = act.or(a);
                }
                MavMessage::VISION_SPEED_ESTIMATE(v) => self.ap.handle_dvl(&sensors::dvl(&v), now),
                MavMessage::GPS_INPUT(g) => self.ap.handle_fix(&sensors::fix(&g), now),
                m => panic!("{m:?}"),
            }
        }
        if let Some(m) = self.sess.poll_transmit(now) {
            if self.ideal {
                let MavMessage::ODOMETRY(o) = bridge::odometry(&m) else {
                    unreachable!()
                };
                let a = match inbound::measurement(&o) {
                    Ok(m) => self.ap.handle_measurement(&m, now),
                    Err(e) => self.ap.handle_bad_measurement(e, o.time_usec),
                };
                act = act.or(a);
            }
        }
        self.ap.handle_timeout(now);
        self.drain();
        act
    }

    /// One tick: delivered, answered (a timer answers a tick the core holds while it
    /// decides its source), and the plant advanced.
    pub fn step(&mut self) {
        if self.wall >= self.next_heartbeat {
            self.next_heartbeat = self.wall + Duration::from_secs(1);
            self.gcs(GcsInput::Heartbeat { gcs: true });
        }
        let mut act = self.deliver_tick();
        if act.is_none() {
            if let Some(d) = self.ap.poll_timeout() {
                self.wall = self.wall.max(d);
                self.ap.handle_timeout(self.wall);
                self.drain();
                act = self.ap.poll_plant();
            }
        }
        let Some(a) = act else {
            self.unanswered += 1;
            panic!("tick {} unanswered", self.sess.steps());
        };
        assert!(a.lockstep);
        self.answers.push(a);
        let Inbound::Controls { controls, .. } = bridge::inbound(&outbound::actuator_controls(&a))
        else {
            unreachable!()
        };
        self.sess.handle_controls(&controls, self.wall);
        while self.sess.poll_truth().is_some() {}
        self.wall += self.period;
    }

    pub fn run(&mut self, seconds: f64) {
        for _ in 0..(seconds / self.period.as_secs_f64()).round() as u64 {
            self.step();
        }
    }

    /// Runs `seconds`, collecting `f` of the true pose and the reference's position
    /// at every tick.
    pub fn run_collect<T>(
        &mut self,
        seconds: f64,
        mut f: impl FnMut(&Vector4, &Vector4) -> T,
    ) -> Vec<T> {
        let mut out = Vec::new();
        for _ in 0..(seconds / self.period.as_secs_f64()).round() as u64 {
            self.step();
            let reference = self.ap.debug_reference().pos;
            out.push(f(&self.sess.plant().state().eta, &reference));
        }
        out
    }

    /// The true pose.
    pub fn truth(&self) -> Vector4 {
        self.sess.plant().state().eta
    }

    pub fn command(&mut self, command: Command, cmd: MavCmd) -> AckResult {
        self.outs.clear();
        self.gcs(GcsInput::Command(CommandRequest {
            cmd: cmd.into(),
            command,
            params: [0.0; 7],
            confirmation: 0,
        }));
        self.outs
            .iter()
            .find_map(|o| match o {
                Out::CommandAck { cmd: c, result, .. } if *c == cmd.into() => Some(*result),
                _ => None,
            })
            .expect("every command is acknowledged")
    }

    /// Arms, retrying every 0.5 s for up to `seconds` (the estimate must converge).
    pub fn arm_within(&mut self, seconds: f64) -> AckResult {
        let mut left = seconds;
        loop {
            let r = self.arm();
            if r == AckResult::Accepted || left <= 0.0 {
                return r;
            }
            self.run(0.5);
            left -= 0.5;
        }
    }

    pub fn arm(&mut self) -> AckResult {
        let arm = Command::ArmDisarm {
            arm: true,
            force: false,
        };
        self.command(arm, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM)
    }

    pub fn mode(&mut self, m: FlightMode) -> AckResult {
        let set = Command::SetMode {
            custom_mode: Some(m.custom_mode()),
        };
        self.command(set, MavCmd::MAV_CMD_DO_SET_MODE)
    }

    /// ALT_HOLD's depth (m), heading 0.
    pub fn depth_setpoint(&mut self, z: f64) {
        self.gcs(GcsInput::Setpoint(Setpoint {
            local_ned: true,
            used: SetpointUse {
                pos: [false, false, true],
                yaw: true,
                ..Default::default()
            },
            pos: [0.0, 0.0, z],
            vel: [0.0; 3],
            acc: [0.0; 3],
            yaw: 0.0,
            yaw_rate: 0.0,
        }));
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

    /// The latest SYS_STATUS as sent: (present, healthy).
    pub fn last_sys_status(&self) -> (MavSysStatusSensor, MavSysStatusSensor) {
        let o = (self.outs.iter().rev())
            .find(|o| matches!(o, Out::SysStatus { .. }))
            .expect("a SYS_STATUS");
        match &outbound::encode(o)[0] {
            MavMessage::SYS_STATUS(s) => (
                s.onboard_control_sensors_present,
                s.onboard_control_sensors_health,
            ),
            m => panic!("{m:?}"),
        }
    }

    /// The latest ESTIMATOR_STATUS's report.
    pub fn last_estimator_status(&self) -> Option<EstimatorReport> {
        self.outs.iter().rev().find_map(|o| match o {
            Out::EstimatorStatus(r) => Some(*r),
            _ => None,
        })
    }
}

impl SensorRig {
    /// Simulation time (s).
    pub fn truth_time(&self) -> f64 {
        self.sess.time()
    }
}
