//! The mission protocol in PX4's numbering ([`Numbering::FromZero`]): no home item,
//! sequence `i` is stored item `i`, MISSION_COUNT is the number of items, DO_JUMP
//! targets are stored indices on the wire too. The numbering belongs to each transfer:
//! the same stored mission is read in either.

use mission::items::{Item, MissionResult, check_mission};
use mission::protocol::{Event, In, MAX_ITEMS, Out, Peer, Protocol, TIMEOUT};
use mission::{Mission, Numbering};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

mod common;

use common::{A, B, LIMITS, MIS, drain, last_ack, ms, planned_home, request, upload, wp};

const FROM_ZERO: Numbering = Numbering::FromZero;

fn jump(to: f32) -> Item {
    Item {
        frame: 2,
        command: 177,
        params: [to, 1.0, 0.0, 0.0],
        ..Default::default()
    }
}

fn count(count: u16, numbering: Numbering) -> In {
    In::Count {
        count,
        mission_type: MIS,
        numbering,
    }
}

fn list(numbering: Numbering) -> In {
    In::RequestList {
        mission_type: MIS,
        numbering,
    }
}

/// Sends a FromZero MISSION_COUNT and `items`, item `i` as sequence `i`.
fn upload_from_zero(p: &mut Protocol, peer: Peer, items: &[Item]) -> Vec<(Peer, Out)> {
    p.handle(peer, count(items.len() as u16, FROM_ZERO), ms(0));
    let mut out = drain(p);
    for (i, it) in items.iter().enumerate() {
        let msg = In::Item {
            seq: i as u16,
            item: *it,
            mission_type: MIS,
        };
        p.handle(peer, msg, ms(1));
        out.extend(drain(p));
    }
    out
}

fn requests(out: &[(Peer, Out)]) -> Vec<u16> {
    out.iter()
        .filter_map(|(_, o)| match o {
            Out::Request { seq } => Some(*seq),
            _ => None,
        })
        .collect()
}

#[test]
fn an_upload_requests_from_zero_and_stores_items_and_jump_targets_as_given() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    let items = [wp(1.0, 2.0), wp(5.0, 3.0), jump(0.0)];
    let out = upload_from_zero(&mut p, A, &items);
    assert_eq!(requests(&out), vec![0, 1, 2], "no home to request");
    assert_eq!(last_ack(&out), Some(MissionResult::Accepted));
    assert_eq!(p.poll_event(), Some(Event::Replaced));
    assert_eq!(p.mission().items, items, "stored as given");
    assert_eq!(
        p.mission().items[2].params[0],
        0.0,
        "the first item, unshifted"
    );
    // Read back in ArduPilot's numbering: the same mission behind a home.
    p.handle(B, list(Numbering::HomeAtZero), ms(10));
    assert!(matches!(
        drain(&mut p).as_slice(),
        [(_, Out::Count { count: 4, .. })]
    ));
    assert_eq!(request(&mut p, B, 1), items[0]);
    assert_eq!(
        request(&mut p, B, 3),
        jump(1.0),
        "renumbered for HomeAtZero"
    );
}

#[test]
fn a_download_counts_the_items_and_starts_with_item_0() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    // Uploaded in ArduPilot's numbering: the jump to wire 1 is stored as a jump to 0.
    let wire = [wp(1.0, 2.0), wp(5.0, 3.0), jump(1.0)];
    assert_eq!(
        last_ack(&upload(&mut p, A, &wire)),
        Some(MissionResult::Accepted)
    );
    let items = [wire[0], wire[1], jump(0.0)];
    assert_eq!(p.mission().items, items);
    let id = p.mission().opaque_id;
    p.handle(B, list(FROM_ZERO), ms(10));
    assert_eq!(
        drain(&mut p),
        vec![(
            B,
            Out::Count {
                count: 3,
                opaque_id: id
            }
        )]
    );
    for (seq, item) in items.iter().enumerate() {
        assert_eq!(
            request(&mut p, B, seq as u16),
            *item,
            "as stored, no home first"
        );
    }
    let past = In::Request {
        seq: 3,
        int: true,
        mission_type: MIS,
    };
    p.handle(B, past, ms(12));
    assert_eq!(
        last_ack(&drain(&mut p)),
        Some(MissionResult::InvalidSequence)
    );
    // The COUNT is sent again in the download's numbering until the peer answers.
    p.handle(B, list(FROM_ZERO), ms(20));
    drain(&mut p);
    p.handle_timeout(ms(20) + TIMEOUT);
    assert!(matches!(
        drain(&mut p).as_slice(),
        [(_, Out::Count { count: 3, .. })]
    ));
    p.handle(B, In::Ack { mission_type: MIS }, ms(2000));
    assert_eq!(p.poll_timeout(), None);
    // No mission: COUNT 0 (HomeAtZero would still count its home).
    let mut empty = Protocol::new(Mission::default(), LIMITS);
    empty.handle(B, list(FROM_ZERO), ms(0));
    assert!(matches!(
        drain(&mut empty).as_slice(),
        [(_, Out::Count { count: 0, .. })]
    ));
}

