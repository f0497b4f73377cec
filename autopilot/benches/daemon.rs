//! The daemon over MAVLink, measured (issue 4):
//!
//! 1. lockstep: a 100 s dive (plant-sim, unpaced lockstep, 1 kHz) against the autopilot
//!    process; target: at least 20x faster than real time;
//! 2. real time, plant-sim free-running at 1 kHz, control at 200 Hz and at 1 kHz, with a
//!    ground station flooding the GCS link with 10,000 messages/s: control-period jitter
//!    p99 and measurement-to-actuator latency p99 as the daemon measures them itself
//!    (`--stats`); targets: jitter p99 <= 200 us, latency p99 <= 1 ms.
//!
//! `cargo bench -p autopilot --bench daemon` (plain harness: prints a table).

use std::io::{BufRead, BufReader, Write};
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use mavlink::dialects::common::{self as mav, MavMessage};

fn config(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("daemon-bench-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn frame(seq: u8, msg: &MavMessage) -> Vec<u8> {
    link::frame(255, 190, seq, msg)
}

fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA {
        mavtype: mav::MavType::MAV_TYPE_GCS,
        autopilot: mav::MavAutopilot::MAV_AUTOPILOT_INVALID,
        ..Default::default()
    })
}

/// plant-sim's server in a thread of this process (real loopback TCP).
fn plant(
    scenario: &Path,
    mode: plant_sim::session::Mode,
    summary: &Path,
) -> (u16, std::thread::JoinHandle<()>, Arc<AtomicBool>) {
    let s = plant_sim::Scenario::load(scenario).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = std::sync::mpsc::channel();
    let (stop2, summary) = (stop.clone(), summary.to_path_buf());
    let t = std::thread::spawn(move || {
        let opts = plant_sim::server::Options {
            link: "tcpin:127.0.0.1:0".parse().unwrap(),
            mode,
            seed: 1,
            truth: None,
            summary: Some(summary),
            system_id: 1,
            component_id: 197,
            spin: Duration::from_micros(200),
            command: None,
        };
        plant_sim::server::run(&s, &opts, &stop2, &mut |a| tx.send(a.port()).unwrap()).unwrap();
    });
    (rx.recv().unwrap(), t, stop)
}

fn daemon(cfg: &Path, plant_port: u16, stats: &Path) -> (Child, u16) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_autopilot"))
        .arg("--config")
        .arg(cfg)
        .args([
            "--plant",
            &format!("tcpout:127.0.0.1:{plant_port}"),
            "--gcs",
            "udpin:127.0.0.1:0",
        ])
        .arg("--state-dir")
        .arg(tmp("state"))
        .arg("--stats")
        .arg(stats)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let port = line.trim().rsplit(':').next().unwrap().parse().unwrap();
    (child, port)
}

fn stop(child: &mut Child) {
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let _ = child.wait();
}

