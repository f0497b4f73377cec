//! What the simulator session counts (the exit summary's `stats`).

use serde::Serialize;

/// What the session counted.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Stats {
    /// Client connections accepted.
    pub connections: u64,
    /// Client disconnections.
    pub disconnections: u64,
    /// Measurements sent (resends included).
    pub measurements_sent: u64,
    /// Measurements sent again (reconnection or lost datagram).
    pub resends: u64,
    /// Controls that answered a measurement (lockstep) or were applied (realtime).
    pub controls_applied: u64,
    /// Controls older than the latest measurement, ignored.
    pub controls_stale: u64,
    /// Controls received while no measurement was awaiting an answer, ignored.
    pub controls_unsolicited: u64,
    /// Controls received before the client's first HEARTBEAT, ignored.
    pub controls_before_heartbeat: u64,
    /// Controls without the lockstep flag while in lockstep (applied anyway).
    pub controls_without_lockstep_flag: u64,
    /// Realtime: sensor periods skipped because the process fell behind the wall clock.
    pub periods_skipped: u64,
    /// Paced lockstep: restarts of the pacing origin after falling more than
    /// [`MAX_PACE_LAG`](crate::session::MAX_PACE_LAG) behind the schedule.
    pub pace_restarts: u64,
    /// Battery states sent.
    pub battery_sent: u64,
}
