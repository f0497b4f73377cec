//! Helpers of the protocol tests: limits, peers, items, a ground station's upload and
//! download. Sequence numbers are ArduPilot's: 0 is the home, the items follow from 1.
#![allow(dead_code)] // each test file uses its share

use std::time::Duration;

use mission::items::{Item, Limits, MissionResult, Origin};
use mission::protocol::{In, MissionType, Out, Peer, Protocol};
use mission::{HomeItem, Numbering};

pub const LIMITS: Limits = Limits {
    max_distance: 1000.0,
    max_depth: 50.0,
    origin: Some(Origin {
        lat: 43.0,
        lon: 5.0,
    }),
    reach: mission::items::Reach::UNLIMITED,
};
pub const A: Peer = Peer {
    link: 1,
    system: 255,
    component: 190,
};
pub const B: Peer = Peer {
    link: 2,
    system: 254,
    component: 190,
};
pub const MIS: MissionType = MissionType::Mission;

pub fn wp(x: f64, z: f32) -> Item {
    Item {
        frame: 1,
        command: 16,
        autocontinue: 1,
        params: [0.0, 0.5, 0.0, f32::NAN],
        x: (x * 1e4) as i32,
        z,
        ..Default::default()
    }
}

pub fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

pub fn drain(p: &mut Protocol) -> Vec<(Peer, Out)> {
    std::iter::from_fn(|| p.poll_transmit()).collect()
}

/// Item 0 as a planner sends it: its home, here not where the vehicle's is.
pub fn planned_home() -> Item {
    HomeItem {
        lat: 431_000_000,
        lon: 59_000_000,
        alt: 12.0,
    }
    .item()
}

/// Uploads the mission `items` after the planner's home.
pub fn upload(p: &mut Protocol, peer: Peer, items: &[Item]) -> Vec<(Peer, Out)> {
    let mut wire = vec![planned_home()];
    wire.extend_from_slice(items);
    upload_wire(p, peer, &wire)
}

/// Sends MISSION_COUNT and `wire` (home first), item `i` as sequence `i`.
pub fn upload_wire(p: &mut Protocol, peer: Peer, wire: &[Item]) -> Vec<(Peer, Out)> {
    p.handle(
        peer,
        In::Count {
            count: wire.len() as u16,
            mission_type: MIS,
            numbering: Numbering::HomeAtZero,
        },
        ms(0),
    );
    let mut out = drain(p);
    for (i, it) in wire.iter().enumerate() {
        p.handle(
            peer,
            In::Item {
                seq: i as u16,
                item: *it,
                mission_type: MIS,
            },
            ms(1),
        );
        out.extend(drain(p));
    }
    out
}

pub fn last_ack(out: &[(Peer, Out)]) -> Option<MissionResult> {
    out.iter().rev().find_map(|(_, o)| match o {
        Out::Ack { result, .. } => Some(*result),
        _ => None,
    })
}

/// Item `seq` of a download by `peer` (MISSION_REQUEST_INT).
pub fn request(p: &mut Protocol, peer: Peer, seq: u16) -> Item {
    p.handle(
        peer,
        In::Request {
            seq,
            int: true,
            mission_type: MIS,
        },
        ms(11),
    );
    match drain(p).as_slice() {
        [(_, Out::Item { seq: s, item, .. })] if *s == seq => *item,
        o => panic!("{o:?}"),
    }
}
