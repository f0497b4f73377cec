//! MAVLink 2 message signing (<https://mavlink.io/en/guide/message_signing.html>): which
//! frames a link takes, which frames it signs, and the timestamps that refuse a replay.
//! Pure: the signing time is an argument and the files are [`super::signing_store`]'s.
//!
//! rust-mavlink computes the signature (`MAVLinkV2MessageRaw::calculate_signature`, the
//! first 48 bits of SHA-256 over key, header, payload, CRC, link id and timestamp). Its
//! `SigningData` is not used: it reads the system clock itself, cannot start from a
//! persisted timestamp, and takes unsigned frames all or none.
//!
//! One [`Signing`] serves every link: one key, one outgoing timestamp (strictly
//! increasing on every link), one table of incoming streams, so that a frame recorded on
//! one link is refused on another too.

use std::collections::BTreeMap;
use std::str::FromStr;
use std::sync::{Arc, Mutex, MutexGuard};

use mavlink::MAVLinkV2MessageRaw;
use mavlink::Message;
use mavlink::dialects::common::MavMessage;
use serde::{Deserialize, Serialize};

/// 2015-01-01 00:00 UTC in Unix microseconds: the signing epoch.
const EPOCH_2015_US: u64 = 1_420_070_400_000_000;

/// One minute in signing units (10 us): a stream not heard before may start this far
/// behind the vehicle's timestamp (the specification's rule).
pub const NEW_STREAM_WINDOW: u64 = 6_000_000;

/// How often the timestamps are saved (s), and so how far after the last save a frame
/// may have been accepted before an unclean stop.
pub const SAVE_INTERVAL_S: u64 = 10;

/// RADIO_STATUS: a radio modem cannot sign its own reports, so they pass unsigned.
const RADIO_STATUS: u32 = 109;
/// SETUP_SIGNING.
pub const SETUP_SIGNING: u32 = 256;

/// The signing time of a Unix time (us): 10 us units since 2015-01-01 00:00 UTC.
pub fn stamp(unix_us: u64) -> u64 {
    unix_us.saturating_sub(EPOCH_2015_US) / 10
}

/// A link's signing policy (`signing=` after its address), in force once the vehicle
/// has a key; without one no link signs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Policy {
    /// Nothing is signed; a signed frame is dropped (it cannot be verified here).
    Off,
    /// Outgoing frames are signed; incoming signed frames are verified, unsigned ones
    /// still pass (a transition, or a ground station without the key).
    Sign,
    /// Outgoing frames are signed; an incoming frame must carry a valid signature,
    /// except RADIO_STATUS (and SETUP_SIGNING on a trusted link).
    #[default]
    Require,
}

impl Policy {
    /// Its name in a link option.
    pub fn name(self) -> &'static str {
        match self {
            Policy::Off => "off",
            Policy::Sign => "sign",
            Policy::Require => "require",
        }
    }
}

impl FromStr for Policy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "off" => Ok(Policy::Off),
            "sign" => Ok(Policy::Sign),
            "require" => Ok(Policy::Require),
            _ => Err(format!("signing={s:?}: expected off, sign or require")),
        }
    }
}

/// Why an incoming frame was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// Unsigned (or MAVLink 1) on a link that requires signing.
    Unsigned,
    /// Signed, but this vehicle has no key or the link does not sign: it cannot be
    /// verified, and a frame that cannot be verified is not obeyed.
    Unverifiable,
    /// The signature does not match the key.
    BadSignature,
    /// A valid signature with a timestamp already used: not newer than its stream's
    /// last, a new stream more than a minute behind, or from before an unclean stop.
    Replayed,
    /// SETUP_SIGNING over a link not configured as trusted.
    UntrustedSetup,
}

impl Refusal {
    /// What a ground station is told.
    pub fn reason(self) -> &'static str {
        match self {
            Refusal::Unsigned => "unsigned frames refused: this link requires signing",
            Refusal::Unverifiable => "signed frames refused: this link does not sign",
            Refusal::BadSignature => "frames with a bad signature refused",
            Refusal::Replayed => "replayed signed frames refused",
            Refusal::UntrustedSetup => "SETUP_SIGNING refused: this link is not trusted",
        }
    }
}

