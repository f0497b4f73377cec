//! plant-sim's command link: a UDP socket (`--command udpin:HOST:PORT`) on which a test
//! or an operator injects faults at run time with MAV_CMD_INJECT_FAILURE (COMMAND_LONG,
//! answered by COMMAND_ACK; ACCEPTED, DENIED for a bad parameter, UNSUPPORTED for
//! another unit or type).
//!
//! Thrusters: param1 FAILURE_UNIT_SYSTEM_MOTOR (101), param2 the FAILURE_TYPE (OK
//! clears, OFF, STUCK at the present thrust, WRONG = loss of param4 of the thrust,
//! INTERMITTENT = off half of every param5 seconds), param3 the thruster (1..6, 0 =
//! all). Printed as `fault injected at t=...`.
//!
//! The odometry sensor ([`crate::glitch`]): param1 FAILURE_UNIT_SENSOR_VIO (6); param6
//! 0 = the next measurement emitted only, 1 = that one and every later one (persistent).
//! * param2 FAILURE_TYPE_GARBAGE (3): the position is off by param4 m (finite) along
//!   axis param5 (0 x, 1 y, 2 z, NED). Persistent: sets that axis's offset (the sensor
//!   moved; 0 puts it back).
//! * param2 FAILURE_TYPE_WRONG (4): `time_usec` is wrong, param5 the kind: 0 later by
//!   param4 s (> 0), 1 earlier by param4 s (> 0, saturating at 0), 2 = param4 s (>= 0;
//!   persistent: the time base restarts there and runs on monotonic), 3 = `u64::MAX`
//!   (persistent: a stuck clock). Persistent 0 and 1 shift every later stamp; a new
//!   persistent time glitch replaces the previous one.
//! * param2 FAILURE_TYPE_OK (0): clears every sensor glitch (stamps and positions back
//!   to the truth at once).
//!
//! Printed as `sensor glitch injected at t=...`. Only the emitted ODOMETRY changes: the
//! plant, its clock and the truth CSV do not. The autopilot never sees this link: on a
//! real vehicle the fault is in the water, not in a message.

use std::net::{SocketAddr, UdpSocket};

use mavlink::MavlinkReader;
use mavlink::dialects::common::{
    self as mav, FailureType, FailureUnit, MavCmd, MavMessage, MavResult,
};
use model::THRUSTERS;
use num_traits::FromPrimitive;
use tracing::{info, warn};

use crate::Error;
use crate::fault::Injection;
use crate::glitch::{SensorGlitch, TimeGlitch};
use crate::plant::Plant;
use crate::session::Session;
use link::Address;

/// A decoded MAV_CMD_INJECT_FAILURE.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Request {
    /// A thruster fault.
    Thruster(ThrusterRequest),
    /// A glitch of the emitted odometry.
    Sensor(SensorGlitch),
}

/// A decoded thruster-fault request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrusterRequest {
    /// Thruster (0-based), None = all.
    pub thruster: Option<usize>,
    /// What.
    pub injection: Injection,
}

/// Decodes MAV_CMD_INJECT_FAILURE; Err(result) for a command to refuse.
pub fn decode(c: &mav::COMMAND_LONG_DATA) -> Result<Request, MavResult> {
    if c.command != MavCmd::MAV_CMD_INJECT_FAILURE {
        return Err(MavResult::MAV_RESULT_UNSUPPORTED);
    }
    match FailureUnit::from_f32(c.param1) {
        Some(FailureUnit::FAILURE_UNIT_SYSTEM_MOTOR) => decode_thruster(c).map(Request::Thruster),
        Some(FailureUnit::FAILURE_UNIT_SENSOR_VIO) => decode_sensor(c).map(Request::Sensor),
        _ => Err(MavResult::MAV_RESULT_UNSUPPORTED),
    }
}

fn decode_sensor(c: &mav::COMMAND_LONG_DATA) -> Result<SensorGlitch, MavResult> {
    let denied = Err(MavResult::MAV_RESULT_DENIED);
    let persistent = match c.param6 {
        0.0 => false,
        1.0 => true,
        _ => return denied,
    };
    let whole = |v: f32, max: f32| v.fract() == 0.0 && (0.0..=max).contains(&v);
    match FailureType::from_f32(c.param2) {
        Some(FailureType::FAILURE_TYPE_OK) => Ok(SensorGlitch::Clear),
        Some(FailureType::FAILURE_TYPE_GARBAGE) => {
            if !(whole(c.param5, 2.0) && c.param4.is_finite()) {
                return denied;
            }
            Ok(SensorGlitch::Offset {
                axis: c.param5 as usize,
                metres: f64::from(c.param4),
                persistent,
            })
        }
        Some(FailureType::FAILURE_TYPE_WRONG) => {
            let s = c.param4;
            if !(whole(c.param5, 3.0) && s.is_finite() && s >= 0.0) {
                return denied;
            }
            // Saturates at u64::MAX us for absurd values.
            let us = (f64::from(s) * 1e6).round() as u64;
            let kind = match c.param5 as u8 {
                0 if us > 0 => TimeGlitch::Forward(us),
                1 if us > 0 => TimeGlitch::Backward(us),
                2 => TimeGlitch::At(us),
                3 => TimeGlitch::Max,
                _ => return denied,
            };
            Ok(SensorGlitch::Time { kind, persistent })
        }
        _ => Err(MavResult::MAV_RESULT_UNSUPPORTED),
    }
}

