//! The flood: random non-commanding MAVLink traffic for the soak.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use std::time::{Duration, Instant};

use arbitrary::{Arbitrary, Unstructured};
use autopilot::daemon::io::GcsInput;
use autopilot::daemon::links::{self, Inbound};
use autopilot::daemon::wire::inbound;
use mavlink::dialects::common::{self as mav, MavMessage};

/// xorshift64*: a small deterministic generator for the flood.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

pub fn frame(src: (u8, u8), seq: u8, msg: &MavMessage) -> Vec<u8> {
    link::frame(src.0, src.1, seq, msg)
}

/// Whether the daemon would take any message in `bytes` as a command.
fn commanding(bytes: &[u8]) -> bool {
    let mut ev = Vec::new();
    links::datagram_frames(bytes, 0, |_| Ok(()), &mut ev);
    ev.iter().any(|e| match e {
        Inbound::Frame { msg, .. } => !matches!(
            inbound::decode(msg, 1, 1),
            None | Some(
                GcsInput::Heartbeat { .. }
                    | GcsInput::ParamRequestList
                    | GcsInput::ParamRequestRead { .. }
                    | GcsInput::Other(_)
            )
        ),
        _ => false,
    })
}

/// The next flood datagram (one or a few frames, or garbage) that commands nothing.
fn flood_item(rng: &mut Rng, seq: u8, skipped: &AtomicU64) -> Vec<u8> {
    loop {
        let src = match rng.below(4) {
            0 => (rng.next() as u8, rng.next() as u8),
            _ => (255, 190),
        };
        let b = match rng.below(100) {
            0..60 => {
                let raw = rng.bytes(320);
                match MavMessage::arbitrary(&mut Unstructured::new(&raw)) {
                    Ok(m) => frame(src, seq, &m),
                    Err(_) => continue,
                }
            }
            60..70 => {
                let n = rng.below(300) as usize;
                rng.bytes(n)
            }
            70..80 => {
                // A valid frame with a few bytes flipped (the CRC mostly refuses it).
                let raw = rng.bytes(320);
                let Ok(m) = MavMessage::arbitrary(&mut Unstructured::new(&raw)) else {
                    continue;
                };
                let mut f = frame(src, seq, &m);
                for _ in 0..1 + rng.below(3) {
                    let i = rng.below(f.len() as u64) as usize;
                    f[i] ^= 1 << rng.below(8);
                }
                f
            }
            80..92 => frame(
                src,
                seq,
                &MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA {
                    mavtype: if rng.below(2) == 0 {
                        mav::MavType::MAV_TYPE_GCS
                    } else {
                        mav::MavType::MAV_TYPE_SUBMARINE
                    },
                    ..Default::default()
                }),
            ),
            92..99 => frame(
                src,
                seq,
                &MavMessage::PARAM_REQUEST_READ(mav::PARAM_REQUEST_READ_DATA {
                    param_index: rng.below(60) as i16 - 1,
                    target_system: 1,
                    target_component: 1,
                    param_id: "REF_BW".into(),
                }),
            ),
            // PARAM_REQUEST_LIST: answered by every parameter, so kept rare.
            _ if rng.below(50) == 0 => frame(
                src,
                seq,
                &MavMessage::PARAM_REQUEST_LIST(mav::PARAM_REQUEST_LIST_DATA {
                    target_system: 1,
                    target_component: 1,
                }),
            ),
            _ => continue,
        };
        if commanding(&b) {
            skipped.fetch_add(1, Relaxed);
            continue;
        }
        return b;
    }
}

/// Sends `rate` items/s through `send` until `stop`.
pub fn flood(
    rate: f64,
    seed: u64,
    stop: &AtomicBool,
    sent: &AtomicU64,
    skipped: &AtomicU64,
    mut send: impl FnMut(&[u8]) -> bool,
) {
    let mut rng = Rng(seed | 1);
    let start = Instant::now();
    let mut n = 0u64;
    while !stop.load(Relaxed) {
        let due = (start.elapsed().as_secs_f64() * rate) as u64;
        while n < due {
            let item = flood_item(&mut rng, n as u8, skipped);
            if !send(&item) {
                return;
            }
            n += 1;
            sent.fetch_add(1, Relaxed);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}
