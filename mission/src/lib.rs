//! Missions: items, the MAVLink mission protocol state machine, mission files, and the
//! executor that flies a mission (its legs are `guidance` profiles). In files the home is
//! item 0, as ArduPilot numbers a mission; on the wire each transfer is numbered that
//! way or from 0 without a home, as PX4 does ([`home`]); the stored mission holds the
//! items alone.
//!
//! All pure: time comes in as arguments, no sockets (the daemon converts MAVLink
//! messages to and from [`protocol::In`] and [`protocol::Out`]).

pub mod executor;
pub mod files;
pub mod home;
pub mod items;
pub mod protocol;

pub use home::{HomeItem, Numbering};
pub use items::{Item, Mission, MissionResult, Origin};

/// Errors of the mission crate.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A mission file could not be loaded.
    #[error(transparent)]
    File(#[from] files::FileError),
}
