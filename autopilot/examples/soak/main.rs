//! Soak: the real daemon (`target/release/autopilot`) against the real plant-sim
//! (`target/release/plant-sim`, lockstep paced at real time) for a long time, armed in
//! POSHOLD, while ground-station clients on loopback (one UDP, two TCP) send a mixed
//! flood of about 10^4 messages/s: random messages of the common dialect, garbage bytes,
//! frames with random edits, heartbeats, parameter reads. Nothing in the flood may move
//! or disarm the vehicle: any message the daemon would decode as a command (COMMAND_*,
//! SET_MODE, setpoints, MISSION_*, PARAM_SET, MANUAL_CONTROL, SET_GPS_GLOBAL_ORIGIN),
//! whatever its target, is left out, so the invariant is "it holds station".
//!
//! Measured and printed: the daemon's RSS (VmRSS from /proc, every `--sample` s;
//! "flat" when the last third's maximum is within 5 % of the first third's maximum,
//! samples after the flood started); lockstep answer latency as seen on the plant link,
//! which this program relays (the time from an ODOMETRY leaving the relay towards the
//! daemon to its HIL_ACTUATOR_CONTROLS coming back; a **deadline miss** is an answer
//! later than `--deadline-ms`, 50 ms by default, or none at all); frames sent; whether
//! the daemon stayed armed in POSHOLD with finite telemetry; the true excursion from
//! plant-sim's `--truth` CSV; plant-sim's `--summary` counters and the daemon's `--stats`.
//! Also the machine's CPU pressure (/proc/pressure/cpu): the daemon's plant-link failsafe
//! disarms after 0.25 s of wall time without a measurement, so on a shared, overloaded
//! machine a stall of the processes (not of the daemon's logic) fails the soak; run the
//! real soak on an otherwise idle machine.
//!
//! Run (an example, not a bench: `cargo bench` must not start a 30-minute soak):
//!
//! ```text
//! cargo build --release --bins
//! cargo run --release -p autopilot --example soak                 # the real soak, 30 min
//! cargo run --release -p autopilot --example soak -- --smoke      # about 20 s
//! cargo run --release -p autopilot --example soak -- --duration 60 --rate 10000
//! ```
//!
//! Exit status 1 when the vehicle did not hold (disarmed, left POSHOLD, non-finite
//! telemetry, or a true excursion over `--max-excursion` m) or a deadline was missed.

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use std::time::{Duration, Instant};

use clap::Parser;
use mavlink::dialects::common::{self as mav, MavCmd, MavMessage};

mod flood;
mod relay;

use flood::{flood, frame};
use relay::{Relay, Seen, drain, relay, watch};

