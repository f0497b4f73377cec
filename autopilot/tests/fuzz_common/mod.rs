//! Shared by the fuzz tests (`fuzz_gcs.rs`, `fuzz_measurements.rs`): an [`Autopilot`]
//! fed a steady, plausible pose at 1 kHz (lockstep, wall clock = vehicle clock), the
//! wire layer as the daemon's links run it, and the invariants checked after every input.
#![allow(dead_code)] // each test file uses part of it

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::{Actuation, Dest, GcsInput, Measurement, Out};
use autopilot::daemon::links::{self, Inbound};
use autopilot::daemon::modes::FlightMode;
use autopilot::daemon::wire::{inbound, outbound};
use autopilot::daemon::{Autopilot, AutopilotConfig, DaemonConfig};
use mavlink::Message;
use mavlink::dialects::common::MavMessage;
use proptest::test_runner::TestCaseError;

/// Our system and component ids (config/autopilot.toml).
pub const SYS: u8 = 1;
pub const COMP: u8 = 1;
/// The ground station most inputs come from.
pub const GCS: (u8, u8) = (255, 190);
/// Where the vehicle sits: x, y, z (m, NED) and yaw (rad).
pub const POSE: [f64; 4] = [2.0, -1.0, 3.0, 0.5];
/// Vehicle time of the first measurement (us): not 0, so that a stamp of 0 is a jump.
pub const T0_US: u64 = 10_000_000;

/// `name` from the environment, or `default` (the CI-sized count).
pub fn count(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.replace('_', "").parse().ok())
        .unwrap_or(default)
}

/// The shipped configuration, loaded once.
pub fn config() -> &'static DaemonConfig {
    static CFG: OnceLock<DaemonConfig> = OnceLock::new();
    CFG.get_or_init(|| {
        let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config");
        AutopilotConfig::load(&dir.join("autopilot.toml")).expect("shipped configuration")
    })
}

/// The steady pose of measurement k, with a deterministic sensor-like wobble of at most
/// 0.5 mm (0.5 mrad).
pub fn steady(k: u64) -> Measurement {
    let wobble = |axis: u64| {
        let h = (k.wrapping_mul(6364136223846793005) ^ (axis * 0x9E37_79B9)).rotate_left(17);
        ((h % 1001) as f64 / 1000.0 - 0.5) * 1e-3
    };
    Measurement {
        time_usec: T0_US + k * 1000,
        pos: [
            POSE[0] + wobble(1),
            POSE[1] + wobble(2),
            POSE[2] + wobble(3),
        ],
        yaw: POSE[3] + wobble(4),
    }
}

/// How a case starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// No measurement yet, disarmed, MANUAL.
    Fresh,
    /// Estimate converged, disarmed, MANUAL.
    Disarmed,
    /// Converged, armed in this mode.
    Armed(FlightMode),
}

/// The autopilot under test and its clocks.
pub struct Sim {
    pub ap: Autopilot,
    /// Steady measurements delivered so far (the plant's clock, 1 ms each).
    pub k: u64,
    /// Wall clock (advances 1 ms per measurement, and with explicit waits).
    pub wall: Duration,
    /// Wall time of the latest measurement.
    pub last_meas: Duration,
    /// Outputs polled so far.
    pub outputs: u64,
    /// Actuations returned so far.
    pub actuations: u64,
    /// A ground station sends its HEARTBEAT every second of wall time (as QGC does).
    pub gcs_alive: bool,
    next_heartbeat: Duration,
    /// Heading of the steady pose (rad); measured yaw is wrapped to (-pi, pi] as a
    /// quaternion decodes it.
    pub yaw0: f64,
}

impl Sim {
    /// A fresh autopilot.
    pub fn fresh() -> Sim {
        Sim {
            ap: Autopilot::new(config(), Duration::ZERO),
            k: 0,
            wall: Duration::ZERO,
            last_meas: Duration::ZERO,
            outputs: 0,
            actuations: 0,
            gcs_alive: true,
            next_heartbeat: Duration::ZERO,
            yaw0: POSE[3],
        }
    }

    /// An autopilot in state `start`: steady measurements until the pre-arm check passes,
    /// then armed (with the checks) and switched to the mode.
    pub fn start(start: Start) -> Result<Sim, TestCaseError> {
        Sim::start_at(start, POSE[3])
    }

    /// [`Sim::start`] with the vehicle heading `yaw0`.
    pub fn start_at(start: Start, yaw0: f64) -> Result<Sim, TestCaseError> {
        let mut s = Sim::fresh();
        s.yaw0 = yaw0;
        if start == Start::Fresh {
            return Ok(s);
        }
        while !s.ap.estimate_converged() {
            s.steady(1)?;
            if s.k > 5000 {
                return Err(TestCaseError::fail("estimate never converged"));
            }
        }
        if let Start::Armed(mode) = start {
            s.ap.arm(false, s.wall)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            s.ap.set_mode(mode.custom_mode())
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            s.steady(50)?;
            s.drain()?;
            if !s.ap.is_armed() || s.ap.mode() != mode {
                return Err(TestCaseError::fail(format!("setup: {:?}", s.ap.mode())));
            }
        }
        Ok(s)
    }

