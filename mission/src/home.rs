//! The two ways a mission transfer numbers its items on the wire ([`Numbering`]), and
//! the home position that is item 0 in one of them.
//!
//! * [`Numbering::HomeAtZero`], ArduPilot's, which QGroundControl's ArduPilot plugin,
//!   MAVProxy and MAVSDK follow for an ArduPilot vehicle, and QGC WPL 110 files':
//!   sequence 0 is the home position, stored item `i` is sequence `i + 1`, a count
//!   includes the home, and a DO_JUMP's target (param1) is a wire sequence;
//! * [`Numbering::FromZero`], PX4's and the mission protocol's plain form: no home item,
//!   stored item `i` is sequence `i`, a count is the number of items, and a DO_JUMP's
//!   target is the stored index.
//!
//! The stored [`Mission`](crate::Mission) holds the items only, numbered from 0, whatever
//! the numbering of the transfer that brought it. Each transfer of the protocol uses the
//! numbering its first message carries ([`crate::protocol::In`]), chosen by whoever
//! builds that message; files use HomeAtZero.
//!
//! * [`Numbering::wire_seq`], [`Numbering::stored_seq`], [`Numbering::count`],
//!   [`Numbering::items`]: between a numbering and the stored indices;
//! * [`Numbering::to_wire`], [`Numbering::from_wire`]: an item between the two (DO_JUMP's
//!   param1 is a sequence number, so it is renumbered too);
//! * [`wire_seq`], [`stored_seq`], [`to_wire`], [`from_wire`]: the same under
//!   HomeAtZero;
//! * [`HomeItem`]: item 0 of a HomeAtZero download; [`check_home`]: item 0 of a
//!   HomeAtZero upload.

use crate::items::{Command, Frame, Item, MissionResult, Origin};

/// How a transfer numbers its items on the wire.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum Numbering {
    /// ArduPilot's and QGC WPL 110 files': sequence 0 is the home position, the stored
    /// items follow from 1, a count includes the home.
    #[default]
    HomeAtZero,
    /// PX4's and the mission protocol's plain form: no home item, sequence `i` is stored
    /// item `i`, a count is the number of items.
    FromZero,
}

impl Numbering {
    /// The wire sequence of stored item `stored`.
    pub const fn wire_seq(self, stored: u16) -> u16 {
        match self {
            Numbering::HomeAtZero => stored.saturating_add(1),
            Numbering::FromZero => stored,
        }
    }

    /// The stored index of wire sequence `wire`; `None` only for the home (0 under
    /// HomeAtZero).
    pub const fn stored_seq(self, wire: u16) -> Option<u16> {
        match self {
            Numbering::HomeAtZero => wire.checked_sub(1),
            Numbering::FromZero => Some(wire),
        }
    }

    /// The MISSION_COUNT of `items` stored items (at most `u16::MAX`).
    pub const fn count(self, items: usize) -> u16 {
        if items > u16::MAX as usize {
            u16::MAX
        } else {
            self.wire_seq(items as u16)
        }
    }

    /// The stored items a MISSION_COUNT of `count` announces (under HomeAtZero, 0 for
    /// a count of 0 or 1).
    pub const fn items(self, count: u16) -> usize {
        match self {
            Numbering::HomeAtZero => count.saturating_sub(1) as usize,
            Numbering::FromZero => count as usize,
        }
    }

    /// A stored item as the wire carries it: a DO_JUMP's target becomes a wire sequence.
    /// Exact for the whole targets the upload check lets through.
    pub fn to_wire(self, item: Item) -> Item {
        match self {
            Numbering::HomeAtZero => shift_jump(item, 1.0),
            // Untouched, not shifted by 0.0: a -0.0 target stays bit for bit.
            Numbering::FromZero => item,
        }
    }

    /// A wire item as it is stored: a DO_JUMP's target becomes a stored index (under
    /// HomeAtZero a jump to home becomes -1, which the upload check refuses).
    pub fn from_wire(self, item: Item) -> Item {
        match self {
            Numbering::HomeAtZero => shift_jump(item, -1.0),
            Numbering::FromZero => item,
        }
    }
}

/// The wire sequence of stored item `stored` under [`Numbering::HomeAtZero`].
pub const fn wire_seq(stored: u16) -> u16 {
    Numbering::HomeAtZero.wire_seq(stored)
}

/// The stored index of wire sequence `wire` under [`Numbering::HomeAtZero`]; `None` for
/// 0, the home.
pub const fn stored_seq(wire: u16) -> Option<u16> {
    Numbering::HomeAtZero.stored_seq(wire)
}

/// A stored item as the wire carries it under [`Numbering::HomeAtZero`]: a DO_JUMP's
/// target becomes a wire sequence.
pub fn to_wire(item: Item) -> Item {
    Numbering::HomeAtZero.to_wire(item)
}

/// A wire item as it is stored under [`Numbering::HomeAtZero`]: a DO_JUMP's target
/// becomes a stored index (a jump to home becomes -1, which the upload check refuses).
pub fn from_wire(item: Item) -> Item {
    Numbering::HomeAtZero.from_wire(item)
}

fn shift_jump(mut item: Item, by: f32) -> Item {
    if item.kind() == Some(Command::Jump) {
        item.params[0] += by;
    }
    item
}

/// The home position as item 0 of a HomeAtZero download carries it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomeItem {
    /// Latitude (1e-7 deg).
    pub lat: i32,
    /// Longitude (1e-7 deg).
    pub lon: i32,
    /// Altitude (m, above mean sea level).
    pub alt: f32,
}