/// What was accepted and refused since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Signed frames verified and taken.
    pub signed_accepted: u64,
    /// Unsigned frames taken (no key, `Sign` links, the allowed messages).
    pub unsigned_accepted: u64,
    /// [`Refusal::Unsigned`].
    pub unsigned_refused: u64,
    /// [`Refusal::Unverifiable`].
    pub unverifiable: u64,
    /// [`Refusal::BadSignature`].
    pub bad_signature: u64,
    /// [`Refusal::Replayed`].
    pub replayed: u64,
    /// [`Refusal::UntrustedSetup`].
    pub untrusted_setup: u64,
    /// Frames signed on their way out.
    pub signed_sent: u64,
}

impl Counters {
    fn count(&mut self, r: Refusal) {
        let c = match r {
            Refusal::Unsigned => &mut self.unsigned_refused,
            Refusal::Unverifiable => &mut self.unverifiable,
            Refusal::BadSignature => &mut self.bad_signature,
            Refusal::Replayed => &mut self.replayed,
            Refusal::UntrustedSetup => &mut self.untrusted_setup,
        };
        *c += 1;
    }
}

/// The timestamps as saved: the vehicle's own, the last of each incoming stream, and
/// whether the daemon stopped cleanly after writing them.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Persisted {
    /// The vehicle's signing timestamp (10 us since 2015).
    pub timestamp: u64,
    /// Incoming streams: `[link id, system, component, last timestamp]`.
    pub streams: Vec<[u64; 4]>,
    /// Written at a clean stop: nothing was accepted after it.
    pub clean: bool,
}

/// The signing state of the daemon.
#[derive(Debug)]
pub struct Signing {
    key: Option<[u8; 32]>,
    timestamp: u64,
    /// Frames stamped at or before this are refused (after an unclean stop, frames
    /// accepted after the last save may have been recorded).
    floor: u64,
    streams: BTreeMap<(u8, u8, u8), u64>,
    counters: Counters,
    changed: bool,
}

impl Signing {
    /// The state at start, `now` the signing time: the key (if any) and the saved
    /// timestamps. After an unclean stop every frame stamped up to
    /// [`SAVE_INTERVAL_S`] after the last save is refused.
    pub fn new(key: Option<[u8; 32]>, saved: &Persisted, now: u64) -> Self {
        let floor = if saved.clean || saved.timestamp == 0 {
            0
        } else {
            saved.timestamp + SAVE_INTERVAL_S * 100_000
        };
        let streams = saved
            .streams
            .iter()
            .filter(|s| s[0] <= 255 && s[1] <= 255 && s[2] <= 255)
            .map(|s| ((s[0] as u8, s[1] as u8, s[2] as u8), s[3]))
            .collect();
        Signing {
            key,
            timestamp: now.max(saved.timestamp).max(floor),
            floor,
            streams,
            counters: Counters::default(),
            changed: true,
        }
    }

    /// Whether the vehicle has a key (signing is in force).
    pub fn has_key(&self) -> bool {
        self.key.is_some()
    }

    /// Counts so far.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Checks one incoming frame (as received, MAVLink 1 or 2) on a link of `policy`.
    pub fn verify(
        &mut self,
        frame: &[u8],
        policy: Policy,
        trusted: bool,
        now: u64,
    ) -> Result<(), Refusal> {
        let r = self.check(frame, policy, trusted, now);
        match r {
            Ok(true) => self.counters.signed_accepted += 1,
            Ok(false) => self.counters.unsigned_accepted += 1,
            Err(why) => self.counters.count(why),
        }
        r.map(|_| ())
    }

    /// `Ok(signed)` or why not.
    fn check(
        &mut self,
        frame: &[u8],
        policy: Policy,
        trusted: bool,
        now: u64,
    ) -> Result<bool, Refusal> {
        let raw = v2(frame);
        let id = raw.as_ref().map_or(0, |r| r.message_id());
        if id == SETUP_SIGNING && !trusted {
            return Err(Refusal::UntrustedSetup);
        }
        let Some(raw) = raw.filter(|r| r.incompatibility_flags() & SIGNED != 0) else {
            let allowed = id == RADIO_STATUS || (id == SETUP_SIGNING && trusted);
            return match (self.key.is_some(), policy) {
                (true, Policy::Require) if !allowed => Err(Refusal::Unsigned),
                _ => Ok(false),
            };
        };
        let key = match (&self.key, policy) {
            (Some(k), Policy::Sign | Policy::Require) => k,
            _ => return Err(Refusal::Unverifiable),
        };
        let mut sig = [0u8; 6];
        raw.calculate_signature(key, &mut sig);
        if sig != raw.signature_value() {
            return Err(Refusal::BadSignature);
        }
        let ts = raw.signature_timestamp();
        let stream = (
            raw.signature_link_id(),
            raw.system_id() as u8,
            raw.component_id(),
        );
        let fresh = match self.streams.get(&stream) {
            Some(last) => ts > *last,
            None => ts + NEW_STREAM_WINDOW >= self.timestamp.max(now),
        };
        if !fresh || ts <= self.floor {
            return Err(Refusal::Replayed);
        }
        self.streams.insert(stream, ts);
        self.timestamp = self.timestamp.max(ts);
        self.changed = true;
        Ok(true)
    }

