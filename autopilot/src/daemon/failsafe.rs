//! [`Failsafes`]: whether the vehicle is armed, and the latches that say why it may not
//! be.
//!
//! * Arming clears the GCS failsafe and the EMERGENCY latch, and starts the GCS
//!   heartbeat timeout afresh.
//! * A trip (the last guard, navigation lost, a refused control step) disarms and
//!   latches EMERGENCY until the next arming.
//! * The plant link is lost when no measurement came for `FS_PLANT_TIMEOUT` (wall time):
//!   disarmed, EMERGENCY while it lasts; the next measurement recovers it (still
//!   disarmed).
//! * The GCS failsafe trips when, armed in a mode that needs a ground station, no GCS
//!   heartbeat came for `FS_GCS_TIMEOUT` (wall time) since the later of the last
//!   heartbeat and the arming; the next heartbeat clears it.
//!
//! * Flying on the sensor suite's fused estimate, the position and depth failsafes
//!   (FS_EKF_ACTION, FS_DEPTH_ACTION) hold no latch here: `sensing::watch` follows the
//!   navigator's episodes and `step.rs` acts on them at every tick while armed.
//!
//! HEARTBEAT's system_status follows (`Failsafes::state`): EMERGENCY (plant lost or
//! latched), CRITICAL (GCS failsafe or a thruster fault), ACTIVE (armed), STANDBY.

use std::time::Duration;

use super::io::SystemState;

/// Armed, and the failsafe latches.
#[derive(Debug, Clone)]
pub struct Failsafes {
    armed: bool,
    /// Wall time of the latest arming (since start).
    armed_at: Duration,
    /// Latched by a trip until the next arming.
    emergency: bool,
    /// No measurement for `FS_PLANT_TIMEOUT`.
    plant_lost: bool,
    /// Wall time of the latest GCS heartbeat (since start).
    gcs_heartbeat: Option<Duration>,
    /// The GCS heartbeat timed out; cleared by the next heartbeat or arming.
    gcs_failsafe: bool,
}

impl Failsafes {
    /// Disarmed, no failsafe, at wall time `now`.
    pub(super) fn new(now: Duration) -> Self {
        Failsafes {
            armed: false,
            armed_at: now,
            emergency: false,
            plant_lost: false,
            gcs_heartbeat: None,
            gcs_failsafe: false,
        }
    }

    /// Armed.
    pub(super) fn armed(&self) -> bool {
        self.armed
    }

    /// The plant link is lost.
    pub(super) fn plant_lost(&self) -> bool {
        self.plant_lost
    }

    /// Arms at wall time `now`: the GCS failsafe and the EMERGENCY latch clear.
    pub(super) fn arm(&mut self, now: Duration) {
        self.armed = true;
        self.armed_at = now;
        self.gcs_failsafe = false;
        self.emergency = false;
    }

    /// Disarms; returns whether it was armed.
    pub(super) fn disarm(&mut self) -> bool {
        std::mem::replace(&mut self.armed, false)
    }

    /// Disarms and latches EMERGENCY until the next arming.
    pub(super) fn trip(&mut self) {
        self.armed = false;
        self.emergency = true;
    }

    /// The plant link timed out: disarmed.
    pub(super) fn lose_plant(&mut self) {
        self.plant_lost = true;
        self.armed = false;
    }

    /// A measurement came: returns whether the plant link was lost until now.
    pub(super) fn plant_heard(&mut self) -> bool {
        std::mem::replace(&mut self.plant_lost, false)
    }

    /// A GCS heartbeat at wall time `now`: returns whether it cleared the GCS failsafe.
    pub(super) fn gcs_heard(&mut self, now: Duration) -> bool {
        self.gcs_heartbeat = Some(now);
        std::mem::replace(&mut self.gcs_failsafe, false)
    }

    /// The GCS heartbeat timed out: the failsafe is on until the next heartbeat or arming.
    pub(super) fn lose_gcs(&mut self) {
        self.gcs_failsafe = true;
    }

    /// Wall time at which the GCS failsafe trips: armed, in a mode that `needs_gcs`, the
    /// failsafe `enabled` and not already on, `timeout` (s) after the later of the last
    /// heartbeat and the arming.
    pub(super) fn gcs_deadline(
        &self,
        enabled: bool,
        needs_gcs: bool,
        timeout: f64,
    ) -> Option<Duration> {
        (enabled && self.armed && needs_gcs && !self.gcs_failsafe).then(|| {
            self.gcs_heartbeat
                .map_or(self.armed_at, |h| h.max(self.armed_at))
                + Duration::from_secs_f64(timeout)
        })
    }

    /// HEARTBEAT's system_status, with `fault_active` when a thruster is believed
    /// faulty.
    pub(super) fn state(&self, fault_active: bool) -> SystemState {
        if self.plant_lost || self.emergency {
            SystemState::Emergency
        } else if self.gcs_failsafe || fault_active {
            SystemState::Critical
        } else if self.armed {
            SystemState::Active
        } else {
            SystemState::Standby
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: Duration = Duration::from_secs(1);

    #[test]
    fn arming_clears_the_latches() {
        let mut f = Failsafes::new(Duration::ZERO);
        f.trip();
        assert_eq!(f.state(false), SystemState::Emergency);
        f.arm(S);
        assert_eq!(f.state(false), SystemState::Active);
        assert_eq!(f.state(true), SystemState::Critical);
        assert!(f.disarm());
        assert!(!f.disarm());
        assert_eq!(f.state(false), SystemState::Standby);
    }

    #[test]
    fn the_gcs_deadline_counts_from_the_later_of_heartbeat_and_arming() {
        let mut f = Failsafes::new(Duration::ZERO);
        assert_eq!(f.gcs_deadline(true, true, 3.0), None);
        f.gcs_heard(S);
        f.arm(2 * S);
        assert_eq!(f.gcs_deadline(true, true, 3.0), Some(5 * S));
        assert_eq!(f.gcs_deadline(false, true, 3.0), None);
        assert_eq!(f.gcs_deadline(true, false, 3.0), None);
        f.gcs_heard(4 * S);
        assert_eq!(f.gcs_deadline(true, true, 3.0), Some(7 * S));
        f.lose_gcs();
        assert_eq!(f.gcs_deadline(true, true, 3.0), None);
        assert_eq!(f.state(false), SystemState::Critical);
        assert!(f.gcs_heard(8 * S));
        assert_eq!(f.state(false), SystemState::Active);
    }

    #[test]
    fn a_lost_plant_disarms_until_heard() {
        let mut f = Failsafes::new(Duration::ZERO);
        f.arm(S);
        f.lose_plant();
        assert!(!f.armed());
        assert!(f.plant_lost());
        assert_eq!(f.state(false), SystemState::Emergency);
        assert!(f.plant_heard());
        assert!(!f.plant_heard());
        assert_eq!(f.state(false), SystemState::Standby);
    }
}
