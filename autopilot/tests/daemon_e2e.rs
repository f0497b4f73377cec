//! The daemon process over real loopback sockets: plant-sim (the library's server, in a
//! thread of this test) on TCP, a rust-mavlink ground station on the daemon's TCP port.
#![allow(deprecated)] // SET_MODE is what ground stations still send

use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use mavlink::dialects::common::{self as mav, MavCmd, MavMessage, MavModeFlag, MavResult};

mod process;
use process::{Daemon, Peer, config};

struct Plant {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
    port: u16,
}

impl Plant {
    fn start() -> Plant {
        let scenario = plant_sim::Scenario::load(&config("scenarios/dive.toml")).unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = std::sync::mpsc::channel();
        let s = stop.clone();
        let thread = std::thread::spawn(move || {
            let opts = plant_sim::server::Options {
                link: "tcpin:127.0.0.1:0".parse().unwrap(),
                mode: plant_sim::session::Mode::Lockstep { speed: Some(2.0) },
                seed: 1,
                truth: None,
                summary: None,
                system_id: 1,
                component_id: 197,
                spin: Duration::ZERO,
                command: None,
            };
            plant_sim::server::run(&scenario, &opts, &s, &mut |a| tx.send(a.port()).unwrap())
                .unwrap();
        });
        Plant {
            stop,
            thread: Some(thread),
            port: rx.recv().unwrap(),
        }
    }
}

impl Drop for Plant {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The custom mode of the next HEARTBEAT.
fn mode(g: &mut Peer) -> u32 {
    g.wait(3.0, |m| match m {
        MavMessage::HEARTBEAT(h) => Some(h.custom_mode),
        _ => None,
    })
    .unwrap()
}

#[test]
fn commands_are_acknowledged_as_the_spec_says() {
    let plant = Plant::start();
    let d = Daemon::start(&format!("tcpout:127.0.0.1:{}", plant.port));
    let mut g = Peer::gcs(d.gcs_port);
    assert_eq!(mode(&mut g), 19, "MANUAL at start");
    // Capabilities.
    let caps = {
        g.send(&MavMessage::COMMAND_LONG(mav::COMMAND_LONG_DATA {
            param1: 148.0,
            command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }));
        g.wait(2.0, |m| match m {
            MavMessage::AUTOPILOT_VERSION(v) => Some(v.capabilities),
            _ => None,
        })
        .expect("AUTOPILOT_VERSION")
    };
    use mav::MavProtocolCapability as C;
    for c in [
        C::MAV_PROTOCOL_CAPABILITY_MISSION_INT,
        C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        C::MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT,
        C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED,
        C::MAV_PROTOCOL_CAPABILITY_MAVLINK2,
    ] {
        assert!(caps.contains(c), "{c:?}");
    }
    // Unsupported, bad interval, another system's command (ignored).
    assert_eq!(
        g.command(MavCmd::MAV_CMD_DO_FLIGHTTERMINATION, [1.0; 7], 1),
        Some(MavResult::MAV_RESULT_UNSUPPORTED)
    );
    assert_eq!(
        g.command(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            1
        ),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    assert_eq!(
        g.command(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            7
        ),
        None
    );
    // Garbage and a frame with a broken checksum on the link do not hurt.
    g.send_raw(&[0x00, 0x13, 0x37, 0x42]);
    g.send_raw(&[0xFD, 2, 0, 0, 0, 255, 190, 0, 0, 0, 9, 9, 0xAB, 0xCD]);
    // Wait for the estimate, then modes by COMMAND_INT (NAV_LAND) and by SET_MODE.
    std::thread::sleep(Duration::from_millis(800));
    g.send(&MavMessage::COMMAND_INT(mav::COMMAND_INT_DATA {
        command: MavCmd::MAV_CMD_NAV_LAND,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    }));
    assert_eq!(
        g.wait(2.0, |m| match m {
            MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_NAV_LAND => Some(a.result),
            _ => None,
        }),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert!(
        g.wait(3.0, |m| {
            matches!(m, MavMessage::HEARTBEAT(h) if h.custom_mode == 9).then_some(())
        })
        .is_some()
    );
    g.send(&MavMessage::SET_MODE(mav::SET_MODE_DATA {
        custom_mode: 16,
        target_system: 1,
        base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    }));
    assert!(
        g.wait(3.0, |m| {
            matches!(m, MavMessage::HEARTBEAT(h) if h.custom_mode == 16).then_some(())
        })
        .is_some()
    );
    // AUTO is refused until missions exist; the mission list is the home alone.
    assert_eq!(
        g.command(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            1
        ),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    g.send(&MavMessage::MISSION_REQUEST_LIST(
        mav::MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: mav::MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ));
    assert_eq!(
        g.wait(2.0, |m| match m {
            MavMessage::MISSION_COUNT(c) => Some(c.count),
            _ => None,
        }),
        Some(1)
    );
}

#[test]
fn check_config_prints_every_problem_with_its_field() {
    let bad = std::fs::read_to_string(config("autopilot.toml"))
        .unwrap()
        .replace(
            "\"vehicle.toml\"",
            &format!("\"{}\"", config("vehicle.toml").display()),
        )
        .replace("\"frames/vectored6.toml\"", "\"nowhere.toml\"")
        .replace(
            "\"controllers.toml\"",
            &format!("\"{}\"", config("controllers.toml").display()),
        )
        .replace(
            "\"fdi.toml\"",
            &format!("\"{}\"", config("fdi.toml").display()),
        )
        .replace("rate_hz = 200.0", "rate_hz = -2.0")
        .replace("gain = 0.5", "gain = 7.0")
        .replace("controller = \"FADSC+NRESO\"", "controller = \"LQR\"")
        .replace("\"udpout:127.0.0.1:14550\"", "\"carrier-pigeon\"");
    let path = std::env::temp_dir().join(format!("bad-autopilot-{}.toml", std::process::id()));
    std::fs::write(&path, bad).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_autopilot"))
        .arg("check-config")
        .arg(&path)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for field in [
        "control.rate_hz",
        "manual.gain",
        "vehicle.frame",
        "vehicle.controller",
        "links.gcs[0]",
    ] {
        assert!(text.contains(field), "{field} missing from:\n{text}");
    }
    let ok = Command::new(env!("CARGO_BIN_EXE_autopilot"))
        .arg("check-config")
        .arg(config("autopilot.toml"))
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
}

/// A link that cannot be opened stops the daemon at start, naming the link, instead of
/// leaving it running unreachable; an address without its kind says what was expected.
#[test]
fn a_link_that_cannot_open_is_an_error_at_start() {
    let busy = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = busy.local_addr().unwrap().port();
    let state = std::env::temp_dir().join(format!("e2e-busy-{}", std::process::id()));
    for (gcs, expect) in [
        (
            format!("tcpin:127.0.0.1:{port}"),
            format!("GCS link tcpin:127.0.0.1:{port}"),
        ),
        (
            format!("127.0.0.1:{port}"),
            format!("tcpout:127.0.0.1:{port}"),
        ),
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_autopilot"))
            .args(["--plant", "tcpout:127.0.0.1:9"])
            .args(["--gcs", &gcs])
            .arg("--state-dir")
            .arg(&state)
            .env("RUST_LOG", "warn")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let end = std::time::Instant::now() + Duration::from_secs(10);
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break Some(s);
            }
            if std::time::Instant::now() > end {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert!(
            status.is_some_and(|s| !s.success()),
            "{gcs}: the daemon kept running or succeeded: {err}"
        );
        assert!(err.contains(&expect), "{gcs}: {err}");
    }
    let _ = std::fs::remove_dir_all(&state);
}
