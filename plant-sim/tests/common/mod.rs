//! A minimal lockstep client for plant-sim, over real loopback sockets.
#![allow(dead_code)]

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::time::Duration;

use mavlink::MavlinkReader;
use mavlink::dialects::common::{
    HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA, HilActuatorControlsFlags, MavAutopilot, MavMessage,
    MavModeFlag, MavState, MavType, ODOMETRY_DATA,
};

pub fn config(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(rel)
}

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("plant-sim-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Writes a scenario file using the repository's vehicle and frames.
pub fn scenario(name: &str, body: &str) -> PathBuf {
    let path = tmp(&format!("{name}.toml"));
    let text = format!(
        "name = \"{name}\"\nvehicle = \"{}\"\nframe = \"{}\"\n{body}",
        config("vehicle.toml").display(),
        config("frames/vectored6.toml").display()
    );
    std::fs::write(&path, text).unwrap();
    path
}

pub struct Sim {
    pub child: Child,
    pub port: u16,
    /// The command link's port, when `--command` was given.
    pub command: Option<u16>,
    /// The rest of plant-sim's stdout (kept open: plant-sim prints injections there).
    pub out: BufReader<ChildStdout>,
}

impl Sim {
    pub fn spawn(scenario: &Path, extra: &[&str]) -> Sim {
        let mut child = Command::new(env!("CARGO_BIN_EXE_plant-sim"))
            .arg("--scenario")
            .arg(scenario)
            .args(["--listen", "tcpin:127.0.0.1:0"])
            .args(extra)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn plant-sim");
        let mut out = BufReader::new(child.stdout.take().unwrap());
        let mut line = String::new();
        out.read_line(&mut line).unwrap();
        // `--command` opens its link first and says so.
        let command = line
            .trim()
            .strip_prefix("command link on udpin:127.0.0.1:")
            .map(|p| p.parse().unwrap());
        if command.is_some() {
            line.clear();
            out.read_line(&mut line).unwrap();
        }
        let port = line
            .trim()
            .strip_prefix("listening on 127.0.0.1:")
            .unwrap_or_else(|| panic!("unexpected line {line:?}"))
            .parse()
            .unwrap();
        Sim {
            child,
            port,
            command,
            out,
        }
    }

    /// The next stdout line (without its newline).
    pub fn line(&mut self) -> String {
        let mut line = String::new();
        self.out.read_line(&mut line).unwrap();
        line.trim_end().to_string()
    }

    pub fn connect(&self) -> Client {
        Client::connect(self.port)
    }

    /// Waits for the process to end by itself.
    pub fn wait(mut self) -> (std::process::ExitStatus, String) {
        let status = self.child.wait().unwrap();
        let mut err = String::new();
        std::io::Read::read_to_string(self.child.stderr.as_mut().unwrap(), &mut err).unwrap();
        (status, err)
    }

    pub fn interrupt(&self) {
        Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status()
            .unwrap();
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub struct Client {
    reader: MavlinkReader<TcpStream>,
    writer: TcpStream,
    seq: u8,
}

impl Client {
    pub fn connect(port: u16) -> Client {
        let s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        s.set_nodelay(true).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        Client {
            reader: MavlinkReader::new(s.try_clone().unwrap()),
            writer: s,
            seq: 0,
        }
    }

    pub fn send(&mut self, msg: &MavMessage) {
        let f = link::frame(1, 1, self.seq, msg);
        self.seq = self.seq.wrapping_add(1);
        self.writer.write_all(&f).unwrap();
    }

    pub fn send_bytes(&mut self, bytes: &[u8]) {
        self.writer.write_all(bytes).unwrap();
    }

    pub fn heartbeat(&mut self) {
        self.send(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_SUBMARINE,
            autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        }));
    }

    /// Next message; None on end of stream.
    pub fn message(&mut self) -> Option<MavMessage> {
        self.reader
            .read_any_message::<MavMessage>()
            .ok()
            .map(|(_, m)| m)
    }

    /// Next message with the bytes of its frame; None on end of stream.
    pub fn frame(&mut self) -> Option<(Vec<u8>, MavMessage)> {
        use mavlink::{MAVLinkMessageRaw, MavlinkVersion, Message};
        let raw = self.reader.read_any_raw_message::<MavMessage>().ok()?;
        let (version, bytes, payload) = match &raw {
            MAVLinkMessageRaw::V1(r) => (MavlinkVersion::V1, r.raw_bytes(), r.payload()),
            MAVLinkMessageRaw::V2(r) => (MavlinkVersion::V2, r.raw_bytes(), r.payload()),
        };
        let msg = MavMessage::parse(version, raw.message_id(), payload).ok()?;
        Some((bytes.to_vec(), msg))
    }

    /// Next ODOMETRY, skipping anything else; None on end of stream.
    pub fn odometry(&mut self) -> Option<ODOMETRY_DATA> {
        loop {
            match self.reader.read_any_message::<MavMessage>() {
                Ok((_, MavMessage::ODOMETRY(o))) => return Some(o),
                Ok(_) => continue,
                Err(_) => return None,
            }
        }
    }

    pub fn controls(&mut self, time_usec: u64, c: [f32; 6], armed: bool) {
        let mut controls = [0.0f32; 16];
        controls[..6].copy_from_slice(&c);
        self.send(&MavMessage::HIL_ACTUATOR_CONTROLS(
            HIL_ACTUATOR_CONTROLS_DATA {
                time_usec,
                controls,
                mode: if armed {
                    MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
                } else {
                    MavModeFlag::empty()
                },
                flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
            },
        ));
    }
}

/// The open-loop command sequence used by the tests (normalized, per thruster).
pub fn command(t: f64) -> [f32; 6] {
    std::array::from_fn(|k| (0.6 * (0.7 * t + k as f64).sin()) as f32)
}

pub fn yaw(q: &[f32; 4]) -> f64 {
    plant_sim::bridge::yaw_of(q)
}

pub fn summary(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}