impl HomeItem {
    /// At latitude `lat` and longitude `lon` (deg), altitude `alt` (m above sea level).
    pub fn at(lat: f64, lon: f64, alt: f64) -> Self {
        HomeItem {
            lat: (lat * 1e7).round() as i32,
            lon: (lon * 1e7).round() as i32,
            alt: alt as f32,
        }
    }

    /// At `origin`, on the surface (altitude 0).
    pub fn at_origin(origin: Origin) -> Self {
        HomeItem::at(origin.lat, origin.lon, 0.0)
    }

    /// Item 0 as ArduPilot sends it (AP_Mission::read_cmd_from_storage, index 0):
    /// NAV_WAYPOINT in MAV_FRAME_GLOBAL (absolute altitude), parameters 0,
    /// autocontinue 1.
    pub fn item(&self) -> Item {
        Item {
            frame: 0,
            command: Command::Waypoint.id(),
            current: 0,
            autocontinue: 1,
            params: [0.0; 4],
            x: self.lat,
            y: self.lon,
            z: self.alt,
        }
    }
}

/// Checks item 0 of a HomeAtZero upload, which is the planner's home and is not stored (ArduPilot
/// reads home from its own state, never from the uploaded item): it must be a
/// well-formed item, not one the vehicle could fly. A known frame, params 1-3 and z
/// finite, param4 finite or NaN, and for global frames a latitude and longitude.
pub fn check_home(item: &Item) -> Result<(), MissionResult> {
    let Some(frame) = Frame::from_id(item.frame) else {
        return Err(MissionResult::UnsupportedFrame);
    };
    let p = item.params;
    let errors = [
        MissionResult::InvalidParam1,
        MissionResult::InvalidParam2,
        MissionResult::InvalidParam3,
    ];
    if let Some(i) = (0..3).find(|&i| !p[i].is_finite()) {
        return Err(errors[i]);
    }
    if p[3].is_infinite() {
        return Err(MissionResult::InvalidParam4);
    }
    if frame.is_global() {
        if !(-900_000_000..=900_000_000).contains(&item.x) {
            return Err(MissionResult::InvalidParam5X);
        }
        if !(-1_800_000_000..=1_800_000_000).contains(&item.y) {
            return Err(MissionResult::InvalidParam6Y);
        }
    }
    if !item.z.is_finite() {
        return Err(MissionResult::InvalidParam7);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_and_jump_targets_round_trip() {
        assert_eq!((wire_seq(0), wire_seq(5)), (1, 6));
        assert_eq!(
            (stored_seq(0), stored_seq(1), stored_seq(6)),
            (None, Some(0), Some(5))
        );
        let jump = Item {
            frame: 2,
            command: 177,
            params: [1.0, 2.0, 0.0, 0.0],
            ..Default::default()
        };
        assert_eq!(from_wire(jump).params[0], 0.0, "wire 1 is the first item");
        assert_eq!(to_wire(from_wire(jump)), jump);
        let wp = Item {
            command: 16,
            params: [1.0; 4],
            ..Default::default()
        };
        assert_eq!(from_wire(wp), wp, "only DO_JUMP is renumbered");
    }

    #[test]
    fn from_zero_numbers_as_stored_and_keeps_jump_targets() {
        let n = Numbering::FromZero;
        assert_eq!(Numbering::default(), Numbering::HomeAtZero);
        assert_eq!((n.wire_seq(0), n.wire_seq(5)), (0, 5));
        assert_eq!((n.stored_seq(0), n.stored_seq(6)), (Some(0), Some(6)));
        assert_eq!((n.count(0), n.count(3), n.items(3)), (0, 3, 3));
        let h = Numbering::HomeAtZero;
        assert_eq!((h.count(0), h.count(3), h.items(4)), (1, 4, 3));
        assert_eq!((h.items(0), h.items(1), h.count(70_000)), (0, 0, u16::MAX));
        let jump = Item {
            frame: 2,
            command: 177,
            params: [-0.0, 2.0, 0.0, 0.0],
            ..Default::default()
        };
        assert_eq!(n.from_wire(jump), jump, "-0.0 kept bit for bit");
        assert_eq!(n.to_wire(jump), jump);
        assert_eq!(h.from_wire(jump).params[0], -1.0);
    }

    #[test]
    fn home_is_checked_for_form_only() {
        let home = HomeItem::at_origin(Origin {
            lat: 43.295,
            lon: 5.37,
        });
        assert_eq!(
            (home.lat, home.lon, home.alt),
            (432_950_000, 53_700_000, 0.0)
        );
        let it = home.item();
        assert_eq!((it.frame, it.command, it.autocontinue), (0, 16, 1));
        assert_eq!(check_home(&it), Ok(()));
        // Far from anything and high above the surface: still a well-formed home.
        let far = Item {
            x: -800_000_000,
            z: 3000.0,
            ..it
        };
        assert_eq!(check_home(&far), Ok(()));
        let bad = |f: fn(&mut Item)| {
            let mut i = it;
            f(&mut i);
            check_home(&i)
        };
        assert_eq!(bad(|i| i.frame = 8), Err(MissionResult::UnsupportedFrame));
        assert_eq!(
            bad(|i| i.params[1] = f32::NAN),
            Err(MissionResult::InvalidParam2)
        );
        assert_eq!(
            bad(|i| i.params[3] = f32::INFINITY),
            Err(MissionResult::InvalidParam4)
        );
        assert_eq!(bad(|i| i.params[3] = f32::NAN), Ok(()));
        assert_eq!(
            bad(|i| i.x = 950_000_000),
            Err(MissionResult::InvalidParam5X)
        );
        assert_eq!(
            bad(|i| i.y = -1_900_000_000),
            Err(MissionResult::InvalidParam6Y)
        );
        assert_eq!(bad(|i| i.z = f32::NAN), Err(MissionResult::InvalidParam7));
    }
}
