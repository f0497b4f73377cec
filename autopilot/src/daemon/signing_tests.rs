use mavlink::dialects::common as mav;
use mavlink::{MavHeader, SigningConfig, SigningData};

use super::*;

const KEY: [u8; 32] = [7; 32];

fn arm() -> MavMessage {
    MavMessage::COMMAND_LONG(mav::COMMAND_LONG_DATA {
        command: mav::MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        param1: 1.0,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })
}

fn unsigned(msg: &MavMessage) -> Vec<u8> {
    link::frame(255, 190, 0, msg)
}

/// A frame signed by rust-mavlink's own implementation (as a ground station would).
fn theirs(key: [u8; 32], link_id: u8, msg: &MavMessage) -> Vec<u8> {
    let data = SigningData::from_config(SigningConfig::new(key, link_id, true, false));
    let mut out = Vec::new();
    let header = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };
    mavlink::write_v2_msg_signed(&mut out, header, msg, Some(&data)).unwrap();
    out
}

fn keyed() -> Signing {
    Signing::new(Some(KEY), &Persisted::default(), now())
}

#[test]
fn a_frame_signed_by_rust_mavlink_is_taken_once() {
    let mut s = keyed();
    let f = theirs(KEY, 3, &arm());
    assert_eq!(s.verify(&f, Policy::Require, false, now()), Ok(()));
    assert_eq!(
        s.verify(&f, Policy::Require, false, now()),
        Err(Refusal::Replayed)
    );
    // The same frame on another link is the same stream: refused there too.
    assert_eq!(
        s.verify(&f, Policy::Sign, false, now()),
        Err(Refusal::Replayed)
    );
    let c = s.counters();
    assert_eq!((c.signed_accepted, c.replayed), (1, 2));
}

#[test]
fn our_signature_verifies_with_rust_mavlink() {
    let mut s = keyed();
    let f = s
        .sign(&unsigned(&arm()), 4, Policy::Require, now())
        .unwrap();
    assert_eq!(f.len(), unsigned(&arm()).len() + 13);
    let data = SigningData::from_config(SigningConfig::new(KEY, 0, false, false));
    let mut r = mavlink::MavlinkReader::new(&f[..]);
    let raw = match r.read_any_raw_message::<MavMessage>().unwrap() {
        mavlink::MAVLinkMessageRaw::V2(raw) => raw,
        mavlink::MAVLinkMessageRaw::V1(_) => panic!("MAVLink 1"),
    };
    assert!(raw.has_valid_crc::<MavMessage>());
    assert!(data.verify_signature(&raw));
    assert_eq!(raw.signature_link_id(), 4);
    // And with ours, on the way back in.
    let mut other = keyed();
    assert_eq!(other.verify(&f, Policy::Require, false, now()), Ok(()));
    // Timestamps strictly increase, whatever the clock says.
    let g = s.sign(&unsigned(&arm()), 4, Policy::Require, 0).unwrap();
    assert!(v2(&g).unwrap().signature_timestamp() > raw.signature_timestamp());
}

#[test]
fn wrong_key_unsigned_and_unverifiable_are_refused() {
    let mut s = keyed();
    let forged = theirs([8; 32], 0, &arm());
    assert_eq!(
        s.verify(&forged, Policy::Require, false, now()),
        Err(Refusal::BadSignature)
    );
    let plain = unsigned(&arm());
    assert_eq!(
        s.verify(&plain, Policy::Require, false, now()),
        Err(Refusal::Unsigned)
    );
    // A `sign` link takes unsigned frames, still verifies signed ones.
    assert_eq!(s.verify(&plain, Policy::Sign, false, now()), Ok(()));
    assert_eq!(
        s.verify(&forged, Policy::Sign, false, now()),
        Err(Refusal::BadSignature)
    );
    // A link that does not sign drops signed frames, valid or not.
    let good = theirs(KEY, 0, &arm());
    assert_eq!(
        s.verify(&good, Policy::Off, false, now()),
        Err(Refusal::Unverifiable)
    );
    // So does a vehicle without a key, on any link.
    let mut none = Signing::new(None, &Persisted::default(), now());
    assert_eq!(
        none.verify(&good, Policy::Require, false, now()),
        Err(Refusal::Unverifiable)
    );
    assert_eq!(none.verify(&plain, Policy::Require, false, now()), Ok(()));
    assert_eq!(none.sign(&plain, 0, Policy::Require, now()), None);
    // A flipped bit of the signature itself.
    let mut bent = theirs(KEY, 0, &arm());
    *bent.last_mut().unwrap() ^= 1;
    assert_eq!(
        keyed().verify(&bent, Policy::Require, false, now()),
        Err(Refusal::BadSignature)
    );
}