fn decode_thruster(c: &mav::COMMAND_LONG_DATA) -> Result<ThrusterRequest, MavResult> {
    let n = c.param3;
    if !(n.fract() == 0.0 && (0.0..=THRUSTERS as f32).contains(&n)) {
        return Err(MavResult::MAV_RESULT_DENIED);
    }
    let injection = match FailureType::from_f32(c.param2) {
        Some(FailureType::FAILURE_TYPE_OK) => Injection::Clear,
        Some(FailureType::FAILURE_TYPE_OFF) => Injection::Off,
        Some(FailureType::FAILURE_TYPE_STUCK) => Injection::Stuck,
        Some(FailureType::FAILURE_TYPE_WRONG) => {
            let f = if c.param4 == 0.0 { 0.5 } else { c.param4 };
            if !(0.0..=1.0).contains(&f) {
                return Err(MavResult::MAV_RESULT_DENIED);
            }
            Injection::Loss(f64::from(f))
        }
        Some(FailureType::FAILURE_TYPE_INTERMITTENT) => {
            let p = if c.param5 == 0.0 { 1.0 } else { c.param5 };
            if !(p.is_finite() && p > 0.0) {
                return Err(MavResult::MAV_RESULT_DENIED);
            }
            Injection::Intermittent(f64::from(p))
        }
        _ => return Err(MavResult::MAV_RESULT_UNSUPPORTED),
    };
    Ok(ThrusterRequest {
        thruster: (n > 0.0).then(|| n as usize - 1),
        injection,
    })
}

/// Applies a thruster request to the plant at its present time.
pub fn apply(plant: &mut Plant, r: &ThrusterRequest) {
    let t = plant.time();
    let now = plant.produced_thrust();
    if r.injection == Injection::Clear {
        plant.clear_faults(r.thruster, t);
        return;
    }
    plant.clear_faults(r.thruster, t);
    for k in (0..THRUSTERS).filter(|k| r.thruster.is_none_or(|i| i == *k)) {
        if let Some(f) = r.injection.fault(k, t, now[k]) {
            plant.inject(f);
        }
    }
}

/// The command socket.
pub struct CommandLink {
    sock: UdpSocket,
    buf: Vec<u8>,
    seq: u8,
    system_id: u8,
    component_id: u8,
}

impl CommandLink {
    /// Binds `addr`, non-blocking.
    pub fn bind(addr: SocketAddr, system_id: u8, component_id: u8) -> std::io::Result<Self> {
        let sock = UdpSocket::bind(addr)?;
        sock.set_nonblocking(true)?;
        Ok(CommandLink {
            sock,
            buf: vec![0; 65_536],
            seq: 0,
            system_id,
            component_id,
        })
    }

    /// Opens the link at `addr` (`udpin:` only) and prints `command link on ...` on
    /// stdout, like the main link's `listening on`, for whoever started us.
    pub fn open(addr: &Address, system_id: u8, component_id: u8) -> Result<Self, Error> {
        let Address::UdpIn(a) = addr else {
            return Err(Error::Io(format!(
                "{addr}: the command link must be udpin:HOST:PORT"
            )));
        };
        let io = |e: std::io::Error| Error::Io(format!("command link udpin:{a}: {e}"));
        let c = CommandLink::bind(link::resolve(a).map_err(io)?, system_id, component_id)
            .map_err(io)?;
        println!("command link on udpin:{}", c.local_addr().map_err(io)?);
        let _ = std::io::Write::flush(&mut std::io::stdout());
        Ok(c)
    }

