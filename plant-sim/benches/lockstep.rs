//! Lockstep speed of plant-sim over loopback TCP, and where the time goes.
//!
//! * `round trip`: a minimal client against the real `plant-sim` process: send
//!   HIL_ACTUATOR_CONTROLS, wait for the next ODOMETRY. One iteration = one simulated
//!   sensor period; steps/s = 1 / time. Target (issue 3): >= 20,000 steps/s.
//! * `model`: the plant's share: RK4 over one period (1 ms at 1 kHz) with thruster lag,
//!   the eq (32) disturbance and the noise draw.
//! * `encode + decode`: the MAVLink share: both messages serialized and parsed once.
//!
//! The rest of the round trip is the kernel: four syscalls (a write and a read on each
//! side) and two wake-ups of a process blocked in read.

use std::hint::black_box;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use criterion::{Criterion, criterion_group, criterion_main};
use mavlink::dialects::common::{
    HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA, HilActuatorControlsFlags, MavMessage, MavModeFlag,
};
use mavlink::error::MessageReadError;
use mavlink::{MAVLinkV2MessageRaw, MavHeader, MavlinkReader, MavlinkVersion, Message};
use model::Vector6;
use plant_sim::session::Measurement;
use plant_sim::{Plant, Scenario, Sensor, bridge};

fn config(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(rel)
}

fn controls(time_usec: u64) -> MavMessage {
    let mut c = [0.0f32; 16];
    c[..6].copy_from_slice(&[0.3, -0.2, 0.1, 0.4, -0.5, 0.2]);
    MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        controls: c,
        mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
        flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
    })
}

fn bench(c: &mut Criterion) {
    let scenario_path = config("scenarios/paper_s3.toml");
    // An endless copy of Scenario 3 (disturbance, uncertainty, fault, noise).
    let text = std::fs::read_to_string(&scenario_path)
        .unwrap()
        .replace("duration = 100.0\n", "")
        .replace("\"../", &format!("\"{}/", config("").display()));
    let endless = std::env::temp_dir().join(format!("lockstep-bench-{}.toml", std::process::id()));
    std::fs::write(&endless, text).unwrap();

    let mut group = c.benchmark_group("plant-sim lockstep");
    for (name, spin_us, client_polls) in [
        (
            "round trip over loopback TCP (one sensor period)",
            "200",
            false,
        ),
        (
            "round trip, plant-sim --spin-us 0 (blocks at once)",
            "0",
            false,
        ),
        ("round trip, client polling too", "200", true),
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_plant-sim"))
            .args([
                "--listen",
                "tcpin:127.0.0.1:0",
                "--spin-us",
                spin_us,
                "--scenario",
            ])
            .arg(&endless)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let addr = line
            .trim()
            .strip_prefix("listening on ")
            .unwrap()
            .to_string();
        let stream = TcpStream::connect(&addr).unwrap();
        stream.set_nodelay(true).unwrap();
        let mut writer = stream.try_clone().unwrap();
        let mut reader = MavlinkReader::new(stream);
        let mut seq = 0u8;
        let mut send = |w: &mut TcpStream, msg: &MavMessage| {
            w.write_all(&link::frame(1, 1, seq, msg)).unwrap();
            seq = seq.wrapping_add(1);
        };
        send(
            &mut writer,
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
        );
        let next = |r: &mut MavlinkReader<TcpStream>| loop {
            match r.read_any_message::<MavMessage>() {
                Ok((_, MavMessage::ODOMETRY(o))) => return o.time_usec,
                Ok(_) => {}
                Err(MessageReadError::Io(e)) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    std::hint::spin_loop()
                }
                Err(e) => panic!("{e}"),
            }
        };
        let mut t = next(&mut reader);
        reader.get_ref().set_nonblocking(client_polls).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                send(&mut writer, &controls(t));
                t = next(&mut reader);
            })
        });
        let _ = child.kill();
        let _ = child.wait();
    }

    let scenario = Scenario::load(&config("scenarios/paper_s3.toml")).unwrap();
    let mut plant = Plant::new(&scenario);
    let mut sensor = Sensor::new(&scenario.noise, 1);
    let thrust = Vector6::from_fn(|k, _| 100.0 * (k as f64 - 2.5));
    group.bench_function("model: RK4 over one period + noise", |b| {
        b.iter(|| {
            plant.advance(1e-3, black_box(&thrust));
            black_box(sensor.measure(&plant.state().eta))
        })
    });

    let m = Measurement {
        time_usec: 123_000,
        eta: model::Vector4::new(1.0, 2.0, 3.0, 0.4),
        sigma: model::Vector4::repeat(1e-5),
    };
    group.bench_function("encode + decode ODOMETRY and HIL_ACTUATOR_CONTROLS", |b| {
        b.iter(|| {
            let mut total = 0usize;
            for msg in [bridge::odometry(black_box(&m)), controls(black_box(5))] {
                let mut raw = MAVLinkV2MessageRaw::new();
                raw.serialize_message(header(0), &msg);
                let parsed =
                    MavMessage::parse(MavlinkVersion::V2, raw.message_id(), raw.payload()).unwrap();
                total += raw.raw_bytes().len() + parsed.message_id() as usize;
            }
            black_box(total)
        })
    });
    group.finish();
}

fn header(sequence: u8) -> MavHeader {
    MavHeader {
        system_id: 1,
        component_id: 1,
        sequence,
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