    /// n steady measurements, 1 ms apart.
    pub fn steady(&mut self, n: u64) -> Result<(), TestCaseError> {
        for _ in 0..n {
            let m = self.next();
            self.measure(&m)?;
        }
        Ok(())
    }

    /// The next steady measurement (the plant's clock advances 1 ms).
    pub fn next(&mut self) -> Measurement {
        let mut m = steady(self.k);
        m.yaw = model::wrap_angle(m.yaw - POSE[3] + self.yaw0);
        self.k += 1;
        m
    }

    /// One measurement into the core (wall clock +1 ms), its actuation checked, then the
    /// timers and the outputs, as the daemon's loop runs them.
    pub fn measure(&mut self, m: &Measurement) -> Result<Option<Actuation>, TestCaseError> {
        self.wall += Duration::from_millis(1);
        self.last_meas = self.wall;
        let act = self.ap.handle_measurement(m, self.wall);
        if let Some(a) = &act {
            check_actuation(a)?;
            self.actuations += 1;
        }
        self.timers()?;
        Ok(act)
    }

    /// An ODOMETRY through the wire layer's check, then (when accepted) the core, as
    /// `run.rs` does it.
    pub fn odometry(
        &mut self,
        o: &mavlink::dialects::common::ODOMETRY_DATA,
    ) -> Result<Option<Actuation>, TestCaseError> {
        match inbound::measurement(o) {
            Ok(m) => {
                let finite = m.pos.iter().all(|v| v.is_finite()) && m.yaw.is_finite();
                if !finite {
                    return Err(TestCaseError::fail(format!(
                        "inbound::measurement accepted a non-finite pose: {m:?}"
                    )));
                }
                self.measure(&m)
            }
            Err(e) => {
                // As run.rs: the refusal is counted and answered (lockstep), and is not a
                // measurement for the plant-link timeout.
                self.wall += Duration::from_millis(1);
                let act = self.ap.handle_bad_measurement(e, o.time_usec);
                if let Some(a) = &act {
                    check_actuation(a)?;
                    self.actuations += 1;
                }
                self.timers()?;
                Ok(act)
            }
        }
    }

    /// Waits `d` of wall time without a measurement (at most until 0.2 s after the last
    /// one, below the plant-link timeout), then runs the timers.
    pub fn wait(&mut self, d: Duration) -> Result<(), TestCaseError> {
        self.wall = (self.wall + d).min(self.last_meas + Duration::from_millis(200));
        self.timers()
    }

    /// handle_timeout when a deadline has passed, then the outputs.
    pub fn timers(&mut self) -> Result<(), TestCaseError> {
        if self.gcs_alive && self.wall >= self.next_heartbeat {
            self.next_heartbeat = self.wall + Duration::from_secs(1);
            self.ap
                .handle_gcs(1, GCS, GcsInput::Heartbeat { gcs: true }, self.wall);
        }
        if self.ap.poll_timeout().is_some_and(|d| d <= self.wall) {
            self.ap.handle_timeout(self.wall);
        }
        self.drain().map(|_| ())
    }

    /// Every queued output, each checked encodable.
    pub fn drain(&mut self) -> Result<Vec<(Dest, Out)>, TestCaseError> {
        let mut v = Vec::new();
        while let Some((dest, out)) = self.ap.poll_transmit() {
            check_encodable(&out)?;
            self.outputs += 1;
            v.push((dest, out));
        }
        Ok(v)
    }

    /// Bytes from ground-station link 1 (a datagram), decoded as the daemon's UDP link
    /// does; each decoded message for us goes to the core. Returns the inputs delivered
    /// and their outputs.
    pub fn datagram(
        &mut self,
        bytes: &[u8],
        deliver: &mut dyn FnMut(&GcsInput) -> bool,
    ) -> Result<Vec<Delivered>, TestCaseError> {
        let mut events = Vec::new();
        links::datagram_frames(bytes, 1, |_| Ok(()), &mut events);
        let mut done = Vec::new();
        for e in events {
            let Inbound::Frame { header, msg, .. } = e else {
                continue;
            };
            let source = (header.system_id as u8, header.component_id);
            let Some(input) = inbound::decode(&msg, SYS, COMP) else {
                continue;
            };
            if !deliver(&input) {
                continue;
            }
            let before = (self.ap.mode(), self.ap.is_armed());
            self.ap.handle_gcs(1, source, input.clone(), self.wall);
            let outs = self.drain()?;
            let persisted = self.ap.poll_persist().is_some();
            done.push(Delivered {
                input,
                source,
                before,
                after: (self.ap.mode(), self.ap.is_armed()),
                outs,
                persisted,
            });
        }
        Ok(done)
    }
}

/// What the fuzz reached, for the summary line: messages delivered to the core, commands
/// accepted, commands refused, mode or arming changes, parameters persisted.
pub static COVERAGE: [AtomicU64; 5] = [const { AtomicU64::new(0) }; 5];