    /// The bound address.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.sock.local_addr()
    }

    /// Handles every datagram waiting; never blocks.
    pub fn poll(&mut self, session: &mut Session) {
        while let Ok((n, from)) = self.sock.recv_from(&mut self.buf) {
            let mut r = MavlinkReader::new(&self.buf[..n]);
            let mut acks = Vec::new();
            while let Ok((_, msg)) = r.read_any_message::<MavMessage>() {
                let MavMessage::COMMAND_LONG(c) = msg else {
                    continue;
                };
                let t = session.time();
                let result = match decode(&c) {
                    // On stdout too, for whoever started us (tests read it).
                    Ok(Request::Thruster(req)) => {
                        info!(t, ?req, "fault injected");
                        println!("fault injected at t={t:.4} s: {req:?}");
                        apply(session.plant_mut(), &req);
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    Ok(Request::Sensor(g)) => {
                        info!(t, ?g, "sensor glitch injected");
                        println!("sensor glitch injected at t={t:.4} s: {g:?}");
                        session.inject_glitch(g);
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    Err(e) => {
                        warn!(command = ?c.command, "command refused on the command link");
                        e
                    }
                };
                acks.push(MavMessage::COMMAND_ACK(mav::COMMAND_ACK_DATA {
                    command: c.command,
                    result,
                    ..Default::default()
                }));
            }
            for ack in acks {
                let f = link::frame(self.system_id, self.component_id, self.seq, &ack);
                self.seq = self.seq.wrapping_add(1);
                let _ = self.sock.send_to(&f, from);
            }
            let _ = std::io::Write::flush(&mut std::io::stdout());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmd(p: [f32; 7]) -> mav::COMMAND_LONG_DATA {
        mav::COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_INJECT_FAILURE,
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            ..Default::default()
        }
    }

    #[test]
    fn inject_failure_is_decoded_and_checked() {
        let motor = 101.0;
        let injection = |p| match decode(&cmd(p)) {
            Ok(Request::Thruster(r)) => Ok(r.injection),
            other => Err(other),
        };
        assert_eq!(
            decode(&cmd([motor, 1.0, 3.0, 0.0, 0.0, 0.0, 0.0])),
            Ok(Request::Thruster(ThrusterRequest {
                thruster: Some(2),
                injection: Injection::Off
            }))
        );
        assert_eq!(
            injection([motor, 4.0, 0.0, 0.75, 0.0, 0.0, 0.0]),
            Ok(Injection::Loss(0.75))
        );
        assert_eq!(
            injection([motor, 7.0, 1.0, 0.0, 2.0, 0.0, 0.0]),
            Ok(Injection::Intermittent(2.0))
        );
        assert_eq!(
            decode(&cmd([0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0])),
            Err(MavResult::MAV_RESULT_UNSUPPORTED),
            "a gyro failure is not ours to simulate"
        );
        assert_eq!(
            decode(&cmd([motor, 1.0, 7.0, 0.0, 0.0, 0.0, 0.0])),
            Err(MavResult::MAV_RESULT_DENIED)
        );
        assert_eq!(
            decode(&cmd([motor, 4.0, 1.0, 1.5, 0.0, 0.0, 0.0])),
            Err(MavResult::MAV_RESULT_DENIED)
        );
    }

    #[test]
    fn sensor_glitches_are_decoded_and_checked() {
        let vio = 6.0;
        let sensor = |p| decode(&cmd(p));
        assert_eq!(
            sensor([vio, 3.0, 0.0, 1e3, 2.0, 0.0, 0.0]),
            Ok(Request::Sensor(SensorGlitch::Offset {
                axis: 2,
                metres: 1e3,
                persistent: false
            }))
        );
        assert_eq!(
            sensor([vio, 4.0, 0.0, 2.0, 1.0, 1.0, 0.0]),
            Ok(Request::Sensor(SensorGlitch::Time {
                kind: TimeGlitch::Backward(2_000_000),
                persistent: true
            }))
        );
        assert_eq!(
            sensor([vio, 4.0, 0.0, 0.0, 3.0, 0.0, 0.0]),
            Ok(Request::Sensor(SensorGlitch::Time {
                kind: TimeGlitch::Max,
                persistent: false
            }))
        );
        assert_eq!(
            sensor([vio, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            Ok(Request::Sensor(SensorGlitch::Clear))
        );
        let denied = Err(MavResult::MAV_RESULT_DENIED);
        for p in [
            [vio, 3.0, 0.0, 1.0, 3.0, 0.0, 0.0],      // no yaw axis
            [vio, 3.0, 0.0, f32::NAN, 0.0, 0.0, 0.0], // offset not finite
            [vio, 3.0, 0.0, 1.0, 0.0, 2.0, 0.0],      // param6 neither 0 nor 1
            [vio, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],      // a jump of nothing
            [vio, 4.0, 0.0, -1.0, 1.0, 0.0, 0.0],     // a negative jump
            [vio, 4.0, 0.0, 1.0, 4.0, 0.0, 0.0],      // no kind 4
        ] {
            assert_eq!(sensor(p), denied, "{p:?}");
        }
        assert_eq!(
            sensor([vio, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            Err(MavResult::MAV_RESULT_UNSUPPORTED),
            "an odometry that is off is not simulated"
        );
    }
}
