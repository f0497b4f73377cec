//! The mission protocol's item 0, ArduPilot's convention: the home. An upload's item 0 is
//! checked for its form and not stored; a download's is the vehicle's home; COUNT 1 is
//! an empty mission; DO_JUMP targets are wire sequences on the wire, stored from 0.

use mission::items::{Item, Limits, MissionResult};
use mission::protocol::{Event, In, Out, Protocol};
use mission::{HomeItem, Mission, Numbering};

mod common;

use common::{
    A, B, LIMITS, MIS, drain, last_ack, ms, planned_home, request, upload, upload_wire, wp,
};

#[test]
fn a_download_starts_with_the_vehicles_home() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    let items = [wp(1.0, 2.0), wp(5.0, 3.0)];
    assert_eq!(
        last_ack(&upload(&mut p, A, &items)),
        Some(MissionResult::Accepted)
    );
    assert_eq!(p.mission().items, items, "the planner's home is not stored");
    p.handle(
        B,
        In::RequestList {
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(10),
    );
    assert!(matches!(
        drain(&mut p).as_slice(),
        [(_, Out::Count { count: 3, .. })]
    ));
    // The origin on the surface until a home is set.
    let home = request(&mut p, B, 0);
    assert_eq!(home, HomeItem::at_origin(LIMITS.origin.unwrap()).item());
    assert_eq!(
        (home.frame, home.command, home.x, home.y, home.z),
        (0, 16, 430_000_000, 50_000_000, 0.0)
    );
    assert_eq!(request(&mut p, B, 1), items[0]);
    assert_eq!(request(&mut p, B, 2), items[1]);
    let set = HomeItem {
        lat: 430_001_000,
        lon: 50_002_000,
        alt: -1.5,
    };
    p.set_home(Some(set));
    p.handle(
        B,
        In::RequestList {
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(20),
    );
    drain(&mut p);
    assert_eq!(request(&mut p, B, 0), set.item());
    // No origin and no home: 0, 0, 0.
    let mut bare = Protocol::new(
        Mission::default(),
        Limits {
            origin: None,
            ..LIMITS
        },
    );
    bare.handle(
        B,
        In::RequestList {
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(0),
    );
    drain(&mut bare);
    let zero = request(&mut bare, B, 0);
    assert_eq!((zero.x, zero.y, zero.z), (0, 0, 0.0));
}

#[test]
fn item_0_is_checked_for_its_form_only() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    // Far away and high up: a home all the same (the mission's limits are not its).
    let far = Item {
        x: -800_000_000,
        z: 3000.0,
        ..planned_home()
    };
    let ok = upload_wire(&mut p, A, &[far, wp(3.0, 2.0)]);
    assert_eq!(last_ack(&ok), Some(MissionResult::Accepted));
    let before = p.mission().clone();
    while p.poll_event().is_some() {}
    for (bad, result) in [
        (
            Item {
                z: f32::NAN,
                ..planned_home()
            },
            MissionResult::InvalidParam7,
        ),
        (
            Item {
                frame: 8,
                ..planned_home()
            },
            MissionResult::UnsupportedFrame,
        ),
        (
            Item {
                x: 950_000_000,
                ..planned_home()
            },
            MissionResult::InvalidParam5X,
        ),
    ] {
        let out = upload_wire(&mut p, A, &[bad, wp(4.0, 2.0)]);
        assert_eq!(last_ack(&out), Some(result));
        assert_eq!(p.poll_event(), Some(Event::UploadFailed(result, 0)));
        assert_eq!(p.mission(), &before);
    }
}

#[test]
fn count_1_is_an_empty_mission_that_still_downloads_its_home() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    upload(&mut p, A, &[wp(1.0, 2.0)]);
    let out = upload(&mut p, A, &[]);
    assert!(out.contains(&(A, Out::Request { seq: 0 })), "{out:?}");
    assert_eq!(last_ack(&out), Some(MissionResult::Accepted));
    assert!(p.mission().items.is_empty());
    p.handle(
        B,
        In::RequestList {
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(5),
    );
    assert!(matches!(
        drain(&mut p).as_slice(),
        [(_, Out::Count { count: 1, .. })]
    ));
    assert_eq!(request(&mut p, B, 0).command, 16);
    p.handle(
        B,
        In::Request {
            seq: 1,
            int: true,
            mission_type: MIS,
        },
        ms(6),
    );
    assert_eq!(
        last_ack(&drain(&mut p)),
        Some(MissionResult::InvalidSequence)
    );
}

#[test]
fn jump_targets_are_wire_sequences_and_stored_from_zero() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    let jump = |to: f32| Item {
        frame: 2,
        command: 177,
        params: [to, 1.0, 0.0, 0.0],
        ..Default::default()
    };
    let out = upload(&mut p, A, &[wp(1.0, 2.0), wp(2.0, 2.0), jump(1.0)]);
    assert_eq!(last_ack(&out), Some(MissionResult::Accepted));
    assert_eq!(
        p.mission().items[2].params[0],
        0.0,
        "stored: the first item"
    );
    p.handle(
        B,
        In::RequestList {
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(5),
    );
    drain(&mut p);
    assert_eq!(request(&mut p, B, 3), jump(1.0), "downloaded as uploaded");
    // To the home, to itself, past the end.
    for bad in [0.0, 3.0, 4.0] {
        let out = upload(&mut p, A, &[wp(1.0, 2.0), wp(2.0, 2.0), jump(bad)]);
        assert_eq!(
            last_ack(&out),
            Some(MissionResult::InvalidParam1),
            "to {bad}"
        );
    }
}