    /// The frame to send on a link of `policy` with signature link id `link_id`: `None`
    /// to send `frame` as it is (no key, the link does not sign, or not MAVLink 2).
    pub fn sign(&mut self, frame: &[u8], link_id: u8, policy: Policy, now: u64) -> Option<Vec<u8>> {
        let key = self.key.filter(|_| policy != Policy::Off)?;
        let mut raw = v2(frame)?;
        // Our own frames carry no flags; one already signed (or with a flag this
        // header layout does not know) is sent as it is.
        if raw.incompatibility_flags() != 0 {
            return None;
        }
        *raw.incompatibility_flags_mut() |= SIGNED;
        // The CRC covers the header, flags included.
        let n = 10 + usize::from(raw.payload_length());
        let crc = mavlink::calculate_crc(
            &raw.as_slice()[1..n],
            MavMessage::extra_crc(raw.message_id()),
        );
        raw.as_mut_slice()[n..n + 2].copy_from_slice(&crc.to_le_bytes());
        self.timestamp = (self.timestamp + 1).max(now);
        self.changed = true;
        *raw.signature_link_id_mut() = link_id;
        raw.signature_timestamp_bytes_mut()
            .copy_from_slice(&self.timestamp.to_le_bytes()[..6]);
        let mut sig = [0u8; 6];
        raw.calculate_signature(&key, &mut sig);
        raw.signature_value_mut().copy_from_slice(&sig);
        self.counters.signed_sent += 1;
        Some(raw.raw_bytes().to_vec())
    }

    /// A new key (None: signing off), from SETUP_SIGNING once it is on disk; the
    /// vehicle's timestamp moves up to `initial` if that is later.
    pub fn set_key(&mut self, key: Option<[u8; 32]>, initial: u64) {
        self.key = key;
        self.timestamp = self.timestamp.max(initial);
        self.changed = true;
    }

    /// The timestamps to save, when they changed since the last call (streams a minute
    /// behind are left out: the new-stream rule refuses their frames anyway).
    pub fn take_persisted(&mut self, clean: bool) -> Option<Persisted> {
        if !std::mem::take(&mut self.changed) && !clean {
            return None;
        }
        let horizon = self.timestamp.saturating_sub(NEW_STREAM_WINDOW);
        let streams = self
            .streams
            .iter()
            .filter(|(_, ts)| **ts >= horizon)
            .map(|((l, s, c), ts)| [u64::from(*l), u64::from(*s), u64::from(*c), *ts])
            .collect();
        Some(Persisted {
            timestamp: self.timestamp,
            streams,
            clean,
        })
    }
}

const SIGNED: u8 = 0x01;

/// A MAVLink 2 frame as rust-mavlink's raw type (None: MAVLink 1, or not a frame).
fn v2(frame: &[u8]) -> Option<MAVLinkV2MessageRaw> {
    if frame.first() != Some(&0xFD) || frame.len() > mavlink::consts::MAX_FRAME_SIZE {
        return None;
    }
    let mut buf = [0u8; mavlink::consts::MAX_FRAME_SIZE];
    buf[..frame.len()].copy_from_slice(frame);
    Some(MAVLinkV2MessageRaw::from_bytes_unparsed(buf))
}

/// The signing state shared by the link tasks (each locks it for one frame).
#[derive(Debug, Clone)]
pub struct Shared(Arc<Mutex<Signing>>);

impl Shared {
    /// Shares `s`.
    pub fn new(s: Signing) -> Self {
        Shared(Arc::new(Mutex::new(s)))
    }

    /// The state (a link task that panicked holding it leaves it as it was).
    pub fn lock(&self) -> MutexGuard<'_, Signing> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

#[cfg(test)]
#[path = "signing_tests.rs"]
mod tests;
