//! Ground-station fuzz: random input through the wire layer (MAVLink 2 frames parsed as
//! the daemon's links parse them, `wire::inbound::decode`) into the core (`handle_gcs`),
//! interleaved with steady plant measurements and waits, from an armed vehicle in each
//! mode (and disarmed, and before any measurement). Inputs: random messages of the
//! common dialect (rust-mavlink's `arbitrary` feature), plausible commands, setpoints,
//! parameters and missions with special values (NaN, inf, 3.4e38, mode numbers, 21196),
//! random byte chunks, and valid frames with random edits (CRC left wrong or fixed up).
//!
//! Checked after every input: no panic; every actuation finite and within [-1, 1];
//! every output encodable (it round-trips through a frame); a refused command leaves mode
//! and arming unchanged, and so does any non-commanding input (heartbeats, parameter
//! reads, anything else), which also persists nothing. The second property feeds only
//! non-commanding input: then the reference must not move (0.01 m, 0.01 rad).
//!
//! CI size (about 10^4 frames, under a second): `cargo test --release -p autopilot --test
//! fuzz_gcs`. The big run (1.3*10^6 frames over the two properties, about 80 s on 2 cores):
//! `FUZZ_GCS_FRAMES=1000000 cargo test --release -p autopilot --test fuzz_gcs -- --nocapture`.
#![allow(deprecated)] // SET_MODE and SET_GPS_GLOBAL_ORIGIN are what ground stations send

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use arbitrary::{Arbitrary, Unstructured};
use autopilot::daemon::io::{GcsInput, Out};
use autopilot::daemon::modes::FlightMode;
use mavlink::Message;
use mavlink::dialects::common::{self as mav, MavCmd, MavFrame, MavMessage};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

mod fuzz_common;

use fuzz_common::{GCS, Sim, Start, check_delivered, commanding, count, distance, frame};

/// Frames per case, on average (cases = frames / this).
const PER_CASE: u64 = 70;

#[derive(Debug, Clone)]
enum Input {
    /// A random message of the common dialect.
    Message((u8, u8), MavMessage),
    /// A commanding message with plausible and special values.
    Plausible((u8, u8), MavMessage),
    /// A chunk of random bytes.
    Raw(Vec<u8>),
    /// A valid frame with byte edits (xor at an offset), cut short or not, after garbage.
    Mutated {
        msg: MavMessage,
        edits: Vec<(u16, u8)>,
        fix_crc: bool,
        cut: Option<u16>,
        prefix: Vec<u8>,
    },
    /// Steady measurements (1 ms each).
    Measure(u16),
    /// Wall time without a measurement (ms; at most 0.2 s after the last one).
    Wait(u16),
}

fn message() -> impl Strategy<Value = MavMessage> {
    vec(any::<u8>(), 0..320).prop_map(|b| {
        MavMessage::arbitrary(&mut Unstructured::new(&b))
            .unwrap_or_else(|_| MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA::default()))
    })
}

fn source() -> impl Strategy<Value = (u8, u8)> {
    prop_oneof![8 => Just(GCS), 1 => Just((1, 1)), 1 => any::<(u8, u8)>()]
}

fn target() -> impl Strategy<Value = u8> {
    prop_oneof![8 => Just(1u8), 2 => Just(0u8), 1 => any::<u8>()]
}

/// Plausible and special float values.
fn value() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -10.0f32..10.0,
        2 => prop::sample::select(vec![
            0.0f32, 1.0, -1.0, 0.5, 21196.0, 2.0, 3.0, 4.0, 9.0, 16.0, 19.0, 81.0, 209.0, 65535.0,
        ]),
        1 => prop::sample::select(vec![
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            -f32::MAX,
            1e10,
            -1e10,
            1e-30,
            -0.0,
        ]),
        1 => any::<f32>(),
    ]
}

fn values<const N: usize>() -> impl Strategy<Value = [f32; N]> {
    vec(value(), N).prop_map(|v| std::array::from_fn(|i| v[i]))
}

