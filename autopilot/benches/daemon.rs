//! The daemon over MAVLink, measured (issue 4, and the real-time loop):
//!
//! 1. lockstep: a 100 s dive (plant-sim, unpaced lockstep, 1 kHz) against the autopilot
//!    process; target: at least 20x faster than real time;
//! 2. the machine's floor: a bare loop sleeping to absolute deadlines (clock_nanosleep
//!    TIMER_ABSTIME, the daemon's own `Ticker`) at 200 Hz and 1 kHz, SCHED_OTHER and
//!    SCHED_FIFO, alone;
//! 3. real time, plant-sim free-running at 1 kHz, the daemon's control thread at 200 Hz
//!    and 1 kHz (SCHED_FIFO 50; and SCHED_OTHER under the flood), idle and with a
//!    ground station flooding the GCS link with 10,000 messages/s, while a bare
//!    SCHED_FIFO loop at the same rate runs beside it under the same load: lateness
//!    (wake-up minus deadline) p50/p99/max and missed deadlines of both, the daemon's as
//!    it measures them itself (`--stats`), with its jitter and latency; target: the
//!    daemon's lateness p99 <= 1.5x the bare loop's beside it, 0 missed deadlines.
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

/// Lateness figures (us) and missed deadlines of a loop.
struct Late {
    p50: f64,
    p99: f64,
    max: f64,
    missed: u64,
    n: u64,
}

impl std::fmt::Display for Late {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "lateness p50 {:.0} us p99 {:.0} us max {:.0} us, {} missed of {}",
            self.p50, self.p99, self.max, self.missed, self.n
        )
    }
}

/// A bare loop on the daemon's `Ticker` (clock_nanosleep to absolute deadlines) in a
/// thread of its own, SCHED_FIFO 50 when `fifo` (if permitted), until `stop` or for
/// `secs`.
fn bare(
    rate_hz: f64,
    fifo: bool,
    secs: f64,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<Late> {
    use autopilot::daemon::realtime::{self, RealtimeSection, Ticker};
    std::thread::spawn(move || {
        if fifo {
            let e = realtime::enter(&RealtimeSection {
                priority: 50,
                lock_memory: false,
            });
            if let Some(w) = e.warning() {
                println!("bare loop: {w}");
            }
        }
        let mut h = autopilot::daemon::stats::Histogram::default();
        let mut t = Ticker::new(Duration::from_secs_f64(1.0 / rate_hz));
        let (mut missed, n) = (0, (secs * rate_hz) as u64);
        for _ in 0..n {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            let tick = t.wait();
            h.record(tick.lateness.as_secs_f64() * 1e6);
            missed += tick.missed;
        }
        let s = h.summary();
        Late {
            p50: s.p50_us,
            p99: s.p99_us,
            max: s.max_us,
            missed,
            n: s.count + missed,
        }
    })
}

fn realtime(rate_hz: f64, flood: bool, priority: u8) {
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
            ("priority = 50", &format!("priority = {priority}")),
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
    // The floor under the same load: a bare SCHED_FIFO loop beside the daemon.
    let stop_bare = Arc::new(AtomicBool::new(false));
    let beside = bare(rate_hz, true, 1e6, stop_bare.clone());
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
    stop_bare.store(true, Ordering::Relaxed);
    let beside = beside.join().unwrap();
    stop(&mut child);
    stop_plant.store(true, Ordering::Relaxed);
    thread.join().unwrap();
    let st = json(&stats);
    let l = &st["lateness"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let missed = st["missed_deadlines"].as_u64().unwrap();
    let daemon = Late {
        p50: f(&l["p50_us"]),
        p99: f(&l["p99_us"]),
        max: f(&l["max_us"]),
        missed,
        n: l["count"].as_u64().unwrap() + missed,
    };
    let ratio = daemon.p99 / beside.p99.max(1.0);
    let sched = if priority > 0 {
        "SCHED_FIFO"
    } else {
        "SCHED_OTHER"
    };
    println!(
        "real time {rate_hz:.0} Hz, daemon {sched}, GCS {rate:.0} msg/s:\n  daemon: {daemon}; {} steps, {} deadlines without a measurement; jitter p99 {} us; latency p50 {} us p99 {} us\n  bare SCHED_FIFO loop beside it: {beside}\n  daemon p99 / bare p99 = {ratio:.2} (target <= 1.5), missed {missed} (target 0)",
        st["steps"],
        st["without_measurement"],
        st["jitter"]["p99_us"],
        st["latency"]["p50_us"],
        st["latency"]["p99_us"],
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
        for fifo in [false, true] {
            let sched = if fifo { "SCHED_FIFO" } else { "SCHED_OTHER" };
            let late = bare(rate, fifo, 5.0, Arc::default()).join().unwrap();
            println!("bare loop alone, {rate:.0} Hz, {sched}: {late}");
        }
    }
    for rate in [200.0, 1000.0] {
        realtime(rate, false, 50);
        realtime(rate, true, 50);
        realtime(rate, true, 0);
    }
}