#[derive(Debug, Parser)]
struct Cli {
    /// Seconds of flood while holding station (the real soak: 1800).
    #[arg(long, default_value_t = 1800.0)]
    duration: f64,
    /// Smoke run: 20 s, RSS sampled every 2 s.
    #[arg(long)]
    smoke: bool,
    /// Flood rate, messages per second over all clients.
    #[arg(long, default_value_t = 10_000.0)]
    rate: f64,
    /// RSS sampling period (s).
    #[arg(long, default_value_t = 10.0)]
    sample: f64,
    /// A lockstep answer later than this (ms) is a deadline miss.
    #[arg(long, default_value_t = 50.0)]
    deadline_ms: f64,
    /// Largest true excursion from the holding pose (m) that passes.
    #[arg(long, default_value_t = 0.1)]
    max_excursion: f64,
    /// Seed of the flood.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (truth CSV, summaries); default a temporary one.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The machine's CPU pressure: the share of the last 10 s some task waited for a CPU
/// (%, /proc/pressure/cpu), to tell a loaded machine from a slow daemon.
fn cpu_pressure() -> f64 {
    std::fs::read_to_string("/proc/pressure/cpu")
        .ok()
        .and_then(|s| {
            let avg = s.split_whitespace().find(|w| w.starts_with("avg10="))?;
            avg.trim_start_matches("avg10=").parse().ok()
        })
        .unwrap_or(f64::NAN)
}

fn rss_kb(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn log(out: &Path, name: &str) -> std::fs::File {
    std::fs::File::create(out.join(name)).expect("log file")
}

/// Starts a process and waits for `n` "listening on" lines on its stdout.
fn spawn(cmd: &mut Command, n: usize) -> (Child, Vec<String>) {
    let mut child = cmd.stdout(Stdio::piped()).spawn().expect("binary");
    let out = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let mut lines = Vec::new();
    while lines.len() < n {
        match rx.recv_timeout(Duration::from_secs(10)) {
            Ok(l) if l.starts_with("listening on ") => lines.push(l),
            Ok(_) => {}
            Err(_) => panic!("{cmd:?} did not start: {lines:?}"),
        }
    }
    (child, lines)
}

/// The port of the first "listening on SCHEME..." line.
fn port(lines: &[String], scheme: &str) -> u16 {
    lines
        .iter()
        .filter_map(|l| l.strip_prefix("listening on ")?.strip_prefix(scheme))
        .find_map(|a| a.rsplit(':').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no {scheme} port in {lines:?}"))
}

fn interrupt(child: &mut Child) {
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let _ = child.wait();
}

fn command(gcs: &mut TcpStream, seq: &mut u8, cmd: MavCmd, p1: f32, p2: f32) {
    let m = MavMessage::COMMAND_LONG(mav::COMMAND_LONG_DATA {
        param1: p1,
        param2: p2,
        command: cmd,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    });
    *seq = seq.wrapping_add(1);
    let _ = gcs.write_all(&frame((255, 190), *seq, &m));
}

fn gcs_heartbeat(seq: u8) -> Vec<u8> {
    frame(
        (255, 190),
        seq,
        &MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA {
            mavtype: mav::MavType::MAV_TYPE_GCS,
            autopilot: mav::MavAutopilot::MAV_AUTOPILOT_INVALID,
            ..Default::default()
        }),
    )
}

/// The largest true distance from the pose at `t0` (m) over rows after it, and rows.
fn excursion(truth: &Path, t0: f64) -> (f64, u64) {
    let f = BufReader::new(std::fs::File::open(truth).expect("truth CSV"));
    let (mut origin, mut worst, mut rows) = (None::<[f64; 3]>, 0.0f64, 0u64);
    for line in f.lines().skip(1).map_while(Result::ok) {
        let v: Vec<f64> = line
            .split(',')
            .take(4)
            .filter_map(|x| x.parse().ok())
            .collect();
        if v.len() < 4 || v[0] < t0 {
            continue;
        }
        rows += 1;
        let o = *origin.get_or_insert([v[1], v[2], v[3]]);
        let d = ((v[1] - o[0]).powi(2) + (v[2] - o[1]).powi(2) + (v[3] - o[2]).powi(2)).sqrt();
        worst = worst.max(if d.is_finite() { d } else { f64::INFINITY });
    }
    (worst, rows)
}

fn main() {
    let mut cli = Cli::parse();
    if cli.smoke {
        (cli.duration, cli.sample) = (20.0, 2.0);
    }
    let bin = std::env::current_exe().unwrap();
    let dir = bin.parent().and_then(Path::parent).unwrap().to_path_buf();
    let (ap_bin, plant_bin) = (dir.join("autopilot"), dir.join("plant-sim"));
    assert!(
        ap_bin.exists() && plant_bin.exists(),
        "build the binaries first: cargo build --release --bins ({} missing)",
        dir.display()
    );
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = cli
        .out
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("soak-{}", std::process::id())));
    std::fs::create_dir_all(out.join("state")).unwrap();
    let (truth, summary, stats) = (
        out.join("truth.csv"),
        out.join("plant-summary.json"),
        out.join("daemon-stats.json"),
    );
    let (mut plant, lines) = spawn(
        Command::new(&plant_bin)
            .arg("--scenario")
            .arg(root.join("config/scenarios/dive.toml"))
            .args(["--listen", "tcpin:127.0.0.1:0", "--speed", "1"])
            .arg("--truth")
            .arg(&truth)
            .arg("--summary")
            .arg(&summary)
            .env("RUST_LOG", "warn")
            .stderr(log(&out, "plant-sim.log")),
        1,
    );
    let plant_port = port(&lines, "");
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let relay_port = listener.local_addr().unwrap().port();
    let r = Arc::new(Relay::default());
    let deadline_us = (cli.deadline_ms * 1000.0) as u64;
    let r2 = r.clone();
    std::thread::spawn(move || relay(listener, plant_port, r2, deadline_us));
    let (mut daemon, lines) = spawn(
        Command::new(&ap_bin)
            .arg("--config")
            .arg(root.join("config/autopilot.toml"))
            .args(["--plant", &format!("tcpout:127.0.0.1:{relay_port}")])
            .args(["--gcs", "udpin:127.0.0.1:0", "--gcs", "tcpin:127.0.0.1:0"])
            .arg("--state-dir")
            .arg(out.join("state"))
            .arg("--stats")
            .arg(&stats)
            .env("RUST_LOG", "warn")
            .stderr(log(&out, "daemon.log")),
        2,
    );
    let (udp_port, tcp_port) = (port(&lines, "udpin:"), port(&lines, "tcpin:"));
    let pid = daemon.id();

