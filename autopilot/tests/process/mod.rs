//! The daemon as a process and MAVLink peers over loopback TCP, for the tests that
//! drive the real binary.
#![allow(dead_code)] // each test file uses part of it

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use mavlink::MavlinkReader;
use mavlink::dialects::common::{self as mav, MavCmd, MavMessage, MavResult};

/// A file of the repository's `config/`.
pub fn config(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(rel)
}

/// The `autopilot` binary on the default configuration, with a fresh state directory,
/// one TCP ground-station port (`gcs_port`), killed when dropped.
pub struct Daemon {
    child: Child,
    state: PathBuf,
    /// The ground-station port it bound.
    pub gcs_port: u16,
}

impl Daemon {
    /// Starts the daemon with `plant` as its plant link (e.g. `tcpout:127.0.0.1:4560`).
    pub fn start(plant: &str) -> Daemon {
        let tag = plant.rsplit(':').next().unwrap_or("0");
        let state =
            std::env::temp_dir().join(format!("autopilot-test-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&state);
        let mut child = Command::new(env!("CARGO_BIN_EXE_autopilot"))
            .arg("--config")
            .arg(config("autopilot.toml"))
            .args(["--plant", plant])
            .args(["--gcs", "tcpin:127.0.0.1:0"])
            .arg("--state-dir")
            .arg(&state)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let gcs_port = line.trim().rsplit(':').next().unwrap().parse().unwrap();
        Daemon {
            child,
            state,
            gcs_port,
        }
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.state);
    }
}

/// A MAVLink 2 peer on a TCP stream, sending as (system, component).
pub struct Peer {
    reader: MavlinkReader<TcpStream>,
    writer: TcpStream,
    seq: u8,
    source: (u8, u8),
}

impl Peer {
    /// A ground station (255, 190) connected to `port`.
    pub fn gcs(port: u16) -> Peer {
        Peer::on(TcpStream::connect(("127.0.0.1", port)).unwrap(), (255, 190))
    }

    /// A peer on an open stream.
    pub fn on(s: TcpStream, source: (u8, u8)) -> Peer {
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s.set_nodelay(true).unwrap();
        Peer {
            reader: MavlinkReader::new(s.try_clone().unwrap()),
            writer: s,
            seq: 0,
            source,
        }
    }

    /// Sends one frame.
    pub fn send(&mut self, msg: &MavMessage) {
        let f = link::frame(self.source.0, self.source.1, self.seq, msg);
        self.seq = self.seq.wrapping_add(1);
        self.writer.write_all(&f).unwrap();
    }

    /// The first message within `secs` for which `f` gives something.
    pub fn wait<T>(&mut self, secs: f64, mut f: impl FnMut(&MavMessage) -> Option<T>) -> Option<T> {
        let end = Instant::now() + Duration::from_secs_f64(secs);
        while Instant::now() < end {
            if let Ok((_, m)) = self.reader.read_any_message::<MavMessage>() {
                if let Some(t) = f(&m) {
                    return Some(t);
                }
            }
        }
        None
    }

    /// A COMMAND_LONG to (target_system, 1) and its COMMAND_ACK's result.
    pub fn command(&mut self, cmd: MavCmd, p: [f32; 7], target_system: u8) -> Option<MavResult> {
        self.send(&MavMessage::COMMAND_LONG(mav::COMMAND_LONG_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            command: cmd,
            target_system,
            target_component: 1,
            confirmation: 0,
        }));
        self.wait(2.0, |m| match m {
            MavMessage::COMMAND_ACK(a) if a.command == cmd => Some(a.result),
            _ => None,
        })
    }

    /// Raw bytes on the link (garbage, broken frames).
    pub fn send_raw(&mut self, bytes: &[u8]) {
        self.writer.write_all(bytes).unwrap();
    }

    /// A ground station's HEARTBEAT.
    pub fn heartbeat(&mut self) {
        self.send(&MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA {
            mavtype: mav::MavType::MAV_TYPE_GCS,
            autopilot: mav::MavAutopilot::MAV_AUTOPILOT_INVALID,
            mavlink_version: 3,
            ..Default::default()
        }));
    }
}