fn command_id() -> impl Strategy<Value = MavCmd> {
    use MavCmd::*;
    #[allow(deprecated)]
    let cmds = vec![
        MAV_CMD_COMPONENT_ARM_DISARM,
        MAV_CMD_DO_SET_MODE,
        MAV_CMD_REQUEST_MESSAGE,
        MAV_CMD_SET_MESSAGE_INTERVAL,
        MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
        MAV_CMD_CONDITION_YAW,
        MAV_CMD_DO_CHANGE_SPEED,
        MAV_CMD_NAV_LAND,
        MAV_CMD_MISSION_START,
        MAV_CMD_DO_SET_MISSION_CURRENT,
        MAV_CMD_NAV_WAYPOINT,
        MAV_CMD_DO_REPOSITION,
        MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN,
    ];
    prop::sample::select(cmds)
}

/// The daemon's parameter ids (from a PARAM_REQUEST_LIST), plus one unknown.
fn param_ids() -> &'static Vec<String> {
    static IDS: OnceLock<Vec<String>> = OnceLock::new();
    IDS.get_or_init(|| {
        let mut s = Sim::fresh();
        s.ap.handle_gcs(1, GCS, GcsInput::ParamRequestList, Duration::ZERO);
        let mut ids: Vec<String> = s
            .drain()
            .unwrap()
            .into_iter()
            .filter_map(|(_, o)| match o {
                Out::ParamValue { id, .. } => Some(id),
                _ => None,
            })
            .collect();
        ids.push("NO_SUCH_PARAM".into());
        ids
    })
}

fn plausible() -> impl Strategy<Value = MavMessage> {
    let long = (target(), command_id(), values::<7>(), 0u8..3).prop_map(|(t, command, p, c)| {
        MavMessage::COMMAND_LONG(mav::COMMAND_LONG_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            command,
            target_system: t,
            target_component: if t == 1 { 1 } else { 0 },
            confirmation: c,
        })
    });
    let int = (target(), command_id(), values::<5>(), any::<(i32, i32)>()).prop_map(
        |(t, command, p, (x, y))| {
            MavMessage::COMMAND_INT(mav::COMMAND_INT_DATA {
                param1: p[0],
                param2: p[1],
                param3: p[2],
                param4: p[3],
                x,
                y,
                z: p[4],
                command,
                target_system: t,
                ..Default::default()
            })
        },
    );
    let set_mode = (target(), any::<bool>(), value()).prop_map(|(t, custom, m)| {
        #[allow(deprecated)]
        MavMessage::SET_MODE(mav::SET_MODE_DATA {
            custom_mode: m as u32,
            target_system: t,
            base_mode: if custom {
                mav::MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            } else {
                mav::MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
            },
        })
    });
    let setpoint =
        (target(), any::<u16>(), any::<bool>(), values::<11>()).prop_map(|(t, mask, ned, v)| {
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(mav::SET_POSITION_TARGET_LOCAL_NED_DATA {
                x: v[0],
                y: v[1],
                z: v[2],
                vx: v[3],
                vy: v[4],
                vz: v[5],
                afx: v[6],
                afy: v[7],
                afz: v[8],
                yaw: v[9],
                yaw_rate: v[10],
                target_system: t,
                coordinate_frame: if ned {
                    MavFrame::MAV_FRAME_LOCAL_NED
                } else {
                    MavFrame::MAV_FRAME_BODY_FRD
                },
                type_mask: mav::PositionTargetTypemask::from_bits_truncate(mask),
                ..Default::default()
            })
        });
    let sticks = (target(), any::<[i16; 4]>()).prop_map(|(t, a)| {
        MavMessage::MANUAL_CONTROL(mav::MANUAL_CONTROL_DATA {
            x: a[0],
            y: a[1],
            z: a[2],
            r: a[3],
            target: t,
            ..Default::default()
        })
    });
    let param_set =
        (target(), prop::sample::select(param_ids().clone()), value()).prop_map(|(t, id, v)| {
            MavMessage::PARAM_SET(mav::PARAM_SET_DATA {
                param_value: v,
                target_system: t,
                param_id: id.as_str().into(),
                ..Default::default()
            })
        });
    let count = (target(), 0u16..5).prop_map(|(t, count)| {
        MavMessage::MISSION_COUNT(mav::MISSION_COUNT_DATA {
            count,
            target_system: t,
            ..Default::default()
        })
    });
    let item = (target(), 0u16..5, values::<4>(), -50_000i32..50_000).prop_map(|(t, seq, p, x)| {
        MavMessage::MISSION_ITEM_INT(mav::MISSION_ITEM_INT_DATA {
            param1: p[0],
            param2: p[1],
            x,
            y: -x,
            z: p[3],
            seq,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            target_system: t,
            frame: MavFrame::MAV_FRAME_LOCAL_NED,
            autocontinue: 1,
            ..Default::default()
        })
    });
    let origin = (target(), any::<(i32, i32)>()).prop_map(|(t, (latitude, longitude))| {
        MavMessage::SET_GPS_GLOBAL_ORIGIN(mav::SET_GPS_GLOBAL_ORIGIN_DATA {
            latitude,
            longitude,
            target_system: t,
            ..Default::default()
        })
    });
    prop_oneof![
        4 => long, 1 => int, 2 => set_mode, 3 => setpoint, 1 => sticks, 2 => param_set,
        1 => count, 2 => item, 1 => origin,
    ]
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        6 => (source(), message()).prop_map(|(s, m)| Input::Message(s, m)),
        4 => (source(), plausible()).prop_map(|(s, m)| Input::Plausible(s, m)),
        1 => vec(any::<u8>(), 0..300).prop_map(Input::Raw),
        2 => (
            prop_oneof![message(), plausible()],
            vec(any::<(u16, u8)>(), 1..4),
            any::<bool>(),
            proptest::option::weighted(0.2, any::<u16>()),
            vec(any::<u8>(), 0..4),
        )
            .prop_map(|(msg, edits, fix_crc, cut, prefix)| Input::Mutated {
                msg,
                edits,
                fix_crc,
                cut,
                prefix
            }),
        4 => (1u16..20).prop_map(Input::Measure),
        1 => (0u16..250).prop_map(Input::Wait),
    ]
}

