//! The typed views of an item's numbers: its coordinate frame and command, and the
//! MAV_MISSION_RESULT a check gives.

use super::Item;

/// Coordinate frames the mission accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// MAV_FRAME_GLOBAL (0): AMSL altitude.
    Global,
    /// MAV_FRAME_LOCAL_NED (1).
    LocalNed,
    /// MAV_FRAME_MISSION (2): no position.
    Mission,
    /// MAV_FRAME_GLOBAL_RELATIVE_ALT (3).
    GlobalRelativeAlt,
    /// MAV_FRAME_GLOBAL_INT (5).
    GlobalInt,
    /// MAV_FRAME_GLOBAL_RELATIVE_ALT_INT (6).
    GlobalRelativeAltInt,
}

impl Frame {
    /// The frame of a MAV_FRAME number.
    pub fn from_id(id: u8) -> Option<Frame> {
        Some(match id {
            0 => Frame::Global,
            1 => Frame::LocalNed,
            2 => Frame::Mission,
            3 => Frame::GlobalRelativeAlt,
            5 => Frame::GlobalInt,
            6 => Frame::GlobalRelativeAltInt,
            _ => return None,
        })
    }

    /// Latitude/longitude frames.
    pub fn is_global(self) -> bool {
        !matches!(self, Frame::LocalNed | Frame::Mission)
    }
}

/// The commands a mission may hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// MAV_CMD_NAV_WAYPOINT (16): param1 hold (s), param2 acceptance radius (m), param4
    /// yaw (deg, NaN = along track).
    Waypoint,
    /// MAV_CMD_NAV_LOITER_UNLIM (17): go there and hold.
    LoiterUnlim,
    /// MAV_CMD_NAV_LOITER_TURNS (18): param1 turns (> 0), param3 radius (m; positive
    /// clockwise, negative counter-clockwise), about its position at its depth.
    LoiterTurns,
    /// MAV_CMD_NAV_LOITER_TIME (19): go there, hold param1 s.
    LoiterTime,
    /// MAV_CMD_NAV_RETURN_TO_LAUNCH (20): back to the start point, then surface.
    ReturnToLaunch,
    /// MAV_CMD_NAV_LAND (21): to its latitude and longitude first when it has them
    /// (not both 0), level, then surface.
    Land,
    /// MAV_CMD_NAV_DELAY (93): hold param1 s.
    Delay,
    /// MAV_CMD_CONDITION_YAW (115): param1 angle (deg), param3 direction, param4 relative.
    ConditionYaw,
    /// MAV_CMD_DO_JUMP (177): param1 target sequence, param2 repeat count (-1 forever).
    Jump,
    /// MAV_CMD_DO_CHANGE_SPEED (178): param2 speed (m/s, -1 no change).
    ChangeSpeed,
}

impl Command {
    /// The command of a MAV_CMD number.
    pub fn from_id(id: u16) -> Option<Command> {
        Some(match id {
            16 => Command::Waypoint,
            17 => Command::LoiterUnlim,
            18 => Command::LoiterTurns,
            19 => Command::LoiterTime,
            20 => Command::ReturnToLaunch,
            21 => Command::Land,
            93 => Command::Delay,
            115 => Command::ConditionYaw,
            177 => Command::Jump,
            178 => Command::ChangeSpeed,
            _ => return None,
        })
    }

    /// The MAV_CMD number.
    pub fn id(self) -> u16 {
        match self {
            Command::Waypoint => 16,
            Command::LoiterUnlim => 17,
            Command::LoiterTurns => 18,
            Command::LoiterTime => 19,
            Command::ReturnToLaunch => 20,
            Command::Land => 21,
            Command::Delay => 93,
            Command::ConditionYaw => 115,
            Command::Jump => 177,
            Command::ChangeSpeed => 178,
        }
    }

    /// Items that fly to a position of their own.
    pub fn has_position(self) -> bool {
        matches!(
            self,
            Command::Waypoint | Command::LoiterUnlim | Command::LoiterTime | Command::LoiterTurns
        )
    }
}

/// A MAV_MISSION_RESULT, as the daemon reports it in MISSION_ACK.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionResult {
    /// MAV_MISSION_ACCEPTED.
    Accepted,
    /// MAV_MISSION_ERROR.
    Error,
    /// MAV_MISSION_UNSUPPORTED_FRAME.
    UnsupportedFrame,
    /// MAV_MISSION_UNSUPPORTED.
    Unsupported,
    /// MAV_MISSION_NO_SPACE.
    NoSpace,
    /// MAV_MISSION_INVALID_PARAM1.
    InvalidParam1,
    /// MAV_MISSION_INVALID_PARAM2.
    InvalidParam2,
    /// MAV_MISSION_INVALID_PARAM3.
    InvalidParam3,
    /// MAV_MISSION_INVALID_PARAM4.
    InvalidParam4,
    /// MAV_MISSION_INVALID_PARAM5_X.
    InvalidParam5X,
    /// MAV_MISSION_INVALID_PARAM6_Y.
    InvalidParam6Y,
    /// MAV_MISSION_INVALID_PARAM7.
    InvalidParam7,
    /// MAV_MISSION_INVALID_SEQUENCE.
    InvalidSequence,
    /// MAV_MISSION_DENIED.
    Denied,
    /// MAV_MISSION_OPERATION_CANCELLED.
    OperationCancelled,
}

impl Item {
    /// The typed command, if supported.
    pub fn kind(&self) -> Option<Command> {
        Command::from_id(self.command)
    }
}
