//! What any ground station asks of a vehicle, at the wire (helpers of `inbound` and
//! `outbound`): the place and battery units, BATTERY_STATUS both ways, the standard
//! mode of a mode and back, the MAVFTP NAK.

use mavlink::dialects::common::{self as mav, MavMessage};

use super::super::io::{BatteryReading, FtpError};
use super::super::modes::FlightMode;

pub(super) fn e7(deg: f64) -> i32 {
    (deg * 1e7).round() as i32
}

pub(super) fn mm(m: f64) -> i32 {
    (m * 1e3).round() as i32
}

pub(super) fn cm_s(v: f64) -> i16 {
    (v * 100.0).round() as i16
}

/// Heading (rad) in centidegrees 0..35999.
pub(super) fn cdeg(yaw: f64) -> u16 {
    (yaw.to_degrees().rem_euclid(360.0) * 100.0).round() as u16 % 36_000
}

/// BATTERY_STATUS of a reading: the pack voltage in the first cell slot, as ArduPilot
/// reports a pack without cell monitoring, the others unused (UINT16_MAX).
pub(super) fn battery_status(b: &BatteryReading) -> MavMessage {
    let mut voltages = [u16::MAX; 10];
    voltages[0] = millivolts(b.voltage_v);
    MavMessage::BATTERY_STATUS(mav::BATTERY_STATUS_DATA {
        id: 0,
        battery_function: mav::MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
        mavtype: mav::MavBatteryType::MAV_BATTERY_TYPE_LION,
        temperature: i16::MAX,
        voltages,
        current_battery: centiamps(b.current_a),
        current_consumed: b
            .consumed_mah
            .map_or(-1, |c| c.round().clamp(0.0, 2e9) as i32),
        energy_consumed: -1,
        battery_remaining: percent(b.remaining_pct),
        // rust-mavlink's Default for a bitmask is its first flag (DEEP_DISCHARGE).
        fault_bitmask: mav::MavBatteryFault::empty(),
        ..Default::default()
    })
}

/// A voltage (V) in mV, below UINT16_MAX (the "unknown" value).
pub(super) fn millivolts(v: f64) -> u16 {
    (v * 1e3).round().clamp(0.0, 65_534.0) as u16
}

/// A current (A) in cA; -1 when not measured.
pub(super) fn centiamps(a: Option<f64>) -> i16 {
    a.map_or(-1, |a| (a * 100.0).round().clamp(0.0, 32_767.0) as i16)
}

/// Remaining charge (%); -1 when unknown.
pub(super) fn percent(r: Option<f64>) -> i8 {
    r.map_or(-1, |r| r.round().clamp(0.0, 100.0) as i8)
}

/// The MAV_STANDARD_MODE of a mode: AUTO is the standard MISSION mode, RTL the
/// standard SAFE_RECOVERY mode (5, "RTL", named RETURN_HOME in earlier MAVLink); the
/// others have no standard counterpart for a submarine (the spec's position and
/// altitude modes are defined for multicopters), so they are offered as custom modes by
/// name.
pub fn standard_mode(mode: FlightMode) -> mav::MavStandardMode {
    match mode {
        FlightMode::Auto => mav::MavStandardMode::MAV_STANDARD_MODE_MISSION,
        FlightMode::Rtl => mav::MavStandardMode::MAV_STANDARD_MODE_SAFE_RECOVERY,
        _ => mav::MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD,
    }
}

/// A MAVFTP NAK answering request `seq` of `session` with `opcode`: the header is seq
/// (u16), session, opcode, size, req_opcode, burst_complete, padding, offset (u32), then
/// the data, whose first byte is the error.
pub(super) fn ftp_nak(
    seq: u16,
    session: u8,
    opcode: u8,
    error: FtpError,
    target: (u8, u8),
) -> MavMessage {
    let mut payload = [0u8; 251];
    payload[..2].copy_from_slice(&seq.wrapping_add(1).to_le_bytes());
    payload[2] = session;
    payload[3] = 129; // NAK
    payload[4] = 1;
    payload[5] = opcode;
    payload[12] = match error {
        FtpError::FileNotFound => 10,
        FtpError::UnknownCommand => 7,
    };
    MavMessage::FILE_TRANSFER_PROTOCOL(mav::FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: target.0,
        target_component: target.1,
        payload,
    })
}

/// The mode of MAV_STANDARD_MODE `number`, if the vehicle has one.
pub fn mode_of_standard(number: u8) -> Option<FlightMode> {
    FlightMode::ALL.into_iter().find(|m| {
        let s = standard_mode(*m);
        s as u8 == number && s != mav::MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD
    })
}

/// Parses a BATTERY_STATUS from the plant: the pack voltage is the sum of the cell
/// slots in use (UINT16_MAX unused; NaN when none is, which the monitor refuses), and a
/// field the message marks unknown (-1) is `None`.
pub fn battery(b: &mav::BATTERY_STATUS_DATA) -> BatteryReading {
    let (cells, mv) = (b.voltages.iter())
        .filter(|v| **v != u16::MAX)
        .fold((0u32, 0u32), |(n, sum), v| (n + 1, sum + u32::from(*v)));
    BatteryReading {
        voltage_v: if cells == 0 {
            f64::NAN
        } else {
            f64::from(mv) * 1e-3
        },
        current_a: (b.current_battery != -1).then(|| f64::from(b.current_battery) * 0.01),
        consumed_mah: (b.current_consumed != -1).then(|| f64::from(b.current_consumed)),
        remaining_pct: (b.battery_remaining != -1).then(|| f64::from(b.battery_remaining)),
    }
}