#[test]
fn radio_status_passes_unsigned_and_setup_signing_only_on_trusted_links() {
    let mut s = keyed();
    let radio = unsigned(&MavMessage::RADIO_STATUS(Default::default()));
    assert_eq!(s.verify(&radio, Policy::Require, false, now()), Ok(()));
    let setup = unsigned(&MavMessage::SETUP_SIGNING(Default::default()));
    assert_eq!(
        s.verify(&setup, Policy::Require, false, now()),
        Err(Refusal::UntrustedSetup)
    );
    assert_eq!(
        s.verify(&setup, Policy::Off, false, now()),
        Err(Refusal::UntrustedSetup)
    );
    assert_eq!(s.verify(&setup, Policy::Require, true, now()), Ok(()));
    // Signed with the key, still not over an untrusted link.
    let signed_setup = theirs(KEY, 0, &MavMessage::SETUP_SIGNING(Default::default()));
    assert_eq!(
        s.verify(&signed_setup, Policy::Require, false, now()),
        Err(Refusal::UntrustedSetup)
    );
}

#[test]
fn a_new_stream_more_than_a_minute_old_is_a_replay() {
    let mut s = keyed();
    // rust-mavlink stamps with the clock of this machine; a vehicle a minute and a bit
    // ahead of it sees a stale new stream.
    let ahead = stamp(unix_now()) + NEW_STREAM_WINDOW + 100_000;
    let f = theirs(KEY, 0, &arm());
    assert_eq!(
        s.verify(&f, Policy::Require, false, ahead),
        Err(Refusal::Replayed)
    );
    assert_eq!(
        keyed().verify(&f, Policy::Require, false, stamp(unix_now())),
        Ok(())
    );
}

#[test]
fn timestamps_survive_a_restart_and_an_unclean_one_refuses_the_gap() {
    let now = now();
    let mut s = Signing::new(Some(KEY), &Persisted::default(), now);
    let first = theirs(KEY, 0, &arm());
    assert_eq!(s.verify(&first, Policy::Require, false, now), Ok(()));
    let saved = s.take_persisted(true).unwrap();
    assert_eq!(saved.streams.len(), 1);
    assert!(s.take_persisted(false).is_none(), "nothing changed");
    // A clean restart remembers the stream: the recorded frame is a replay.
    let mut clean = Signing::new(Some(KEY), &saved, now);
    assert_eq!(
        clean.verify(&first, Policy::Require, false, now),
        Err(Refusal::Replayed)
    );
    // rust-mavlink stamps with the clock (10 us units): a later frame, a later stamp.
    std::thread::sleep(std::time::Duration::from_millis(1));
    let later = theirs(KEY, 0, &arm());
    assert_eq!(clean.verify(&later, Policy::Require, false, now), Ok(()));
    // After an unclean stop, frames stamped up to SAVE_INTERVAL_S after the save are
    // refused: they may have been taken (and recorded) after it.
    let unclean = Persisted {
        clean: false,
        ..saved.clone()
    };
    let mut after_crash = Signing::new(Some(KEY), &unclean, now);
    let recorded = theirs(KEY, 1, &arm());
    assert_eq!(
        after_crash.verify(&recorded, Policy::Require, false, now),
        Err(Refusal::Replayed)
    );
    assert!(after_crash.timestamp > saved.timestamp + SAVE_INTERVAL_S * 99_000);
    // The saved form round-trips through JSON and refuses unknown fields.
    let json = serde_json::to_string(&saved).unwrap();
    assert_eq!(serde_json::from_str::<Persisted>(&json).unwrap(), saved);
    assert!(
        serde_json::from_str::<Persisted>(r#"{"timestamp":1,"streams":[],"clean":true,"x":1}"#)
            .is_err()
    );
}

#[test]
fn a_key_set_later_turns_signing_on_and_a_none_key_off() {
    let t = now();
    let mut s = Signing::new(None, &Persisted::default(), t);
    assert!(!s.has_key());
    s.set_key(Some(KEY), t + 500);
    assert!(s.has_key());
    let f = s.sign(&unsigned(&arm()), 0, Policy::Sign, t).unwrap();
    assert!(v2(&f).unwrap().signature_timestamp() > t + 500);
    assert_eq!(s.sign(&unsigned(&arm()), 0, Policy::Off, now()), None);
    s.set_key(None, 0);
    assert_eq!(s.sign(&unsigned(&arm()), 0, Policy::Require, now()), None);
}

#[test]
fn policies_parse_by_name() {
    for p in [Policy::Off, Policy::Sign, Policy::Require] {
        assert_eq!(p.name().parse::<Policy>(), Ok(p));
    }
    assert!(
        "on".parse::<Policy>()
            .unwrap_err()
            .contains("off, sign or require")
    );
}

/// The signing time now (rust-mavlink's frames are stamped with it).
fn now() -> u64 {
    stamp(unix_now())
}

fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_micros() as u64
}

proptest::proptest! {
    /// A signed frame with any one bit flipped (header, payload, CRC, link id,
    /// timestamp or signature) never passes; any bytes at all never panic.
    #[test]
    fn a_flipped_bit_never_passes(bit in 0usize..(8 * 60), junk in proptest::collection::vec(0u8..=255, 0..300)) {
        let mut s = keyed();
        let mut f = theirs(KEY, 2, &arm());
        let bit = bit % (8 * f.len());
        f[bit / 8] ^= 1 << (bit % 8);
        // A flip of the incompatibility flags' signed bit makes it an unsigned frame.
        proptest::prop_assert!(s.verify(&f, Policy::Require, false, now()).is_err());
        let _ = s.verify(&junk, Policy::Require, true, now());
        let _ = s.sign(&junk, 0, Policy::Require, now());
    }
}
