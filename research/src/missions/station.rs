//! The ground station and the I/O layer of an in-process flight: the daemon's core
//! (`autopilot::daemon::Autopilot`) given the inputs a ground station sends (heartbeat,
//! mission upload through the mission protocol, arm, mode), and its outputs drained as
//! the daemon's I/O layer does (every parameter and mission write reported done).

use std::time::Duration;

use autopilot::daemon::Autopilot;
use autopilot::daemon::commands::{AckResult, Command, CommandId, CommandRequest};
use autopilot::daemon::io::{GcsInput, Out};
use autopilot::daemon::modes::FlightMode;
use mission::executor::State;
use mission::home::to_wire;
use mission::items::{Item, MissionResult};
use mission::protocol::{In, MissionType, Out as MOut};
use mission::{HomeItem, Numbering, Origin};

/// The ground station's (system, component): pymavlink's and QGroundControl's 255, the
/// configured owner (SYSID_MYGCS), so that its heartbeat keeps the GCS failsafe off.
pub const GCS: (u8, u8) = (255, 190);
/// MAV_CMD_COMPONENT_ARM_DISARM.
const ARM_DISARM: u16 = 400;
/// MAV_CMD_DO_SET_MODE.
const DO_SET_MODE: u16 = 176;

/// What the daemon said that a campaign reads.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Heard {
    /// MISSION_ITEM_REACHED, wire sequences (items from 1), in order.
    pub reached: Vec<u16>,
    /// STATUSTEXTs.
    pub texts: Vec<String>,
    /// A MISSION_CURRENT said the mission is complete.
    pub complete: bool,
}

/// The core and what it sent.
#[derive(Debug)]
pub struct Station {
    /// The daemon's core.
    pub ap: Autopilot,
    outs: Vec<Out>,
    /// Everything heard since the last [`Station::take`].
    heard: Heard,
}

impl Station {
    /// A ground station talking to `ap`.
    pub fn new(ap: Autopilot) -> Station {
        Station {
            ap,
            outs: Vec::new(),
            heard: Heard::default(),
        }
    }

    /// What was heard since the last call.
    pub fn take(&mut self) -> Heard {
        std::mem::take(&mut self.heard)
    }

    /// Drains the core's outputs as the I/O layer does: parameter and mission writes
    /// reported done, messages collected.
    pub fn drain(&mut self) {
        while let Some(snapshot) = self.ap.poll_persist() {
            self.ap.handle_persisted(snapshot.generation, Ok(()));
        }
        while self.ap.poll_persist_mission().is_some() {
            self.ap.handle_mission_persisted(Ok(()));
        }
        while let Some((_, o)) = self.ap.poll_transmit() {
            match &o {
                Out::ItemReached { seq } => self.heard.reached.push(*seq),
                Out::StatusText { text, .. } => self.heard.texts.push(text.clone()),
                Out::MissionCurrent(p) => self.heard.complete |= p.state == Some(State::Complete),
                Out::Mission { .. } | Out::CommandAck { .. } => self.outs.push(o),
                _ => {}
            }
        }
    }

    /// One input from the ground station at wall time `now`, outputs drained.
    pub fn send(&mut self, input: GcsInput, now: Duration) {
        self.ap.handle_gcs(1, GCS, input, now);
        self.drain();
    }

    /// A GCS HEARTBEAT.
    pub fn heartbeat(&mut self, now: Duration) {
        self.send(GcsInput::Heartbeat { gcs: true }, now);
    }

    fn command(&mut self, id: u16, command: Command, now: Duration) -> Option<AckResult> {
        self.outs.clear();
        self.send(
            GcsInput::Command(CommandRequest {
                cmd: CommandId(id),
                command,
                params: [0.0; 7],
                confirmation: 0,
            }),
            now,
        );
        self.outs.iter().find_map(|o| match o {
            Out::CommandAck { cmd, result, .. } if cmd.0 == id => Some(*result),
            _ => None,
        })
    }

    /// MAV_CMD_COMPONENT_ARM_DISARM, arm, not forced.
    pub fn arm(&mut self, now: Duration) -> Option<AckResult> {
        let arm = Command::ArmDisarm {
            arm: true,
            force: false,
        };
        self.command(ARM_DISARM, arm, now)
    }

    /// MAV_CMD_DO_SET_MODE to `mode`.
    pub fn set_mode(&mut self, mode: FlightMode, now: Duration) -> Option<AckResult> {
        let custom_mode = Some(mode.custom_mode());
        self.command(DO_SET_MODE, Command::SetMode { custom_mode }, now)
    }

    /// Uploads `items` (stored form) through the mission protocol, after a planned home
    /// at `origin` (item 0, as QGroundControl sends it), answering every request;
    /// returns the MISSION_ACK's result and the STATUSTEXTs sent meanwhile.
    pub fn upload(
        &mut self,
        items: &[Item],
        origin: Origin,
        now: Duration,
    ) -> (MissionResult, Vec<String>) {
        let mut wire = vec![HomeItem::at_origin(origin).item()];
        wire.extend(items.iter().copied().map(to_wire));
        self.outs.clear();
        let texts_before = self.heard.texts.len();
        self.send(
            GcsInput::Mission(In::Count {
                count: wire.len() as u16,
                mission_type: MissionType::Mission,
                numbering: Numbering::HomeAtZero,
            }),
            now,
        );
        let result = loop {
            let mut next = None;
            let mut ack = None;
            for o in self.outs.drain(..) {
                if let Out::Mission { msg, .. } = o {
                    match msg {
                        MOut::Request { seq } => next = Some(seq),
                        MOut::Ack { result, .. } => ack = Some(result),
                        _ => {}
                    }
                }
            }
            if let Some(a) = ack {
                break a;
            }
            // No request and no answer: the protocol stalled (counted as refused).
            let Some(item) = next.and_then(|seq| wire.get(seq as usize).map(|it| (seq, *it)))
            else {
                break MissionResult::Error;
            };
            self.send(
                GcsInput::Mission(In::Item {
                    seq: item.0,
                    item: item.1,
                    mission_type: MissionType::Mission,
                }),
                now,
            );
        };
        (result, self.heard.texts[texts_before..].to_vec())
    }
}
