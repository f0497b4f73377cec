//! The mission protocol state machine: scripted transfers and random message sequences.
//! Sequence numbers are ArduPilot's: 0 is the home, the items follow from 1.

use mission::items::{Item, MissionResult, check_mission};
use mission::protocol::{Event, In, MissionType, Out, Peer, Protocol};
use mission::{Mission, Numbering};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

mod common;

use common::{A, B, LIMITS, MIS, drain, last_ack, ms, planned_home, upload, upload_wire, wp};

#[test]
fn upload_then_download_returns_every_field() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    let items = [wp(1.0, 2.0), wp(5.0, 3.0), wp(9.0, 1.5)];
    let out = upload(&mut p, A, &items);
    let requests: Vec<u16> = out
        .iter()
        .filter_map(|(_, o)| match o {
            Out::Request { seq } => Some(*seq),
            _ => None,
        })
        .collect();
    assert_eq!(requests, vec![0, 1, 2, 3], "home, then the items");
    assert_eq!(last_ack(&out), Some(MissionResult::Accepted));
    assert_eq!(p.poll_event(), Some(Event::Replaced));
    assert_eq!(p.mission().items, items, "the planner's home is not stored");
    let id = p.mission().opaque_id;
    assert_ne!(id, 0);
    p.handle(
        B,
        In::RequestList {
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(10),
    );
    assert_eq!(
        drain(&mut p),
        vec![(
            B,
            Out::Count {
                count: 4,
                opaque_id: id
            }
        )]
    );
    for seq in 1..4u16 {
        p.handle(
            B,
            In::Request {
                seq,
                int: true,
                mission_type: MIS,
            },
            ms(11),
        );
        let o = drain(&mut p);
        let Out::Item {
            item, int: true, ..
        } = o[0].1
        else {
            panic!("{o:?}")
        };
        assert_eq!(item.x, items[seq as usize - 1].x);
        assert_eq!(item.z, items[seq as usize - 1].z);
        assert!(item.params[3].is_nan());
    }
    p.handle(
        B,
        In::Request {
            seq: 4,
            int: true,
            mission_type: MIS,
        },
        ms(11),
    );
    assert_eq!(
        last_ack(&drain(&mut p)),
        Some(MissionResult::InvalidSequence)
    );
    // A legacy MISSION_REQUEST is answered with a legacy item.
    p.handle(
        B,
        In::Request {
            seq: 1,
            int: false,
            mission_type: MIS,
        },
        ms(12),
    );
    assert!(matches!(
        drain(&mut p)[0].1,
        Out::Item {
            seq: 1,
            int: false,
            ..
        }
    ));
    p.handle(B, In::Ack { mission_type: MIS }, ms(13));
    assert_eq!(p.poll_timeout(), None, "download closed by the ACK");
}

#[test]
fn a_refused_item_leaves_the_old_mission() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    upload(&mut p, A, &[wp(1.0, 2.0)]);
    let before = p.mission().clone();
    while p.poll_event().is_some() {}
    let out = upload(&mut p, A, &[wp(1.0, 2.0), wp(2.0, 80.0)]);
    assert_eq!(
        last_ack(&out),
        Some(MissionResult::InvalidParam7),
        "deeper than max_depth"
    );
    assert_eq!(
        p.poll_event(),
        Some(Event::UploadFailed(MissionResult::InvalidParam7, 2)),
        "named by its wire sequence"
    );
    assert_eq!(p.mission(), &before);
    let mut bad = wp(1.0, 2.0);
    bad.command = 22;
    assert_eq!(
        last_ack(&upload(&mut p, A, &[bad])),
        Some(MissionResult::Unsupported)
    );
    assert_eq!(p.mission(), &before);
}