    // The controlling ground station: heartbeats, arm, POSHOLD.
    let seen = Arc::new(Seen::default());
    let mut gcs = TcpStream::connect(("127.0.0.1", tcp_port)).unwrap();
    gcs.set_nodelay(true).unwrap();
    let (s2, g2) = (seen.clone(), gcs.try_clone().unwrap());
    std::thread::spawn(move || watch(g2, s2));
    let mut seq = 0u8;
    let t_setup = Instant::now();
    while !(seen.armed.load(Relaxed) && seen.mode.load(Relaxed) == 16) {
        assert!(
            t_setup.elapsed() < Duration::from_secs(30),
            "could not arm in POSHOLD"
        );
        gcs.write_all(&gcs_heartbeat(seq)).unwrap();
        command(
            &mut gcs,
            &mut seq,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            1.0,
            0.0,
        );
        command(&mut gcs, &mut seq, MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 16.0);
        std::thread::sleep(Duration::from_millis(500));
    }
    std::thread::sleep(Duration::from_secs(2));
    let t_hold = r.latest_usec.load(Relaxed) as f64 * 1e-6;
    seen.holding.store(true, Relaxed);
    println!(
        "soak: armed in POSHOLD at sim t = {t_hold:.1} s; flooding {} msg/s for {} s",
        cli.rate, cli.duration
    );

    // The flood: one UDP client (3/4 of the rate), two TCP clients (1/8 each).
    let stop = Arc::new(AtomicBool::new(false));
    let (sent, skipped, received) = (
        Arc::new(AtomicU64::new(0)),
        Arc::new(AtomicU64::new(0)),
        Arc::new(AtomicU64::new(0)),
    );
    let mut threads = Vec::new();
    for k in 0..3u64 {
        let (stop, sent, skipped, received) = (
            stop.clone(),
            sent.clone(),
            skipped.clone(),
            received.clone(),
        );
        let (rate, seed) = (
            cli.rate * if k == 0 { 0.75 } else { 0.125 },
            cli.seed * 7 + k,
        );
        threads.push(std::thread::spawn(move || {
            if k == 0 {
                let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
                sock.connect(("127.0.0.1", udp_port)).unwrap();
                let rx = sock.try_clone().unwrap();
                rx.set_read_timeout(Some(Duration::from_millis(200)))
                    .unwrap();
                let (stop2, received2) = (stop.clone(), received.clone());
                std::thread::spawn(move || {
                    let mut buf = [0u8; 65536];
                    while !stop2.load(Relaxed) {
                        if rx.recv(&mut buf).is_ok() {
                            received2.fetch_add(1, Relaxed);
                        }
                    }
                });
                flood(rate, seed, &stop, &sent, &skipped, |b| {
                    let _ = sock.send(b);
                    true
                });
            } else {
                let mut s = TcpStream::connect(("127.0.0.1", tcp_port)).unwrap();
                let rx = s.try_clone().unwrap();
                std::thread::spawn(move || drain(rx, received));
                flood(rate, seed, &stop, &sent, &skipped, |b| {
                    s.write_all(b).is_ok()
                });
            }
        }));
    }

