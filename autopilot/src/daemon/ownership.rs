//! [`Ownership`]: which ground station owns the vehicle, as ArduPilot's `SYSID_MYGCS`
//! and `SYSID_ENFORCE` do it.
//!
//! * Only the owner's HEARTBEAT (system id `SYSID_MYGCS`, 255 by default: QGroundControl's,
//!   MAVProxy's and pymavlink's) keeps the GCS failsafe off; another station's does not.
//! * With `SYSID_ENFORCE` = 1, what changes the vehicle's state is accepted from the
//!   owner only ([`changes_state`]): commands but the read-only requests, mode changes,
//!   setpoints (guided items too), sticks, PARAM_SET, mission uploads, clears and current-item changes, home
//!   and origin. Reads (parameters, missions, messages on request) stay open to anyone,
//!   so a second station can watch. A refusal answers as the protocol allows (COMMAND_ACK
//!   DENIED, PARAM_ERROR PERMISSION_DENIED, MISSION_ACK DENIED) with a STATUSTEXT, and
//!   is counted; a refused setpoint or stick input is dropped and counted.

use mission::protocol::In;

use super::commands::Command;
use super::io::GcsInput;

/// Whether `input` changes the vehicle's state (what `SYSID_ENFORCE` keeps to the owner).
pub fn changes_state(input: &GcsInput) -> bool {
    match input {
        GcsInput::Command(req) => !matches!(
            req.command,
            Command::RequestMessage { .. }
                | Command::RequestCapabilities
                | Command::RequestProtocolVersion
                | Command::RequestModes { .. }
        ),
        GcsInput::SetMode { .. }
        | GcsInput::Setpoint(_)
        | GcsInput::GlobalSetpoint(_)
        | GcsInput::GuidedItem(_)
        | GcsInput::Sticks(_)
        | GcsInput::ParamSet { .. }
        | GcsInput::MissionSetCurrent { .. }
        | GcsInput::SetOrigin(_)
        | GcsInput::SetHome(_) => true,
        GcsInput::Mission(m) => {
            matches!(m, In::Count { .. } | In::Item { .. } | In::ClearAll { .. })
        }
        _ => false,
    }
}

/// The owner and what was refused for not being it.
#[derive(Debug, Default)]
pub struct Ownership {
    refused: u64,
}

impl Ownership {
    /// Whether `system` may change the vehicle's state, given the owner and whether
    /// ownership is enforced; counts a refusal.
    pub(super) fn allows(&mut self, system: u8, owner: u32, enforce: bool) -> bool {
        let ok = !enforce || u32::from(system) == owner;
        self.refused += u64::from(!ok);
        ok
    }

    /// Inputs refused so far for not coming from the owner.
    pub fn refused(&self) -> u64 {
        self.refused
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daemon::commands::{CommandId, CommandRequest};

    fn command(command: Command) -> GcsInput {
        GcsInput::Command(CommandRequest {
            cmd: CommandId(0),
            command,
            params: [0.0; 7],
            confirmation: 0,
        })
    }

    #[test]
    fn reads_stay_open_and_changes_are_the_owners() {
        assert!(!changes_state(&command(Command::RequestCapabilities)));
        assert!(!changes_state(&GcsInput::ParamRequestList));
        assert!(!changes_state(&GcsInput::Heartbeat { gcs: true }));
        assert!(changes_state(&command(Command::Land)));
        assert!(changes_state(&GcsInput::ParamSet {
            id: "X".into(),
            value: 1.0
        }));
        let mut o = Ownership::default();
        assert!(o.allows(7, 255, false), "not enforced");
        assert!(o.allows(255, 255, true));
        assert!(!o.allows(7, 255, true));
        assert_eq!(o.refused(), 1);
    }
}
