//! [`Denial`]: why the autopilot refuses a request (arming, a mode change, a mission
//! start, a mission item, CONDITION_YAW, DO_CHANGE_SPEED, a message interval, a mission
//! load). The text is the reason ground stations read: a denied command's STATUSTEXT
//! is `<what> denied: <reason>` (WARNING).

use std::time::Duration;

use mission::items::MissionResult;

use super::commands::BadParam;
use super::modes::FlightMode;

/// Why a request is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Denial {
    /// Arming without a live plant link.
    #[error("plant link down (no measurements)")]
    PlantLinkDown,
    /// Arming before the estimate converged.
    #[error("estimate not converged")]
    NotConverged,
    /// Arming while the navigator on the sensor suite is not fit to fly: what it lacks.
    #[error("navigation not ready: {0}")]
    NavigationNotReady(&'static str),
    /// A mode that needs a position while the navigator's position is lost (ArduSub:
    /// "requires position").
    #[error("{} requires a position: the navigator's position is lost", .0.name())]
    PositionLost(FlightMode),
    /// A mode that holds depth while the depth is lost.
    #[error("{} requires the depth: the depth is lost", .0.name())]
    DepthLost(FlightMode),
    /// An ArduSub custom mode number that is not a mode.
    #[error("unknown mode {0}{hint}", hint = px4_hint(*.0))]
    UnknownMode(u32),
    /// A mode change without the custom-mode flag.
    #[error("only custom (ArduSub) modes are supported")]
    NotCustomMode,
    /// AVAILABLE_MODES of an index beyond the modes.
    #[error("mode {index} of {count}")]
    NoSuchMode {
        /// Asked for (1-based).
        index: u8,
        /// Modes offered.
        count: u8,
    },
    /// Arming after the battery reached its critical level.
    #[error("battery critical: replace or charge it, then restart")]
    BatteryCritical,
    /// Arming while battery readings have stopped.
    #[error("battery data lost")]
    BatteryLost,
    /// HOME_POSITION asked for before a home is set.
    #[error("no home yet: it is set at arming, or by MAV_CMD_DO_SET_HOME")]
    NoHome,
    /// DO_SET_HOME with a place but no origin to place it about.
    #[error("no origin to place home about: set one with SET_GPS_GLOBAL_ORIGIN")]
    NoOrigin,
    /// DO_SET_HOME with a latitude, longitude or altitude that is not one.
    #[error("{lat} {lon} {alt} m is not a latitude, longitude and altitude")]
    NotAPlace {
        /// Latitude (deg).
        lat: f64,
        /// Longitude (deg).
        lon: f64,
        /// Altitude (m).
        alt: f64,
    },
    /// RTL before a home is set.
    #[error("no home to return to: it is set at arming, or by MAV_CMD_DO_SET_HOME")]
    NoHomeToReturn,
    /// AUTO without a stored mission.
    #[error("AUTO needs a mission: none is stored")]
    AutoWithoutMission,
    /// A mode that holds a position, before any measurement.
    #[error("{} needs a position estimate: no measurement yet", .0.name())]
    NeedsEstimate(FlightMode),
    /// A mission command without a stored mission.
    #[error("no mission stored")]
    NoMission,
    /// A mission item number beyond the mission.
    #[error("item {seq} does not exist ({total} items)")]
    NoSuchItem {
        /// The item asked for.
        seq: u16,
        /// Items stored.
        total: u16,
    },
    /// A mission item refused by the upload checks (a load at start, a restore).
    #[error("item {seq}: {result:?}")]
    BadItem {
        /// The item.
        seq: u16,
        /// What an upload of it would have been answered.
        result: MissionResult,
    },
    /// CONDITION_YAW with a non-finite angle or direction.
    #[error("angle is not a number")]
    AngleNotANumber,
    /// CONDITION_YAW in a mode that does not hold heading.
    #[error("{} does not hold heading", .0.name())]
    NoHeadingHold(FlightMode),
    /// CONDITION_YAW before there is a reference.
    #[error("no position estimate yet")]
    NoReference,
    /// DO_CHANGE_SPEED of an unknown speed type.
    #[error("speed type {0} is unknown")]
    UnknownSpeedType(u32),
    /// DO_CHANGE_SPEED with a value that is not a speed (m/s).
    #[error("{0} m/s is not a speed (>= 0.001, or -1 for no change)")]
    NotASpeed(f64),
    /// DO_CHANGE_SPEED above the vehicle's top speed.
    #[error("{speed} m/s is above the top {axis} speed {max} m/s")]
    AboveTopSpeed {
        /// Asked for (m/s).
        speed: f64,
        /// "horizontal" or "vertical".
        axis: &'static str,
        /// The top speed (m/s).
        max: f64,
    },
    /// SET_MESSAGE_INTERVAL refused by the telemetry scheduler.
    #[error("message {id}: {reason}")]
    Interval {
        /// The message id as received.
        id: u32,
        /// The scheduler's reason.
        reason: String,
    },
    /// REQUEST_MESSAGE for a message that went out less than its gap ago.
    #[error("sent {} ms ago (at most every {} ms)", .since.as_millis(), .gap.as_millis())]
    TooSoon {
        /// Since it went out (wall time).
        since: Duration,
        /// The shortest gap between two on request.
        gap: Duration,
    },
    /// A command parameter that does not decode.
    #[error("{0}")]
    BadParam(BadParam),
    /// MAV_CMD_DO_REPOSITION outside GUIDED without the flag that switches to it.
    #[error("not in GUIDED, and param2 does not set MAV_DO_REPOSITION_FLAGS_CHANGE_MODE (1)")]
    RepositionNotGuided,
    /// A global target in a frame the daemon does not read.
    #[error(
        "frame {0} is not read: MAV_FRAME_GLOBAL, GLOBAL_RELATIVE_ALT or their _INT forms (altitude negative below the surface)"
    )]
    UnsupportedFrame(u8),
    /// A global target without an origin to place it about.
    #[error("no origin to place the target about: set one with SET_GPS_GLOBAL_ORIGIN")]
    NoOriginForTarget,
    /// A global target at latitude and longitude 0, 0 (ArduPilot's "no place").
    #[error("latitude and longitude 0, 0: no place given")]
    NoPlace,
    /// A target sent disarmed (arming restarts the reference and forgets it).
    #[error("disarmed: arm first (arming restarts the reference)")]
    NotArmed,
    /// A guided item (MISSION_ITEM with current 2) outside GUIDED.
    #[error("not in GUIDED (a guided item is GUIDED's target, as ArduSub takes it)")]
    GuidedItemNotGuided,
    /// A guided item that is not a waypoint.
    #[error("command {0} is not NAV_WAYPOINT (16)")]
    GuidedItemCommand(u16),
    /// A target beyond the limits (setpoint_check's reason).
    #[error("{0}")]
    Target(String),
}