    // Sampling, and the control station's heartbeat.
    println!("  t_s   rss_kb  frames_sent  answers  max_answer_ms  misses  armed mode  cpu_psi_%");
    let (start, mut rss, mut psi) = (Instant::now(), Vec::new(), Vec::new());
    let mut next_sample = 0.0;
    while start.elapsed().as_secs_f64() < cli.duration {
        gcs.write_all(&gcs_heartbeat(seq)).unwrap();
        seq = seq.wrapping_add(1);
        let t = start.elapsed().as_secs_f64();
        if t >= next_sample {
            next_sample += cli.sample;
            let kb = rss_kb(pid).unwrap_or(0);
            rss.push(kb);
            psi.push(cpu_pressure());
            println!(
                "{t:5.0} {kb:8} {:12} {:8} {:14.2} {:7} {:6} {:4} {:10.1}",
                sent.load(Relaxed),
                r.answers.load(Relaxed),
                r.max_us.load(Relaxed) as f64 / 1000.0,
                r.misses.load(Relaxed),
                seen.armed.load(Relaxed),
                seen.mode.load(Relaxed),
                psi.last().copied().unwrap_or(f64::NAN)
            );
        }
        std::thread::sleep(Duration::from_millis(250));
    }
    stop.store(true, Relaxed);
    for t in threads {
        let _ = t.join();
    }
    let alive = daemon.try_wait().ok().flatten().is_none();
    let held = seen.armed.load(Relaxed) && seen.mode.load(Relaxed) == 16;
    interrupt(&mut daemon);
    interrupt(&mut plant);

    // Report.
    let third = (rss.len() / 3).max(1);
    let first = *rss[..third].iter().max().unwrap_or(&0);
    let last = *rss[rss.len() - third..].iter().max().unwrap_or(&0);
    let growth = 100.0 * (last as f64 - first as f64) / first.max(1) as f64;
    let (worst, rows) = excursion(&truth, t_hold);
    // Still pending at the end: at most the one in flight when the daemon stopped.
    let unanswered =
        r.unanswered.load(Relaxed) + r.pending.lock().unwrap().len().saturating_sub(1) as u64;
    let misses = r.misses.load(Relaxed) + unanswered;
    let plant_json = std::fs::read_to_string(&summary).unwrap_or_default();
    let stats_json = std::fs::read_to_string(&stats).unwrap_or_default();
    let ok = alive
        && held
        && seen.bad_heartbeats.load(Relaxed) == 0
        && seen.not_finite.load(Relaxed) == 0
        && worst <= cli.max_excursion
        && misses == 0;
    let warnings = std::fs::read_to_string(out.join("daemon.log"))
        .map(|t| t.lines().filter(|l| l.contains("WARN")).count())
        .unwrap_or(0);
    println!(
        "soak: {:.0} s of flood, output in {} ({warnings} WARN lines in daemon.log)",
        cli.duration,
        out.display()
    );
    println!(
        "  frames sent {} ({:.0}/s; {} commanding draws left out), frames received {} (+{} by the control station)",
        sent.load(Relaxed),
        sent.load(Relaxed) as f64 / cli.duration,
        skipped.load(Relaxed),
        received.load(Relaxed),
        seen.frames_in.load(Relaxed)
    );
    println!(
        "  RSS: first third max {first} kB, last third max {last} kB ({growth:+.1} %): {}",
        if growth.abs() <= 5.0 {
            "flat"
        } else {
            "NOT flat"
        }
    );
    println!(
        "  lockstep answers {}: max {:.2} ms, over 1 ms {}, over 10 ms {}, deadline ({} ms) misses {misses} ({unanswered} unanswered)",
        r.answers.load(Relaxed),
        r.max_us.load(Relaxed) as f64 / 1000.0,
        r.over(1000),
        r.over(10_000),
        cli.deadline_ms
    );
    println!(
        "  daemon alive {alive}, armed in POSHOLD at the end {held}, {} heartbeats ({} not armed in POSHOLD), {} non-finite LOCAL_POSITION_NED",
        seen.heartbeats.load(Relaxed),
        seen.bad_heartbeats.load(Relaxed),
        seen.not_finite.load(Relaxed)
    );
    println!(
        "  machine CPU pressure (some avg10): mean {:.1} %, max {:.1} % over the samples",
        psi.iter().sum::<f64>() / psi.len().max(1) as f64,
        psi.iter().copied().fold(0.0, f64::max)
    );
    println!("  true excursion from the holding pose: {worst:.4} m over {rows} truth rows");
    println!("  plant-sim summary: {}", plant_json.replace('\n', " "));
    println!("  daemon stats: {}", stats_json.replace('\n', " "));
    println!("soak: {}", if ok { "PASS" } else { "FAIL" });
    std::process::exit(if ok { 0 } else { 1 });
}