fn start() -> impl Strategy<Value = Start> {
    prop_oneof![
        4 => Just(Start::Armed(FlightMode::PosHold)),
        2 => Just(Start::Armed(FlightMode::Guided)),
        1 => Just(Start::Armed(FlightMode::AltHold)),
        1 => Just(Start::Armed(FlightMode::Stabilize)),
        1 => Just(Start::Armed(FlightMode::Manual)),
        1 => Just(Start::Armed(FlightMode::Surface)),
        1 => Just(Start::Disarmed),
        1 => Just(Start::Fresh),
    ]
}

/// A valid frame with edits; `fix_crc` recomputes the checksum over the edited bytes
/// so that the payload decoder sees them.
fn mutated(
    msg: &MavMessage,
    edits: &[(u16, u8)],
    fix_crc: bool,
    cut: Option<u16>,
    prefix: &[u8],
) -> Vec<u8> {
    let mut f = frame(GCS, 0, msg);
    let n = f.len();
    for &(at, x) in edits {
        f[at as usize % n] ^= x;
    }
    if fix_crc {
        // STX, 9 header bytes, payload, 2 CRC bytes; the length byte may have been edited.
        let len = (f[1] as usize).min(n.saturating_sub(12));
        f[1] = len as u8;
        let id = u32::from_le_bytes([f[7], f[8], f[9], 0]);
        let crc = mavlink::calculate_crc(&f[1..10 + len], MavMessage::extra_crc(id));
        f.truncate(10 + len);
        f.extend_from_slice(&crc.to_le_bytes());
    }
    if let Some(c) = cut {
        f.truncate(c as usize % (f.len() + 1));
    }
    let mut out = prefix.to_vec();
    out.extend_from_slice(&f);
    out
}

