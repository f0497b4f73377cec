//! What the stored mission is kept from, in the daemon's core: a write that fails (the
//! upload is not accepted), and a parameter or origin change that would make it fail
//! its check and be dropped at the next start (the socket tests are in
//! `tests/acceptance/test_persistence.py`).

use autopilot::daemon::io::{GcsInput, Out};
use mission::Origin;
use mission::items::MissionResult;

mod common;

use common::Rig;
use common::missions::{ORIGIN, download_wire, survey, upload};

#[test]
fn an_upload_that_cannot_be_written_is_not_accepted_and_the_stored_mission_stays() {
    let mut r = Rig::new("dive.toml");
    let items = survey();
    assert_eq!(upload(&mut r, &items[..2]), MissionResult::Accepted);
    r.write_fails = Some("Read-only file system".into());
    r.outs.clear();
    assert_eq!(
        upload(&mut r, &items),
        MissionResult::Error,
        "never ACCEPTED"
    );
    assert!(
        r.texts()
            .iter()
            .any(|t| t.contains("Mission not saved (Read-only file system)")),
        "{:?}",
        r.texts()
    );
    assert_eq!(r.ap.mission().items, items[..2], "the stored one kept");
    assert_eq!(download_wire(&mut r).len(), 3, "home and the two kept");
    r.write_fails = None;
    assert_eq!(upload(&mut r, &items), MissionResult::Accepted);
    assert_eq!(r.ap.mission().items, items);
}

#[test]
fn a_parameter_that_would_invalidate_the_stored_mission_is_refused() {
    let mut r = Rig::new("dive.toml");
    let items = survey();
    let deepest = items
        .iter()
        .map(|i| i.local_position(ORIGIN).unwrap()[2])
        .fold(0.0, f64::max);
    assert!(deepest > 1.0, "the survey dives: {deepest}");
    assert_eq!(upload(&mut r, &items), MissionResult::Accepted);
    for id in ["MIS_MAX_DEPTH", "DEPTH_MAX"] {
        r.outs.clear();
        r.gcs(GcsInput::ParamSet {
            id: id.into(),
            value: 1.0,
        });
        let answer = r.outs.iter().find_map(|o| match o {
            Out::ParamValue { id: i, value, .. } if i == id => Some(*value),
            _ => None,
        });
        assert!(
            answer.is_some_and(|v| v > deepest),
            "{id}: unchanged, {answer:?}"
        );
        assert!(
            r.texts().iter().any(|t| t.contains(id)
                && t.contains("of the stored mission would be")
                && t.contains("clear or change the mission first")),
            "{:?}",
            r.texts()
        );
    }
    assert_eq!(r.ap.mission().items, items, "kept");
    // Deep enough for the mission: accepted; with no mission, anything in range.
    r.gcs(GcsInput::ParamSet {
        id: "MIS_MAX_DEPTH".into(),
        value: deepest as f32 + 1.0,
    });
    assert!(
        r.outs
            .iter()
            .any(|o| matches!(o, Out::ParamValue { id, value, .. }
        if id == "MIS_MAX_DEPTH" && *value == f64::from(deepest as f32 + 1.0)))
    );
}

#[test]
fn an_origin_that_would_put_the_stored_mission_out_of_bounds_is_refused() {
    let mut r = Rig::new("dive.toml");
    assert_eq!(upload(&mut r, &survey()), MissionResult::Accepted);
    r.outs.clear();
    // A degree north: every global waypoint 111 km from the origin, past MIS_MAX_DIST.
    r.gcs(GcsInput::SetOrigin(Origin {
        lat: ORIGIN.unwrap().lat + 1.0,
        lon: ORIGIN.unwrap().lon,
    }));
    assert!(
        r.texts()
            .iter()
            .any(|t| t.starts_with("Origin refused: item 1 of the stored mission")),
        "{:?}",
        r.texts()
    );
    assert_eq!(r.ap.mission().items, survey(), "kept");
    assert!(r.written_missions.len() == 1, "nothing new to write");
}
