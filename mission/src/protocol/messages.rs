//! The messages of the mission protocol, as [`Protocol`](super::Protocol) takes and
//! gives them. Every `seq` and `count` is on the wire, in the numbering of the transfer
//! it belongs to ([`Numbering`]).

use crate::home::Numbering;
use crate::items::{Item, MissionResult, Unflyable};

/// Who sent a message and where to answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Peer {
    /// Link id (of the daemon).
    pub link: u32,
    /// System id.
    pub system: u8,
    /// Component id.
    pub component: u8,
}

/// MAV_MISSION_TYPE, reduced to what matters here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionType {
    /// MAV_MISSION_TYPE_MISSION.
    Mission,
    /// Fence, rally, or anything else (the MAV_MISSION_TYPE number): unsupported.
    Other(u8),
}

/// A mission-protocol message received.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum In {
    /// MISSION_COUNT: starts an upload.
    Count {
        /// Items to come, as `numbering` counts them (home included under HomeAtZero).
        count: u16,
        /// Type.
        mission_type: MissionType,
        /// The numbering of the upload, every item and request of it.
        numbering: Numbering,
    },
    /// MISSION_ITEM_INT (`int`) or legacy MISSION_ITEM, converted to the INT form,
    /// numbered as the peer's upload is.
    Item {
        /// Sequence.
        seq: u16,
        /// The item.
        item: Item,
        /// Type.
        mission_type: MissionType,
    },
    /// MISSION_REQUEST_INT (`int`) or legacy MISSION_REQUEST, numbered as the peer's
    /// download is.
    Request {
        /// Sequence.
        seq: u16,
        /// Answer with MISSION_ITEM_INT.
        int: bool,
        /// Type.
        mission_type: MissionType,
    },
    /// MISSION_REQUEST_LIST: starts a download.
    RequestList {
        /// Type.
        mission_type: MissionType,
        /// The numbering of the download: its MISSION_COUNT and every item of it.
        numbering: Numbering,
    },
    /// MISSION_ACK from the peer (end of a download).
    Ack {
        /// Type.
        mission_type: MissionType,
    },
    /// MISSION_CLEAR_ALL.
    ClearAll {
        /// Type.
        mission_type: MissionType,
    },
}

/// A message to send.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Out {
    /// MISSION_REQUEST_INT for an item of an upload.
    Request {
        /// Sequence.
        seq: u16,
    },
    /// MISSION_COUNT of a download.
    Count {
        /// Items, as the download's numbering counts them (home included under
        /// HomeAtZero).
        count: u16,
        /// The mission's id.
        opaque_id: u32,
    },
    /// An item of a download.
    Item {
        /// Sequence.
        seq: u16,
        /// The item.
        item: Item,
        /// As MISSION_ITEM_INT (else legacy MISSION_ITEM).
        int: bool,
    },
    /// MISSION_ACK.
    Ack {
        /// Result.
        result: MissionResult,
        /// Id of the stored mission (the new one after a successful upload).
        opaque_id: u32,
        /// The request's type, echoed.
        mission_type: MissionType,
    },
}

/// What happened to the stored mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// A new mission replaced the old (persist it).
    Replaced,
    /// The mission was cleared (persist it).
    Cleared,
    /// An upload failed (for a STATUSTEXT): the result and the wire sequence of the
    /// item concerned, in the upload's numbering.
    UploadFailed(MissionResult, u16),
    /// An upload the items' checks pass was refused (MAV_MISSION_ERROR) because the
    /// vehicle cannot fly it now: why, and the wire sequence of the item whose leg.
    Unflyable(Unflyable, u16),
}
