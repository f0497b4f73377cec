//! The plant link relayed (lockstep answer latency) and what ground stations see.

use std::io::Write;
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mavlink::MavlinkReader;
use mavlink::dialects::common::{MavMessage, MavModeFlag};

/// The plant link, relayed: latency of each lockstep answer (us, log2 buckets).
#[derive(Default)]
pub struct Relay {
    pub pending: Mutex<std::collections::HashMap<u64, Instant>>,
    pub buckets: [AtomicU64; 32],
    pub max_us: AtomicU64,
    pub misses: AtomicU64,
    pub unanswered: AtomicU64,
    pub answers: AtomicU64,
    pub latest_usec: AtomicU64,
}

impl Relay {
    fn record(&self, us: u64, deadline_us: u64) {
        self.buckets[(64 - us.leading_zeros()).min(31) as usize].fetch_add(1, Relaxed);
        self.max_us.fetch_max(us, Relaxed);
        self.answers.fetch_add(1, Relaxed);
        if us > deadline_us {
            self.misses.fetch_add(1, Relaxed);
        }
    }

    /// Answers later than `us`.
    pub fn over(&self, us: u64) -> u64 {
        let from = (64 - us.leading_zeros()) as usize + 1;
        self.buckets[from.min(31)..]
            .iter()
            .map(|b| b.load(Relaxed))
            .sum()
    }
}

/// Accepts the daemon's plant connection and relays it to plant-sim, timing answers.
pub fn relay(listener: TcpListener, plant: u16, r: Arc<Relay>, deadline_us: u64) {
    let (daemon, _) = listener.accept().expect("the daemon connects");
    let up = TcpStream::connect(("127.0.0.1", plant)).expect("plant-sim");
    for s in [&daemon, &up] {
        s.set_nodelay(true).unwrap();
    }
    let (mut to_daemon, mut to_plant) = (daemon.try_clone().unwrap(), up.try_clone().unwrap());
    let r2 = r.clone();
    std::thread::spawn(move || {
        let mut rd = MavlinkReader::new(up);
        while let Ok((h, m)) = rd.read_any_message::<MavMessage>() {
            if let MavMessage::ODOMETRY(o) = &m {
                let mut p = r2.pending.lock().unwrap();
                if p.len() > 64 {
                    // Measurements left unanswered past the deadline are misses.
                    let before = p.len();
                    let late = Duration::from_micros(deadline_us);
                    p.retain(|_, t| t.elapsed() <= late);
                    r2.unanswered.fetch_add((before - p.len()) as u64, Relaxed);
                }
                p.insert(o.time_usec, Instant::now());
                r2.latest_usec.store(o.time_usec, Relaxed);
            }
            let f = link::frame(h.system_id as u8, h.component_id, h.sequence, &m);
            if to_daemon.write_all(&f).is_err() {
                break;
            }
        }
    });
    let mut rd = MavlinkReader::new(daemon);
    while let Ok((h, m)) = rd.read_any_message::<MavMessage>() {
        if let MavMessage::HIL_ACTUATOR_CONTROLS(c) = &m {
            let sent = r.pending.lock().unwrap().remove(&c.time_usec);
            if let Some(t) = sent {
                r.record(t.elapsed().as_micros() as u64, deadline_us);
            }
        }
        let f = link::frame(h.system_id as u8, h.component_id, h.sequence, &m);
        if to_plant.write_all(&f).is_err() {
            break;
        }
    }
}

/// What the controlling ground station sees.
#[derive(Default)]
pub struct Seen {
    pub armed: AtomicBool,
    pub mode: AtomicU64,
    pub heartbeats: AtomicU64,
    /// Heartbeats after the hold began that were not armed in POSHOLD.
    pub bad_heartbeats: AtomicU64,
    pub not_finite: AtomicU64,
    pub holding: AtomicBool,
    pub frames_in: AtomicU64,
}

pub fn watch(stream: TcpStream, seen: Arc<Seen>) {
    let mut rd = MavlinkReader::new(stream);
    while let Ok((h, m)) = rd.read_any_message::<MavMessage>() {
        seen.frames_in.fetch_add(1, Relaxed);
        match m {
            MavMessage::HEARTBEAT(hb) if h.system_id == 1 => {
                let armed = hb
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                seen.armed.store(armed, Relaxed);
                seen.mode.store(u64::from(hb.custom_mode), Relaxed);
                seen.heartbeats.fetch_add(1, Relaxed);
                if seen.holding.load(Relaxed) && !(armed && hb.custom_mode == 16) {
                    seen.bad_heartbeats.fetch_add(1, Relaxed);
                }
            }
            MavMessage::LOCAL_POSITION_NED(p)
                if ![p.x, p.y, p.z, p.vx, p.vy, p.vz]
                    .iter()
                    .all(|v| v.is_finite()) =>
            {
                seen.not_finite.fetch_add(1, Relaxed);
            }
            _ => {}
        }
    }
}

pub fn drain(stream: TcpStream, count: Arc<AtomicU64>) {
    let mut rd = MavlinkReader::new(stream);
    while rd.read_any_message::<MavMessage>().is_ok() {
        count.fetch_add(1, Relaxed);
    }
}