#[test]
fn a_second_ground_station_is_denied_and_the_first_goes_on() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    p.handle(
        A,
        In::Count {
            count: 3,
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(0),
    );
    drain(&mut p);
    for (seq, item) in [(0, planned_home()), (1, wp(1.0, 1.0))] {
        p.handle(
            A,
            In::Item {
                seq,
                item,
                mission_type: MIS,
            },
            ms(10),
        );
    }
    drain(&mut p);
    p.handle(
        B,
        In::Count {
            count: 1,
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(20),
    );
    assert_eq!(last_ack(&drain(&mut p)), Some(MissionResult::Denied));
    p.handle(
        B,
        In::Item {
            seq: 2,
            item: wp(7.0, 1.0),
            mission_type: MIS,
        },
        ms(21),
    );
    assert!(drain(&mut p).is_empty(), "B's items are not A's");
    p.handle(
        A,
        In::Item {
            seq: 2,
            item: wp(2.0, 1.0),
            mission_type: MIS,
        },
        ms(30),
    );
    assert_eq!(last_ack(&drain(&mut p)), Some(MissionResult::Accepted));
    assert_eq!(p.mission().items[1].x, 20_000);
}

#[test]
fn a_new_count_restarts_and_out_of_sequence_items_are_re_requested() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    p.handle(
        A,
        In::Count {
            count: 5,
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(0),
    );
    p.handle(
        A,
        In::Item {
            seq: 0,
            item: planned_home(),
            mission_type: MIS,
        },
        ms(1),
    );
    drain(&mut p);
    // Item 3 instead of 1: ignored, 1 requested again.
    p.handle(
        A,
        In::Item {
            seq: 3,
            item: wp(3.0, 1.0),
            mission_type: MIS,
        },
        ms(2),
    );
    assert_eq!(drain(&mut p), vec![(A, Out::Request { seq: 1 })]);
    // The GCS starts over with two items.
    let out = upload(&mut p, A, &[wp(4.0, 1.0), wp(5.0, 1.0)]);
    assert_eq!(last_ack(&out), Some(MissionResult::Accepted));
    assert_eq!(p.mission().items.len(), 2);
}

#[test]
fn an_upload_that_stalls_times_out_after_five_retries() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    upload(&mut p, A, &[wp(1.0, 2.0)]);
    let before = p.mission().clone();
    p.handle(
        A,
        In::Count {
            count: 3,
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(1000),
    );
    p.handle(
        A,
        In::Item {
            seq: 0,
            item: planned_home(),
            mission_type: MIS,
        },
        ms(1010),
    );
    drain(&mut p);
    let mut retries = 0;
    let t = loop {
        let t = p.poll_timeout().expect("a timer runs").as_millis() as u64;
        p.handle_timeout(ms(t));
        let out = drain(&mut p);
        match out.as_slice() {
            [(_, Out::Request { seq: 1 })] => retries += 1,
            [(_, Out::Ack { result, .. })] => {
                assert_eq!(*result, MissionResult::OperationCancelled);
                break t;
            }
            o => panic!("{o:?}"),
        }
    };
    assert_eq!(retries, 5);
    assert_eq!(t, 1010 + 6 * 250, "250 ms per item, 5 retries");
    assert_eq!(p.mission(), &before);
    assert_eq!(p.poll_timeout(), None);
}

#[test]
fn fence_and_rally_are_unsupported_and_count_zero_clears() {
    let mut p = Protocol::new(Mission::default(), LIMITS);
    for m in [
        In::Count {
            count: 2,
            mission_type: MissionType::Other(1),
            numbering: Numbering::HomeAtZero,
        },
        In::RequestList {
            mission_type: MissionType::Other(2),
            numbering: Numbering::HomeAtZero,
        },
    ] {
        p.handle(A, m, ms(0));
        let o = drain(&mut p);
        assert!(
            matches!(
                o[0].1,
                Out::Ack {
                    result: MissionResult::Unsupported,
                    mission_type: MissionType::Other(_),
                    ..
                }
            ),
            "{o:?}"
        );
    }
    upload(&mut p, A, &[wp(1.0, 2.0)]);
    assert_eq!(
        last_ack(&upload_wire(&mut p, A, &[])),
        Some(MissionResult::Accepted)
    );
    assert!(p.mission().items.is_empty());
}

#[derive(Debug, Clone)]
enum Step {
    Msg(u8, In),
    Wait(u64),
}

fn any_item() -> impl Strategy<Value = Item> {
    (
        prop_oneof![Just(1u8), Just(2), Just(6), Just(9)],
        prop_oneof![
            Just(16u16),
            Just(19),
            Just(93),
            Just(178),
            Just(177),
            Just(22)
        ],
        -5.0f32..60.0,
        -100i32..100,
        0.0f32..3.0,
    )
        .prop_map(|(frame, command, z, x, p)| Item {
            frame,
            command,
            params: [p, p, 0.0, 0.0],
            x: x * 10_000,
            y: 430_000_000,
            z,
            ..Default::default()
        })
}

fn any_step() -> impl Strategy<Value = Step> {
    let ty = prop_oneof![8 => Just(MissionType::Mission), 1 => Just(MissionType::Other(1))];
    prop_oneof![
        1 => (0u8..3, 0u16..5, ty.clone()).prop_map(|(p, count, mission_type)| Step::Msg(p, In::Count { count, mission_type, numbering: Numbering::HomeAtZero })),
        4 => (0u8..3, 0u16..6, any_item()).prop_map(|(p, seq, item)| Step::Msg(p, In::Item { seq, item, mission_type: MissionType::Mission })),
        1 => (0u8..3, 0u16..6, any::<bool>()).prop_map(|(p, seq, int)| Step::Msg(p, In::Request { seq, int, mission_type: MissionType::Mission })),
        1 => (0u8..3, ty.clone()).prop_map(|(p, mission_type)| Step::Msg(p, In::RequestList { mission_type, numbering: Numbering::HomeAtZero })),
        1 => (0u8..3).prop_map(|p| Step::Msg(p, In::Ack { mission_type: MissionType::Mission })),
        1 => (0u8..3).prop_map(|p| Step::Msg(p, In::ClearAll { mission_type: MissionType::Mission })),
        1 => (0u64..2000).prop_map(Step::Wait),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, rng_seed: RngSeed::Fixed(11), ..ProptestConfig::default() })]

    /// No panic; the stored mission changes only when a valid upload completes (or on a
    /// clear); every request is answered at once; every transfer ends by itself.
    #[test]
    fn random_message_sequences(steps in proptest::collection::vec(any_step(), 0..60)) {
        let peers = [A, B, Peer { link: 3, system: 253, component: 1 }];
        let mut p = Protocol::new(Mission::default(), LIMITS);
        let mut now = 0u64;
        for s in steps {
            match s {
                Step::Wait(dt) => {
                    now += dt;
                    p.handle_timeout(ms(now));
                    drain(&mut p);
                }
                Step::Msg(who, msg) => {
                    let peer = peers[who as usize];
                    let before = p.mission().clone();
                    p.handle(peer, msg, ms(now));
                    let out = drain(&mut p);
                    let needs_answer = matches!(msg, In::Count { .. } | In::RequestList { .. } | In::Request { .. } | In::ClearAll { .. });
                    if needs_answer {
                        prop_assert!(out.iter().any(|(to, _)| *to == peer), "{msg:?} unanswered");
                    }
                    if p.mission() != &before {
                        let ok = last_ack(&out) == Some(MissionResult::Accepted);
                        prop_assert!(ok, "mission changed without an accepted ACK: {msg:?}");
                        match msg {
                            In::ClearAll { .. } | In::Count { count: 0, .. } => prop_assert!(p.mission().items.is_empty()),
                            In::Item { seq, .. } => {
                                prop_assert_eq!(seq as usize, p.mission().items.len());
                                prop_assert!(check_mission(&p.mission().items, &LIMITS).is_ok());
                            }
                            other => prop_assert!(false, "changed by {:?}", other),
                        }
                    }
                }
            }
        }
        // Left alone, every transfer ends.
        for _ in 0..200 {
            now += 100;
            p.handle_timeout(ms(now));
            drain(&mut p);
        }
        prop_assert_eq!(p.poll_timeout(), None);
        prop_assert!(!p.uploading());
    }
}