#[test]
fn count_0_clears_and_count_1_is_one_item() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    let out = upload_from_zero(&mut p, A, &[wp(1.0, 2.0)]);
    assert_eq!(requests(&out), vec![0]);
    assert_eq!(last_ack(&out), Some(MissionResult::Accepted));
    assert_eq!(
        p.mission().items,
        [wp(1.0, 2.0)],
        "COUNT 1: one item, no home"
    );
    while p.poll_event().is_some() {}
    let out = upload_from_zero(&mut p, A, &[]);
    assert_eq!(requests(&out), Vec::<u16>::new());
    assert_eq!(last_ack(&out), Some(MissionResult::Accepted));
    assert_eq!(p.poll_event(), Some(Event::Cleared));
    assert!(p.mission().items.is_empty());
}

#[test]
fn a_refused_item_is_named_by_its_from_zero_sequence() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    upload_from_zero(&mut p, A, &[wp(1.0, 2.0)]);
    let before = p.mission().clone();
    while p.poll_event().is_some() {}
    // Refused as it comes in: deeper than max_depth.
    let out = upload_from_zero(&mut p, A, &[wp(1.0, 2.0), wp(2.0, 80.0)]);
    assert_eq!(last_ack(&out), Some(MissionResult::InvalidParam7));
    assert_eq!(
        p.poll_event(),
        Some(Event::UploadFailed(MissionResult::InvalidParam7, 1))
    );
    // Refused once all are in: a jump to itself.
    let out = upload_from_zero(&mut p, A, &[wp(1.0, 2.0), wp(2.0, 2.0), jump(2.0)]);
    assert_eq!(last_ack(&out), Some(MissionResult::InvalidParam1));
    assert_eq!(
        p.poll_event(),
        Some(Event::UploadFailed(MissionResult::InvalidParam1, 2))
    );
    // Past the end: a stored index, 3 of 3 items.
    let out = upload_from_zero(&mut p, A, &[wp(1.0, 2.0), wp(2.0, 2.0), jump(3.0)]);
    assert_eq!(last_ack(&out), Some(MissionResult::InvalidParam1));
    assert_eq!(
        p.poll_event(),
        Some(Event::UploadFailed(MissionResult::InvalidParam1, 2))
    );
    // Item 0 is a mission item and checked as one: a planner's home far away, which
    // HomeAtZero checks for its form only, is out of the limits here.
    let far = Item {
        x: -800_000_000,
        ..planned_home()
    };
    let out = upload_from_zero(&mut p, A, &[far]);
    assert_eq!(last_ack(&out), Some(MissionResult::InvalidParam5X));
    assert_eq!(
        p.poll_event(),
        Some(Event::UploadFailed(MissionResult::InvalidParam5X, 0))
    );
    assert_eq!(p.mission(), &before);
}

#[test]
fn a_stalled_upload_re_requests_and_fails_in_its_numbering() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    p.handle(A, count(2, FROM_ZERO), ms(0));
    let first = In::Item {
        seq: 0,
        item: wp(1.0, 2.0),
        mission_type: MIS,
    };
    p.handle(A, first, ms(10));
    assert_eq!(
        drain(&mut p),
        vec![(A, Out::Request { seq: 0 }), (A, Out::Request { seq: 1 })]
    );
    let mut last = None;
    while let Some(t) = p.poll_timeout() {
        p.handle_timeout(t);
        last = drain(&mut p).pop();
    }
    assert!(matches!(last, Some((A, Out::Ack { .. }))));
    assert_eq!(
        p.poll_event(),
        Some(Event::UploadFailed(MissionResult::OperationCancelled, 1))
    );
    assert!(p.mission().items.is_empty());
}

