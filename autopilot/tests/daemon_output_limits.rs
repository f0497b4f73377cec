//! What a flood of requests or bad input gets back: each answered as the protocol
//! says, and the output bounded (rate limits on requests and on STATUSTEXT).

use std::time::Duration;

use autopilot::daemon::commands::AckResult;
use autopilot::daemon::io::{GcsInput, Out};
use mavlink::dialects::common::MavCmd;

mod common;

use common::commands::{said, send_now};
use common::{GCS, Rig};

#[test]
fn requests_cannot_multiply_the_output() {
    let mut r = Rig::new("dive.toml");
    r.run(0.5);
    let request = MavCmd::MAV_CMD_REQUEST_MESSAGE;
    assert_eq!(send_now(&mut r, request, &[251.0]), AckResult::Accepted);
    assert_eq!(send_now(&mut r, request, &[251.0]), AckResult::Denied);
    assert!(said(&r, "REQUEST_MESSAGE denied"), "{:?}", r.texts());
    assert_eq!(send_now(&mut r, request, &[148.0]), AckResult::Accepted);
    assert_eq!(send_now(&mut r, request, &[148.0]), AckResult::Denied);
    // NaN is not message 0 (HEARTBEAT).
    assert_eq!(send_now(&mut r, request, &[f32::NAN]), AckResult::Denied);
    assert!(!r.outs.iter().any(|o| matches!(o, Out::Heartbeat { .. })));
    r.run(0.2);
    assert_eq!(send_now(&mut r, request, &[251.0]), AckResult::Accepted);
    // The parameter list at most once a second.
    let list = |r: &mut Rig| {
        r.outs.clear();
        r.ap.handle_gcs(1, GCS, GcsInput::ParamRequestList, r.wall);
        r.drain();
        r.outs
            .iter()
            .filter(|o| matches!(o, Out::ParamValue { .. }))
            .count()
    };
    assert!(list(&mut r) > 50);
    assert_eq!(list(&mut r), 0);
    assert!(said(&r, "PARAM_REQUEST_LIST ignored"), "{:?}", r.texts());
    r.wall += Duration::from_secs(1);
    assert!(list(&mut r) > 50);
}

#[test]
fn a_flood_of_bad_commands_is_acked_one_for_one_but_texts_are_rate_limited() {
    let mut r = Rig::new("dive.toml");
    r.run(0.5);
    r.later(5.0);
    let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
    let mut texts = 0;
    for _ in 0..100 {
        assert_eq!(send_now(&mut r, arm, &[f32::NAN]), AckResult::Denied);
        texts += r.texts().len();
    }
    assert_eq!(texts, 10, "the burst of the text budget");
    r.later(1.0);
    assert_eq!(send_now(&mut r, arm, &[f32::NAN]), AckResult::Denied);
    assert!(said(&r, "90 messages suppressed"), "{:?}", r.texts());
}
