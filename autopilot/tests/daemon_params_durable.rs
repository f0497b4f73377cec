//! A PARAM_SET is confirmed only once its value is on disk: the core holds the
//! PARAM_VALUE until the I/O layer reports the write, and a failed write confirms
//! nothing and undoes the change (the socket test is in tests/acceptance/test_persistence.py).

use autopilot::daemon::io::{GcsInput, Out};
use autopilot::daemon::params::ParamErrorCode;

mod common;

use common::{GCS, Rig};

fn set(r: &mut Rig, id: &str, value: f32) {
    r.ap.handle_gcs(
        1,
        GCS,
        GcsInput::ParamSet {
            id: id.into(),
            value,
        },
        r.wall,
    );
}

fn outs(r: &mut Rig) -> Vec<Out> {
    std::iter::from_fn(|| r.ap.poll_transmit().map(|(_, o)| o)).collect()
}

fn value_of(outs: &[Out], id: &str) -> Option<f64> {
    outs.iter().rev().find_map(|o| match o {
        Out::ParamValue { id: i, value, .. } if i == id => Some(*value),
        _ => None,
    })
}

fn read(r: &mut Rig, id: &str) -> f64 {
    r.ap.handle_gcs(
        1,
        GCS,
        GcsInput::ParamRequestRead {
            id: Some(id.into()),
            index: -1,
        },
        r.wall,
    );
    value_of(&outs(r), id).expect("a PARAM_VALUE")
}

#[test]
fn the_answer_waits_for_the_write_and_a_burst_is_one_write_per_round_trip() {
    let mut r = Rig::new("dive.toml");
    let _ = outs(&mut r);
    set(&mut r, "REF_VEL_XY", 0.3);
    assert_eq!(
        value_of(&outs(&mut r), "REF_VEL_XY"),
        None,
        "not before the write"
    );
    assert_eq!(
        read(&mut r, "REF_VEL_XY"),
        f64::from(0.3f32),
        "in effect at once"
    );
    let first = r.ap.poll_persist().expect("a write");
    assert_eq!(first.values["REF_VEL_XY"], f64::from(0.3f32));
    // Two more sets while the first write is in flight: no second write yet.
    set(&mut r, "REF_VEL_XY", 0.4);
    set(&mut r, "WP_SPEED", 0.6);
    assert!(r.ap.poll_persist().is_none(), "one write in flight");
    r.ap.handle_persisted(first.generation, Ok(()));
    let o = outs(&mut r);
    assert_eq!(
        value_of(&o, "REF_VEL_XY"),
        Some(f64::from(0.3f32)),
        "the first set's value"
    );
    assert_eq!(value_of(&o, "WP_SPEED"), None);
    let second = r.ap.poll_persist().expect("the rest, in one write");
    assert!(second.generation > first.generation);
    assert_eq!(
        (second.values["REF_VEL_XY"], second.values["WP_SPEED"]),
        (f64::from(0.4f32), f64::from(0.6f32))
    );
    r.ap.handle_persisted(second.generation, Ok(()));
    let o = outs(&mut r);
    assert_eq!(value_of(&o, "WP_SPEED"), Some(f64::from(0.6f32)));
    assert!(r.ap.poll_persist().is_none());
}

#[test]
fn a_failed_write_confirms_nothing_and_undoes_the_change() {
    let mut r = Rig::new("dive.toml");
    let before = read(&mut r, "REF_VEL_XY");
    set(&mut r, "REF_VEL_XY", 0.3);
    let w = r.ap.poll_persist().expect("a write");
    r.ap.handle_persisted(w.generation, Err("No space left on device".into()));
    let o = outs(&mut r);
    assert!(
        o.iter().any(|o| matches!(
            o,
            Out::ParamError { id, error: ParamErrorCode::ReadOnly, target, .. }
                if id == "REF_VEL_XY" && *target == GCS
        )),
        "{o:?}"
    );
    assert_eq!(
        value_of(&o, "REF_VEL_XY"),
        Some(before),
        "the value in effect, unchanged"
    );
    assert!(o.iter().any(|o| matches!(o, Out::StatusText { text, .. }
        if text.contains("Parameters not saved (No space left on device)"))));
    assert_eq!(read(&mut r, "REF_VEL_XY"), before, "undone in memory");
    assert!(r.ap.poll_persist().is_none(), "nothing left to write");
    // The next set is written and confirmed as usual.
    set(&mut r, "REF_VEL_XY", 0.35);
    let w = r.ap.poll_persist().expect("a write");
    r.ap.handle_persisted(w.generation, Ok(()));
    assert_eq!(
        value_of(&outs(&mut r), "REF_VEL_XY"),
        Some(f64::from(0.35f32))
    );
}