#[test]
fn max_items_bounds_the_stored_items_in_both_numberings() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    for (numbering, wire) in [
        (FROM_ZERO, MAX_ITEMS),
        (Numbering::HomeAtZero, MAX_ITEMS + 1),
    ] {
        p.handle(A, count(wire, numbering), ms(0));
        assert_eq!(drain(&mut p), vec![(A, Out::Request { seq: 0 })]);
        p.handle(A, count(wire + 1, numbering), ms(0));
        assert_eq!(last_ack(&drain(&mut p)), Some(MissionResult::NoSpace));
    }
}

#[derive(Debug, Clone)]
enum Step {
    Msg(u8, In),
    Wait(u64),
}

fn any_numbering() -> impl Strategy<Value = Numbering> {
    prop_oneof![Just(Numbering::HomeAtZero), Just(Numbering::FromZero)]
}

fn any_item() -> impl Strategy<Value = Item> {
    (
        prop_oneof![4 => Just(16u16), 1 => Just(177), 1 => Just(22)],
        prop_oneof![4 => 0.0f32..40.0, 1 => -5.0f32..60.0],
        -100i32..100,
        0.0f32..3.0,
    )
        .prop_map(|(command, z, x, p)| Item {
            frame: 1,
            command,
            params: [p.floor(), p.floor(), 0.0, 0.0],
            x: x * 10_000,
            z,
            ..Default::default()
        })
}

fn any_step() -> impl Strategy<Value = Step> {
    let peer = 0u8..2;
    prop_oneof![
        1 => (peer.clone(), 0u16..4, any_numbering())
            .prop_map(|(p, n, numbering)| Step::Msg(p, count(n, numbering))),
        6 => (peer.clone(), 0u16..4, any_item()).prop_map(|(p, seq, item)| {
            Step::Msg(p, In::Item { seq, item, mission_type: MIS })
        }),
        1 => (peer.clone(), 0u16..6).prop_map(|(p, seq)| {
            Step::Msg(p, In::Request { seq, int: true, mission_type: MIS })
        }),
        1 => (peer.clone(), any_numbering()).prop_map(|(p, n)| Step::Msg(p, list(n))),
        1 => peer.prop_map(|p| Step::Msg(p, In::Ack { mission_type: MIS })),
        1 => (0u64..1000).prop_map(Step::Wait),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, rng_seed: RngSeed::Fixed(12), ..ProptestConfig::default() })]

    /// Transfers of both numberings, interleaved: the stored mission changes only when an
    /// upload completes, with the item that completes it numbered as its upload is;
    /// every transfer ends by itself.
    #[test]
    fn random_transfers_in_both_numberings(steps in proptest::collection::vec(any_step(), 0..60)) {
        let peers = [A, B];
        let mut p = Protocol::new(Mission::default(), LIMITS);
        let mut uploads = [Numbering::default(); 2];
        let mut now = 0u64;
        for s in steps {
            match s {
                Step::Wait(dt) => {
                    now += dt;
                    p.handle_timeout(ms(now));
                    drain(&mut p);
                }
                Step::Msg(who, msg) => {
                    if let In::Count { numbering, .. } = msg {
                        uploads[who as usize] = numbering;
                    }
                    let before = p.mission().clone();
                    p.handle(peers[who as usize], msg, ms(now));
                    let out = drain(&mut p);
                    if p.mission() != &before {
                        prop_assert_eq!(last_ack(&out), Some(MissionResult::Accepted));
                        let items = &p.mission().items;
                        match msg {
                            In::Count { count: 0, .. } => prop_assert!(items.is_empty()),
                            In::Item { seq, .. } => {
                                let n = uploads[who as usize];
                                prop_assert_eq!(n.count(items.len()), seq + 1);
                                prop_assert!(check_mission(items, &LIMITS).is_ok());
                            }
                            other => prop_assert!(false, "changed by {:?}", other),
                        }
                    }
                    if let In::RequestList { numbering, .. } = msg {
                        let len = p.mission().items.len();
                        let counted = out.iter().find_map(|(_, o)| match o {
                            Out::Count { count, .. } => Some(*count),
                            _ => None,
                        });
                        prop_assert_eq!(counted, Some(numbering.count(len)));
                    }
                }
            }
        }
        for _ in 0..200 {
            now += 100;
            p.handle_timeout(ms(now));
            drain(&mut p);
        }
        prop_assert_eq!(p.poll_timeout(), None);
        prop_assert!(!p.uploading());
    }
}
