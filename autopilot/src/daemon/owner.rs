//! The ownership gate of ground-station input ([`Ownership`](super::ownership::Ownership)):
//! with `SYSID_ENFORCE` on, what would change the vehicle's state from a station other
//! than `SYSID_MYGCS` is refused, answered as its protocol allows, said and counted.

use mission::items::MissionResult;
use mission::protocol::{In, MissionType, Out as MissionOut};

use super::core::Autopilot;
use super::io::{Dest, GcsInput, LinkId, Out, Severity};
use super::ownership::changes_state;
use super::params::ParamErrorCode;

impl Autopilot {
    /// Whether `input` from `source` on `link` is refused for not coming from the owner
    /// (then it has been answered; nothing changed).
    pub(super) fn refused_not_owner(
        &mut self,
        link: LinkId,
        source: (u8, u8),
        input: &GcsInput,
    ) -> bool {
        if !changes_state(input) {
            return false;
        }
        let (owner, enforce) = (self.settings.gcs.owner, self.settings.gcs.enforce);
        if self.ownership.allows(source.0, owner, enforce) {
            return false;
        }
        let what = match input {
            GcsInput::Command(req) => {
                self.ack(link, source, req.cmd, super::commands::AckResult::Denied);
                "command"
            }
            GcsInput::SetMode { ack, .. } => {
                self.ack(link, source, *ack, super::commands::AckResult::Denied);
                "mode change"
            }
            GcsInput::ParamSet { id, .. } => {
                self.send(
                    Dest::Link(link),
                    Out::ParamError {
                        id: id.clone(),
                        index: -1,
                        error: ParamErrorCode::PermissionDenied,
                        target: source,
                    },
                );
                // The unchanged value too, for the clients that compare it.
                if let Some(i) = self.params.index_of(id) {
                    let out = self.param_value(i);
                    self.send(Dest::Link(link), out);
                }
                "PARAM_SET"
            }
            GcsInput::Mission(In::Count { mission_type, .. } | In::ClearAll { mission_type }) => {
                self.deny_mission(link, source, *mission_type);
                "mission change"
            }
            // An item with no upload of its own: dropped.
            GcsInput::Mission(_) => return true,
            GcsInput::Setpoint(_) | GcsInput::Sticks(_) => "setpoint",
            _ => "change",
        };
        self.say(
            Severity::Warning,
            format!(
                "{what} from system {} refused: SYSID_ENFORCE, the owner is {owner}",
                source.0
            ),
        );
        true
    }

    fn deny_mission(&mut self, link: LinkId, source: (u8, u8), mission_type: MissionType) {
        let opaque_id = self.mission().opaque_id;
        self.send(
            Dest::Link(link),
            Out::Mission {
                target: source,
                msg: MissionOut::Ack {
                    result: MissionResult::Denied,
                    opaque_id,
                    mission_type,
                },
            },
        );
    }

    /// Inputs refused so far for not coming from the owner (SYSID_ENFORCE).
    pub fn not_owner_refusals(&self) -> u64 {
        self.ownership.refused()
    }
}
