//! Thruster faults in the daemon: the detector in the loop, its declarations as
//! STATUSTEXT, reallocation over the healthy part, the wrench limits that follow, and
//! the mission's leg speeds that follow them (said after each declaration).

use model::Vector6;

use control::fdi::{Diagnosis, Kind, names};

use super::core::Autopilot;
use super::io::Severity;

/// The STATUSTEXT of a declaration, with its severity: at most 50 characters, one
/// message, e.g. `Thruster 3 fault: 24% effective (t=15.21s)`; several thrusters named
/// ("5 or 6") cannot be told apart by the measurements. A loss the cascade guard
/// refused names no thruster (`Fault detector: inconsistent, ignored`): nothing was
/// switched off.
pub fn text(d: &Diagnosis) -> (Severity, String) {
    let who = names(d.thrusters);
    let pct = (d.effectiveness * 100.0).round();
    let at = d.at;
    match d.kind {
        Kind::Fault => (
            Severity::Warning,
            format!("Thruster {who} fault: {pct}% effective (t={at:.2}s)"),
        ),
        Kind::Dead => (
            Severity::Critical,
            format!("Thruster {who} dead: switched off (t={at:.2}s)"),
        ),
        Kind::Recovered => (
            Severity::Notice,
            format!("Thruster {who} recovered (t={at:.2}s)"),
        ),
        Kind::Ambiguous => (
            Severity::Warning,
            format!("Thruster fault in {who}: unclear (t={at:.2}s)"),
        ),
        Kind::Inconsistent => (
            Severity::Critical,
            format!("Fault detector: inconsistent, ignored (t={at:.2}s)"),
        ),
    }
}

impl Autopilot {
    /// Whether a thruster is believed faulty.
    pub fn fault_active(&self) -> bool {
        self.nav.fault_active()
    }

    /// The effectiveness believed for each thruster (0..1).
    pub fn thruster_effectiveness(&self) -> Vector6 {
        self.nav.effectiveness()
    }

    /// An operator's reset (FD_RESET) takes effect before the next step: every
    /// thruster healthy again.
    pub(super) fn take_fault_reset(&mut self) {
        if !self.settings.fdi.reset {
            return;
        }
        self.settings.fdi.reset = false;
        let was = self.fault_active();
        self.nav.reset_faults();
        self.relimit();
        if was {
            self.say(
                Severity::Notice,
                "Thruster faults reset: all thrusters in use",
            );
        }
    }

    /// The detector's declarations of the last step, as STATUSTEXT; the wrench limits
    /// follow the allocation.
    pub(super) fn report_faults(&mut self) {
        let mut declared = false;
        while let Some(d) = self.nav.poll_fault() {
            let (severity, text) = text(&d);
            self.say(severity, text);
            declared = true;
        }
        if declared {
            self.relimit();
            let r = self.reach();
            let text = format!(
                "Legs now up to {:.2} m/s, climb {:.2}, descent {:.2}",
                r.xy.min(self.settings.mission.speed),
                r.up.min(self.settings.reference.max_speed_z),
                r.down.min(self.settings.reference.max_speed_z),
            );
            self.say(Severity::Info, text);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declarations_fit_one_statustext() {
        let d = Diagnosis {
            kind: Kind::Fault,
            thrusters: 0b110000,
            effectiveness: 0.4,
            onset: 12.0,
            at: 1234.5,
            statistic: 99.0,
        };
        for kind in [
            Kind::Fault,
            Kind::Dead,
            Kind::Recovered,
            Kind::Ambiguous,
            Kind::Inconsistent,
        ] {
            let (_, t) = text(&Diagnosis { kind, ..d });
            assert!(t.len() <= 50, "{t:?} is {} characters", t.len());
        }
    }
}
