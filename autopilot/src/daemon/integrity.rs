//! What the daemon does about bad measurements and bad outputs: reports for the gate's
//! refusals, the hold after a position jump, navigation loss, and the last guard before
//! the thrusters.
//!
//! * A refused measurement is counted (`Gate::counts`, NAMED_VALUE_FLOAT `NAV_REJ`),
//!   clears the SYS_STATUS sensor-health bit for a second, and is reported by a
//!   STATUSTEXT at most once per
//!   [`REPORT_EVERY`](super::navigation::REPORT_EVERY) seconds of vehicle time.
//! * A position jump the gate takes as the sensor's new truth shifts the estimate; AUTO,
//!   GUIDED and RTL, whose targets were in the old frame, become POSHOLD; every mode's
//!   reference restarts from the shifted estimate, so the vehicle holds where it is.
//! * Navigation lost (refusals for `NAV_TIMEOUT`), a non-finite or out-of-range thruster
//!   command, a non-finite estimate, or a control step the controller refused: zero
//!   thrust, disarmed, HEARTBEAT EMERGENCY and a CRITICAL STATUSTEXT with the reason,
//!   until the next arming. The estimate restarts, so arming is possible again once it
//!   has converged.

use model::Vector4;

use control::gate::Refusal;

use super::core::Autopilot;
use super::io::{Actuation, BadMeasurement, Severity};
use super::modes::FlightMode;

impl Autopilot {
    /// Counts and reports a refused measurement.
    pub(super) fn refused(&mut self, why: Refusal) {
        if let Some(n) = self.nav.refusal_report_due() {
            self.say(
                Severity::Warning,
                format!("Measurement refused: {why} ({n})"),
            );
        }
    }

    /// A measurement the decoder refused (not finite, wrong frame): counted, reported,
    /// and answered with the previous thrust in lockstep. The plant-link timeout is not
    /// reset, so a sensor that only sends such frames is a lost plant link.
    pub fn handle_bad_measurement(
        &mut self,
        e: BadMeasurement,
        time_usec: u64,
    ) -> Option<Actuation> {
        self.nav.count_bad_measurement();
        self.refused(match e {
            BadMeasurement::NotFinite => Refusal::NotFinite,
            BadMeasurement::Frame => Refusal::Frame,
        });
        self.nav.hold_answer(time_usec)
    }

    /// The position sensor jumped by `d` (m, rad) for good: the estimate follows it and
    /// the vehicle holds where it is.
    pub(super) fn position_jumped(&mut self, t: f64, d: &Vector4) {
        self.nav.shift(t, d);
        let horizontal = d[0].hypot(d[1]);
        self.say(
            Severity::Critical,
            // At most 48 characters; + 0.0 turns -0.0 into 0.0.
            format!(
                "Position jumped {:.1} m, dz {:+.1} m: holding",
                horizontal.min(9999.0),
                d[2].clamp(-9999.0, 9999.0) + 0.0
            ),
        );
        let mode = match self.mode() {
            FlightMode::Auto | FlightMode::Guided | FlightMode::Rtl => FlightMode::PosHold,
            m => m,
        };
        // Every mode's reference restarts from the shifted estimate.
        self.enter_mode(mode, t);
    }

    /// Navigation is lost: measurements have been refused for `NAV_TIMEOUT`.
    pub(super) fn navigation_lost(&mut self, why: Refusal) {
        self.trip(format!("Navigation lost ({why})"));
    }

    /// The last guard: an actuation with a non-finite or out-of-range command, or a
    /// non-finite estimate, is never sent.
    pub(super) fn guard(&mut self, act: Actuation) -> Actuation {
        let bad_command = act.commands.iter().any(|c| !c.is_finite() || c.abs() > 1.0);
        let bad_estimate = !self.nav.estimate_finite();
        if !bad_command && !bad_estimate {
            return act;
        }
        self.trip(if bad_command {
            "Thruster command out of range".to_string()
        } else {
            "Estimate not finite".to_string()
        });
        Actuation {
            commands: [0.0; 6],
            armed: false,
            ..act
        }
    }

    /// Zero thrust, disarmed, EMERGENCY with `reason` until the next arming; the
    /// estimate restarts.
    pub(super) fn trip(&mut self, reason: String) {
        let text = format!("{reason}: thrusters off, disarmed");
        self.failsafes.trip();
        self.forget_estimate();
        self.say(Severity::Critical, text);
    }
}
