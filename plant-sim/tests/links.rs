//! The other link kinds: udpin (reply to the last sender) and tcpout (plant-sim dials
//! the autopilot).

mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, UdpSocket};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::*;
use mavlink::dialects::common::{
    HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA, HilActuatorControlsFlags, MavMessage, MavModeFlag,
};
use mavlink::{MavlinkReader, MavlinkVersion, Message};

fn frame(msg: &MavMessage) -> Vec<u8> {
    link::frame(1, 1, 0, msg)
}

fn answer(time_usec: u64) -> MavMessage {
    MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
        flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
        ..Default::default()
    })
}

#[test]
fn udpin_replies_to_the_client() {
    let path = scenario("udp", "duration = 0.2\n[noise]\nenabled = false\n");
    let mut child = Command::new(env!("CARGO_BIN_EXE_plant-sim"))
        .args(["--listen", "udpin:127.0.0.1:0", "--scenario"])
        .arg(&path)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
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
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    sock.send_to(
        &frame(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())),
        &addr,
    )
    .unwrap();
    let mut buf = [0u8; 512];
    let mut steps = 0;
    while let Ok((n, _)) = sock.recv_from(&mut buf) {
        // One datagram, one frame: payload starts after the 10-byte v2 header.
        let id = u32::from_le_bytes([buf[7], buf[8], buf[9], 0]);
        let len = buf[1] as usize;
        assert_eq!(n, 12 + len);
        let msg = MavMessage::parse(MavlinkVersion::V2, id, &buf[10..10 + len]).unwrap();
        let MavMessage::ODOMETRY(o) = msg else {
            continue;
        };
        assert_eq!(o.time_usec, steps * 1000);
        sock.send_to(&frame(&answer(o.time_usec)), &addr).unwrap();
        steps += 1;
        if steps == 200 {
            break;
        }
    }
    assert_eq!(steps, 200);
    assert!(child.wait().unwrap().success());
}

#[test]
fn tcpout_dials_the_autopilot() {
    let path = scenario("tcpout", "duration = 0.2\n[noise]\nenabled = false\n");
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let mut child = Command::new(env!("CARGO_BIN_EXE_plant-sim"))
        .args([
            "--listen",
            &format!("tcpout:127.0.0.1:{port}"),
            "--scenario",
        ])
        .arg(&path)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (mut stream, _) = listener.accept().unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let mut reader = MavlinkReader::new(stream.try_clone().unwrap());
    stream
        .write_all(&frame(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())))
        .unwrap();
    let mut steps = 0;
    while let Ok((_, msg)) = reader.read_any_message::<MavMessage>() {
        if let MavMessage::ODOMETRY(o) = msg {
            stream.write_all(&frame(&answer(o.time_usec))).unwrap();
            steps += 1;
        }
    }
    assert_eq!(steps, 200);
    assert!(child.wait().unwrap().success());
}