/// Names PX4's encoding when a custom mode looks like it (main mode in bits 16-23, sub
/// mode in bits 24-31), so that a client speaking PX4 learns why.
fn px4_hint(n: u32) -> String {
    let (main, sub) = ((n >> 16) & 0xff, n >> 24);
    if n & 0xffff == 0 && main != 0 {
        format!(
            " (PX4's encoding of main mode {main}, sub mode {sub}?): this autopilot takes ArduSub's numbers"
        )
    } else {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texts() {
        assert_eq!(
            Denial::NeedsEstimate(FlightMode::PosHold).to_string(),
            "POSHOLD needs a position estimate: no measurement yet"
        );
        assert_eq!(
            Denial::AboveTopSpeed {
                speed: 3.5,
                axis: "vertical",
                max: 1.0
            }
            .to_string(),
            "3.5 m/s is above the top vertical speed 1 m/s"
        );
        assert_eq!(
            Denial::TooSoon {
                since: Duration::from_millis(12),
                gap: Duration::from_millis(20)
            }
            .to_string(),
            "sent 12 ms ago (at most every 20 ms)"
        );
        assert_eq!(
            Denial::NoHomeToReturn.to_string(),
            "no home to return to: it is set at arming, or by MAV_CMD_DO_SET_HOME"
        );
        assert_eq!(
            Denial::BadItem {
                seq: 2,
                result: MissionResult::InvalidParam1
            }
            .to_string(),
            "item 2: InvalidParam1"
        );
    }
}
