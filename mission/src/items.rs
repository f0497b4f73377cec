//! Mission items: the wire form kept exactly (so a download returns what was uploaded,
//! field by field), with typed views for the logic and validation at upload.
//!
//! * here: [`Item`], as MISSION_ITEM_INT carries it, and the stored [`Mission`];
//! * `exact`: their floats persisted bit for bit;
//! * `kinds`: the typed views, [`Frame`], [`Command`], and the [`MissionResult`] of a
//!   check;
//! * `check`: the item's position ([`Origin`], the flat-earth projection) and the
//!   checks at upload against the [`Limits`].

use serde::{Deserialize, Serialize};

mod check;
mod exact;
mod kinds;

pub use check::{Limits, Origin, Reach, Unflyable, check_mission, check_reach};
pub use kinds::{Command, Frame, MissionResult};

/// A mission item as MISSION_ITEM_INT carries it. `x`, `y` are latitude and longitude
/// in 1e-7 degrees for the global frames and metres times 1e4 for MAV_FRAME_LOCAL_NED
/// (the MAVLink convention); `z` is altitude (m, up) or, in LOCAL_NED, z (m, down).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, Default)]
pub struct Item {
    /// MAV_FRAME number.
    pub frame: u8,
    /// MAV_CMD number.
    pub command: u16,
    /// `current` flag as uploaded.
    pub current: u8,
    /// `autocontinue` flag as uploaded.
    pub autocontinue: u8,
    /// param1..param4.
    #[serde(with = "exact::params")]
    pub params: [f32; 4],
    /// x (see above).
    pub x: i32,
    /// y (see above).
    pub y: i32,
    /// z (see above).
    #[serde(with = "exact::float")]
    pub z: f32,
}

/// Field-by-field identity, floats compared bit for bit: a NaN parameter (a waypoint's
/// "yaw along track") equals itself, so an unchanged mission compares equal.
impl PartialEq for Item {
    fn eq(&self, o: &Self) -> bool {
        self.frame == o.frame
            && self.command == o.command
            && self.current == o.current
            && self.autocontinue == o.autocontinue
            && self.params.map(f32::to_bits) == o.params.map(f32::to_bits)
            && self.x == o.x
            && self.y == o.y
            && self.z.to_bits() == o.z.to_bits()
    }
}

/// A stored mission: the items and the id the protocol reports for it (`opaque_id`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Mission {
    /// Items, sequence 0 first (home is not an item).
    pub items: Vec<Item>,
    /// Changes whenever the mission does (0 = none stored).
    pub opaque_id: u32,
}

/// A waypoint in MAV_FRAME_LOCAL_NED at north `x`, east `y` (m) and depth `z` (m),
/// 0.5 m acceptance radius, facing along track: the tests' item.
#[cfg(test)]
fn wp(x: f64, y: f64, z: f32) -> Item {
    Item {
        frame: 1,
        command: 16,
        autocontinue: 1,
        params: [0.0, 0.5, 0.0, f32::NAN],
        x: (x * 1e4) as i32,
        y: (y * 1e4) as i32,
        z,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn persisted_items_read_back_bit_for_bit() {
        let mut it = wp(1.5, -2.25, 3.0);
        it.params = [0.1, f32::NAN, f32::INFINITY, f32::from_bits(0x7fc0_0001)];
        let m = Mission {
            items: vec![it, wp(0.0, 0.0, 1e-7)],
            opaque_id: 7,
        };
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains("\"0x7fc00000\""), "{json}");
        let back: Mission = serde_json::from_str(&json).unwrap();
        assert_eq!(back, m);
        assert!(serde_json::from_str::<Mission>(&json.replace("0x7fc00000", "nan")).is_err());
    }
}
