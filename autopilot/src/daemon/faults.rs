//! Thruster faults in the daemon: the detector in the loop, its declarations as
//! STATUSTEXT, reallocation over the healthy part, the wrench limits that follow.

use model::{THRUSTERS, Vector4, Vector6};

use crate::alloc::Allocation;
use crate::fdi::{Diagnosis, Kind};

use super::bridge::Severity;
use super::core::Autopilot;

/// "3", "5 or 6", "1, 4 or 6" (thrusters numbered from 1).
pub fn names(mask: u8) -> String {
    let v: Vec<String> = (0..THRUSTERS)
        .filter(|k| mask & (1 << k) != 0)
        .map(|k| (k + 1).to_string())
        .collect();
    match v.len() {
        0 => String::new(),
        1 => v[0].clone(),
        n => format!("{} or {}", v[..n - 1].join(", "), v[n - 1]),
    }
}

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
        self.fdi.effectiveness().iter().any(|e| *e < 1.0)
    }

    /// The fault detector's last test (diagnostics).
    pub fn fdi_test(&self) -> crate::fdi::Test {
        *self.fdi.last_test()
    }

    /// The effectiveness believed for each thruster (0..1).
    pub fn thruster_effectiveness(&self) -> Vector6 {
        *self.fdi.effectiveness()
    }

    /// One control period: the detector takes in the measurement; declarations are
    /// reported and, with FD_REALLOC, the allocation changes.
    pub(super) fn fdi_step(&mut self, t: f64, y: &Vector4, dt: f64) {
        let s = self.settings.fdi;
        if s.reset {
            self.settings.fdi.reset = false;
            let was = self.fault_active();
            self.fdi.reset();
            self.apply_effectiveness();
            if was {
                self.say(
                    Severity::Notice,
                    "Thruster faults reset: all thrusters in use",
                );
            }
        }
        if !s.enabled {
            return;
        }
        self.fdi.step(t, y, dt);
        while let Some(d) = self.fdi.poll_event() {
            let (severity, text) = text(&d);
            self.say(severity, text);
            self.apply_effectiveness();
        }
    }

    /// The allocation with the detector's null-space probe added (FD_PROBE > 0).
    pub(super) fn fdi_probe(&self, t: f64, a: Allocation) -> Allocation {
        if self.settings.fdi.enabled && self.settings.fdi.probe > 0.0 {
            self.allocator.add_within_limits(&a, &self.fdi.probe(t))
        } else {
            a
        }
    }

    /// What the allocation used after the last step, for the detector.
    pub(super) fn fdi_applied(&mut self, thrust: &Vector6) {
        self.fdi.applied(thrust);
    }

    /// The allocation follows the estimates when reallocation is on, and the wrench
    /// limits follow the allocation.
    pub(super) fn apply_effectiveness(&mut self) {
        let e = if self.settings.fdi.reallocate {
            *self.fdi.effectiveness()
        } else {
            Vector6::repeat(1.0)
        };
        if *self.allocator.effectiveness_scale() != e {
            self.allocator.set_effectiveness(&e);
            self.axis_limits = super::core::axis_limits(&self.allocator);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thrusters_are_named_from_one() {
        assert_eq!(names(0b000100), "3");
        assert_eq!(names(0b110000), "5 or 6");
        assert_eq!(names(0b101001), "1, 4 or 6");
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