fn config_file(name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(config("autopilot.toml")).unwrap();
    for key in [
        "vehicle.toml",
        "frames/vectored6.toml",
        "controllers.toml",
        "fdi.toml",
    ] {
        text = text.replace(
            &format!("\"{key}\""),
            &format!("\"{}\"", config(key).display()),
        );
    }
    for (a, b) in edits {
        assert!(text.contains(a), "{a}");
        text = text.replace(a, b);
    }
    let p = tmp(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn lockstep_dive() {
    let scenario = tmp("dive100.toml");
    let text = std::fs::read_to_string(config("scenarios/dive.toml"))
        .unwrap()
        .replace("\"../", &format!("\"{}/", config("").display()))
        .replace("step = 0.001", "duration = 100.0\nstep = 0.001");
    std::fs::write(&scenario, text).unwrap();
    let summary = tmp("dive-summary.json");
    let stats = tmp("dive-stats.json");
    let (port, thread, _stop) = plant(
        &scenario,
        plant_sim::session::Mode::Lockstep { speed: None },
        &summary,
    );
    let cfg = config_file("lockstep.toml", &[]);
    let (mut child, gcs_port) = daemon(&cfg, port, &stats);
    // A ground station arms and dives to 2 m in ALT_HOLD as soon as it can.
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = ("127.0.0.1", gcs_port);
    let cmd = |c: mav::MavCmd, p1: f32, p2: f32| {
        MavMessage::COMMAND_LONG(mav::COMMAND_LONG_DATA {
            param1: p1,
            param2: p2,
            command: c,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        })
    };
    let start = Instant::now();
    let mut seq = 0u8;
    while !thread.is_finished() {
        for m in [
            gcs_heartbeat(),
            cmd(mav::MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0),
            cmd(mav::MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 2.0),
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(mav::SET_POSITION_TARGET_LOCAL_NED_DATA {
                z: 2.0,
                type_mask: mav::PositionTargetTypemask::from_bits_truncate(0b0000_1011_1111_1011),
                target_system: 1,
                target_component: 1,
                coordinate_frame: mav::MavFrame::MAV_FRAME_LOCAL_NED,
                ..Default::default()
            }),
        ] {
            let _ = sock.send_to(&frame(seq, &m), to);
            seq = seq.wrapping_add(1);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let wall = start.elapsed().as_secs_f64();
    thread.join().unwrap();
    stop(&mut child);
    let s = json(&summary);
    let running = s["running_wall_time_s"].as_f64().unwrap();
    let st = json(&stats);
    println!(
        "lockstep 100 s dive: {:.2} s of wall time while running ({:.1}x real time; {:.2} s including start-up), {:.0} steps/s, daemon latency p50 {} us p99 {} us",
        running,
        100.0 / running,
        wall,
        s["steps_per_second"].as_f64().unwrap(),
        st["latency"]["p50_us"],
        st["latency"]["p99_us"],
    );
}

fn realtime(rate_hz: f64, flood: bool) {
    let scenario = tmp("dive-rt.toml");
    let text = std::fs::read_to_string(config("scenarios/dive.toml"))
        .unwrap()
        .replace("\"../", &format!("\"{}/", config("").display()));
    std::fs::write(&scenario, text).unwrap();
    let summary = tmp("rt-summary.json");
    let stats = tmp("rt-stats.json");
    let (port, thread, stop_plant) = plant(&scenario, plant_sim::session::Mode::Realtime, &summary);
    let cfg = config_file(
        &format!("rt{rate_hz}.toml"),
        &[
            ("lockstep = true", "lockstep = false"),
            ("rate_hz = 200.0", &format!("rate_hz = {rate_hz:.1}")),
        ],
    );
    let (mut child, gcs_port) = daemon(&cfg, port, &stats);
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = ("127.0.0.1", gcs_port);
    let sticks = |x: i16| {
        MavMessage::MANUAL_CONTROL(mav::MANUAL_CONTROL_DATA {
            x,
            z: 500,
            target: 1,
            ..Default::default()
        })
    };
    let read = MavMessage::PARAM_REQUEST_READ(mav::PARAM_REQUEST_READ_DATA {
        param_index: 3,
        target_system: 1,
        target_component: 1,
        param_id: "".into(),
    });
    let run_for = Duration::from_secs(10);
    let start = Instant::now();
    let mut sent = 0u64;
    let mut seq = 0u8;
    while start.elapsed() < run_for {
        // 10,000 messages per second: joystick spam, heartbeats and parameter reads.
        let due = if flood {
            (start.elapsed().as_secs_f64() * 10_000.0) as u64
        } else {
            0
        };
        while sent < due {
            let m = match sent % 10 {
                0 => gcs_heartbeat(),
                9 => read.clone(),
                _ => sticks((sent % 1000) as i16),
            };
            let _ = sock.send_to(&frame(seq, &m), to);
            seq = seq.wrapping_add(1);
            sent += 1;
        }
        if !flood && start.elapsed().as_millis() % 500 == 0 {
            let _ = sock.send_to(&frame(seq, &gcs_heartbeat()), to);
        }
        std::thread::sleep(Duration::from_micros(900));
    }
    let rate = sent as f64 / start.elapsed().as_secs_f64();
    stop(&mut child);
    stop_plant.store(true, Ordering::Relaxed);
    thread.join().unwrap();
    let st = json(&stats);
    println!(
        "real time, control {rate_hz:.0} Hz, GCS flood {:.0} msg/s: {} steps, jitter p99 {} us (max {:.0}), latency p50 {} us p99 {} us (max {:.0})",
        rate,
        st["steps"],
        st["jitter"]["p99_us"],
        st["jitter"]["max_us"].as_f64().unwrap(),
        st["latency"]["p50_us"],
        st["latency"]["p99_us"],
        st["latency"]["max_us"].as_f64().unwrap(),
    );
}

/// The machine's own floor: a thread sleeping to a fixed period (what any control loop
/// waiting for its next instant, or for a measurement, is subject to).
fn sleep_floor(rate_hz: f64) {
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let n = (10.0 * rate_hz) as usize;
    let mut h = autopilot::daemon::stats::Histogram::default();
    let start = Instant::now();
    let (mut next, mut prev) = (start + period, start);
    for _ in 0..n {
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        }
        let t = Instant::now();
        h.record(((t - prev).as_secs_f64() - period.as_secs_f64()).abs() * 1e6);
        prev = t;
        next += period;
    }
    let s = h.summary();
    println!(
        "machine floor, a bare {rate_hz:.0} Hz sleep loop: jitter p50 {} us p99 {} us (max {:.0})",
        s.p50_us, s.p99_us, s.max_us
    );
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` passes nothing: run only then.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let _ = std::io::stdout().flush();
    lockstep_dive();
    for rate in [200.0, 1000.0] {
        sleep_floor(rate);
        realtime(rate, true);
    }
    realtime(200.0, false);
}