/// The coverage counters as text.
pub fn coverage() -> String {
    let c = COVERAGE.each_ref().map(|a| a.load(Ordering::Relaxed));
    format!(
        "{} delivered, {} commands accepted, {} refused, {} state changes, {} parameter sets",
        c[0], c[1], c[2], c[3], c[4]
    )
}

/// One message delivered to the core, with what it did.
#[derive(Debug)]
pub struct Delivered {
    pub input: GcsInput,
    pub source: (u8, u8),
    pub before: (FlightMode, bool),
    pub after: (FlightMode, bool),
    pub outs: Vec<(Dest, Out)>,
    pub persisted: bool,
}

/// Inputs that may legitimately change the vehicle's mode, arming, reference or
/// settings; the rest (heartbeats, parameter reads, anything else) must not.
pub fn commanding(input: &GcsInput) -> bool {
    !matches!(
        input,
        GcsInput::Heartbeat { .. }
            | GcsInput::ParamRequestList
            | GcsInput::ParamRequestRead { .. }
            | GcsInput::Other(_)
    )
}

/// Every thruster command finite and within [-1, 1].
pub fn check_actuation(a: &Actuation) -> Result<(), TestCaseError> {
    if a.commands.iter().all(|c| c.is_finite() && c.abs() <= 1.0) {
        Ok(())
    } else {
        Err(TestCaseError::fail(format!(
            "actuation out of range: {a:?}"
        )))
    }
}

/// One MAVLink 2 frame of `msg` from `source`.
pub fn frame(source: (u8, u8), seq: u8, msg: &MavMessage) -> Vec<u8> {
    link::frame(source.0, source.1, seq, msg)
}

/// An output encodes to frames that decode back to the same bytes (what a ground station
/// receives is what was meant, NaN included).
pub fn check_encodable(out: &Out) -> Result<(), TestCaseError> {
    for msg in outbound::encode(out) {
        let f = frame((SYS, COMP), 7, &msg);
        let mut events = Vec::new();
        links::datagram_frames(&f, 0, |_| Ok(()), &mut events);
        let back = match events.as_slice() {
            [Inbound::Frame { msg: back, .. }] => back,
            _ => {
                return Err(TestCaseError::fail(format!(
                    "output {out:?} did not decode as one frame ({} events)",
                    events.len()
                )));
            }
        };
        if back.message_id() != msg.message_id() || frame((SYS, COMP), 7, back) != f {
            return Err(TestCaseError::fail(format!(
                "output {out:?} changed on the wire: {back:?}"
            )));
        }
    }
    Ok(())
}

/// The invariants of one delivered ground-station input: a refused command (a
/// COMMAND_ACK other than ACCEPTED) leaves mode and arming unchanged; a non-commanding
/// input changes neither and persists nothing; only an accepted PARAM_SET persists.
pub fn check_delivered(d: &Delivered) -> Result<(), TestCaseError> {
    let refused = d.outs.iter().any(
        |(_, o)| matches!(o, Out::CommandAck { result, .. } if *result != AckResult::Accepted),
    );
    let accepted = d.outs.iter().any(
        |(_, o)| matches!(o, Out::CommandAck { result, .. } if *result == AckResult::Accepted),
    );
    for (i, on) in [true, accepted, refused, d.before != d.after, d.persisted]
        .into_iter()
        .enumerate()
    {
        COVERAGE[i].fetch_add(u64::from(on), Ordering::Relaxed);
    }
    if refused && d.before != d.after {
        return Err(TestCaseError::fail(format!(
            "a refused command changed the state {:?} -> {:?}: {:?}",
            d.before, d.after, d.input
        )));
    }
    if !commanding(&d.input) && d.before != d.after {
        return Err(TestCaseError::fail(format!(
            "{:?} changed the state {:?} -> {:?}",
            d.input, d.before, d.after
        )));
    }
    if d.persisted && !matches!(d.input, GcsInput::ParamSet { .. }) {
        return Err(TestCaseError::fail(format!(
            "{:?} persisted parameters",
            d.input
        )));
    }
    for (_, o) in &d.outs {
        if let Out::CommandAck { target, .. } = o {
            if *target != d.source {
                return Err(TestCaseError::fail(format!(
                    "COMMAND_ACK to {target:?}, the command came from {:?}",
                    d.source
                )));
            }
        }
    }
    Ok(())
}

/// Largest position (m) or yaw (rad) difference between two poses on the channels `on`
/// (infinite when one is not finite).
pub fn distance(a: &model::Vector4, b: &model::Vector4, on: [bool; 4]) -> f64 {
    (0..4)
        .filter(|&i| on[i])
        .map(|i| {
            let d = if i == 3 {
                model::wrap_angle(a[i] - b[i]).abs()
            } else {
                (a[i] - b[i]).abs()
            };
            if d.is_nan() { f64::INFINITY } else { d }
        })
        .fold(0.0, f64::max)
}
