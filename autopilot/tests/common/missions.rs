//! Missions through the protocol's messages, as a ground station sends them (shared by
//! the core-level mission test files). Sequence numbers are ArduPilot's: 0 is the home,
//! the items follow from 1.

use autopilot::daemon::io::{GcsInput, Out};
use mission::files;
use mission::home::to_wire;
use mission::items::{Item, MissionResult};
use mission::protocol::{In, MissionType, Out as MOut};
use mission::{HomeItem, Numbering, Origin};

use super::{Rig, config_dir};

/// The configured origin the shipped missions are planned about.
pub const ORIGIN: Option<Origin> = Some(Origin {
    lat: 43.2950,
    lon: 5.3700,
});

/// The shipped survey's items, stored form (line 0 of the file is its home).
pub fn survey() -> Vec<Item> {
    files::load(&config_dir().join("missions/survey6.waypoints"))
        .unwrap()
        .items
}

pub fn acks(r: &Rig) -> Vec<MissionResult> {
    r.outs
        .iter()
        .filter_map(|o| match o {
            Out::Mission {
                msg: MOut::Ack { result, .. },
                ..
            } => Some(*result),
            _ => None,
        })
        .collect()
}

/// Item 0 as QGroundControl sends it: its planned home, at the origin.
pub fn planned_home() -> Item {
    HomeItem::at_origin(ORIGIN.unwrap()).item()
}

/// Uploads the planner's home then `items` (stored form, numbered for the wire)
/// answering every request; returns the final MISSION_ACK result.
pub fn upload(r: &mut Rig, items: &[Item]) -> MissionResult {
    let mut wire = vec![planned_home()];
    wire.extend(items.iter().copied().map(to_wire));
    upload_wire(r, &wire)
}

/// Uploads `wire` (item `i` as sequence `i`); returns the final MISSION_ACK result.
pub fn upload_wire(r: &mut Rig, items: &[Item]) -> MissionResult {
    r.outs.clear();
    r.gcs(GcsInput::Mission(In::Count {
        count: items.len() as u16,
        mission_type: MissionType::Mission,
        numbering: Numbering::HomeAtZero,
    }));
    for _ in 0..=items.len() {
        if let Some(a) = acks(r).first() {
            return *a;
        }
        let seq = r.outs.iter().rev().find_map(|o| match o {
            Out::Mission {
                msg: MOut::Request { seq },
                ..
            } => Some(*seq),
            _ => None,
        });
        let seq = seq.expect("the vehicle requests the next item");
        r.outs.clear();
        r.gcs(GcsInput::Mission(In::Item {
            seq,
            item: items[seq as usize],
            mission_type: MissionType::Mission,
        }));
    }
    *acks(r).first().expect("acknowledged")
}

/// Every item of a download, home first.
pub fn download_wire(r: &mut Rig) -> Vec<Item> {
    r.outs.clear();
    r.gcs(GcsInput::Mission(In::RequestList {
        mission_type: MissionType::Mission,
        numbering: Numbering::HomeAtZero,
    }));
    let count = r
        .outs
        .iter()
        .find_map(|o| match o {
            Out::Mission {
                msg: MOut::Count { count, .. },
                ..
            } => Some(*count),
            _ => None,
        })
        .expect("MISSION_COUNT");
    let mut got = Vec::new();
    for seq in 0..count {
        r.outs.clear();
        r.gcs(GcsInput::Mission(In::Request {
            seq,
            int: true,
            mission_type: MissionType::Mission,
        }));
        got.push(
            r.outs
                .iter()
                .find_map(|o| match o {
                    Out::Mission {
                        msg: MOut::Item { item, seq: s, .. },
                        ..
                    } if *s == seq => Some(*item),
                    _ => None,
                })
                .expect("MISSION_ITEM_INT"),
        );
    }
    r.gcs(GcsInput::Mission(In::Ack {
        mission_type: MissionType::Mission,
    }));
    got
}