/// Runs one case; with `quiet`, only non-commanding input reaches the core and the
/// reference, mode and arming must stay where they were.
fn run_case(start: Start, inputs: &[Input], quiet: bool) -> Result<u64, TestCaseError> {
    let mut s = Sim::start(start)?;
    let (ref0, mode0, armed0) = (s.ap.debug_reference().pos, s.ap.mode(), s.ap.is_armed());
    let mut frames = 0u64;
    let mut seq = 0u8;
    let mut deliver = |i: &GcsInput| !quiet || !commanding(i);
    for input in inputs {
        let bytes = match input {
            Input::Measure(n) => {
                s.steady(u64::from(*n))?;
                None
            }
            Input::Wait(ms) => {
                s.wait(Duration::from_millis(u64::from(*ms)))?;
                None
            }
            Input::Message(src, m) | Input::Plausible(src, m) => Some(frame(*src, seq, m)),
            Input::Raw(b) => Some(b.clone()),
            Input::Mutated {
                msg,
                edits,
                fix_crc,
                cut,
                prefix,
            } => Some(mutated(msg, edits, *fix_crc, *cut, prefix)),
        };
        if let Some(b) = bytes {
            frames += 1;
            seq = seq.wrapping_add(1);
            for d in s.datagram(&b, &mut deliver)? {
                check_delivered(&d)?;
            }
        }
        if quiet && start != Start::Fresh {
            let r = s.ap.debug_reference().pos;
            let moved = distance(&r, &ref0, mode0.controlled());
            prop_assert!(
                moved <= 0.01,
                "reference moved {moved} from {ref0:?} to {r:?} after {input:?}"
            );
            prop_assert_eq!((s.ap.mode(), s.ap.is_armed()), (mode0, armed0));
        }
    }
    Ok(frames)
}

fn config(frames: u64) -> ProptestConfig {
    ProptestConfig {
        cases: (frames / PER_CASE).max(1) as u32,
        max_shrink_time: 60_000,
        source_file: Some(file!()),
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::default()
    }
}

/// Prints the count and rate at the end of a run (visible with --nocapture).
struct Tally(&'static str, Instant, AtomicU64);

impl Tally {
    fn new(name: &'static str) -> Tally {
        Tally(name, Instant::now(), AtomicU64::new(0))
    }

    fn add(&self, n: u64) {
        self.2.fetch_add(n, Ordering::Relaxed);
    }
}

impl Drop for Tally {
    fn drop(&mut self) {
        let s = self.1.elapsed().as_secs_f64();
        let n = self.2.load(Ordering::Relaxed);
        eprintln!(
            "{}: {n} frames in {s:.1} s ({:.0} frames/s); since start: {}",
            self.0,
            n as f64 / s,
            fuzz_common::coverage()
        );
    }
}

#[test]
fn gcs_fuzz_keeps_the_invariants() {
    let frames = count("FUZZ_GCS_FRAMES", 10_000);
    let tally = Tally::new("gcs_fuzz_keeps_the_invariants");
    proptest!(config(frames), |(start in start(), inputs in vec(input(), 1..200))| {
        tally.add(run_case(start, &inputs, false)?);
    });
}

#[test]
fn non_commanding_input_does_not_move_the_vehicle() {
    let frames = count("FUZZ_GCS_FRAMES", 10_000) / 4;
    let tally = Tally::new("non_commanding_input_does_not_move_the_vehicle");
    let start = prop_oneof![
        Just(Start::Armed(FlightMode::PosHold)),
        Just(Start::Armed(FlightMode::Guided)),
        Just(Start::Armed(FlightMode::AltHold)),
    ];
    proptest!(config(frames), |(start in start, inputs in vec(input(), 1..200))| {
        tally.add(run_case(start, &inputs, true)?);
    });
}

#[test]
fn random_messages_encode_and_decode() {
    // The wire layer alone: every random message of the dialect survives the encoder the
    // daemon uses and the parser its links use (no panic; same message id back).
    proptest!(config(200_000), |(m in message())| {
        let f = frame(GCS, 0, &m);
        let mut events = Vec::new();
        autopilot::daemon::links::datagram_frames(&f, 1, |_| Ok(()), &mut events);
        prop_assert_eq!(events.len(), 1);
        if let autopilot::daemon::links::Inbound::Frame { msg, .. } = &events[0] {
            prop_assert_eq!(msg.message_id(), m.message_id());
        }
    });
}
