//! The MAVLink mission protocol, vehicle side, without sockets or clock.
//!
//! Inputs through [`Protocol::handle`] and [`Protocol::handle_timeout`] with the wall time
//! `now`; outputs through [`Protocol::poll_transmit`] (messages for a peer) and
//! [`Protocol::poll_event`] (the stored mission changed). Timers, as the protocol
//! specifies: 250 ms for an item the vehicle requested, 1500 ms for other answers, 5
//! retries, then the transfer fails.
//!
//! Each transfer numbers its items in the [`Numbering`] of the message that starts it
//! (`numbering` of [`In::Count`] for an upload, of [`In::RequestList`] for a download),
//! which whoever builds the [`In`] chooses (the daemon, by the ground station's
//! convention); every sequence and count of the transfer, sent or received, is in that
//! numbering, and the stored mission is the same either way:
//!
//! * [`Numbering::HomeAtZero`], ArduPilot's: sequence 0 is the home position, the
//!   stored items follow from 1, MISSION_COUNT counts both, and a DO_JUMP's target is
//!   renumbered between the two;
//! * [`Numbering::FromZero`], PX4's: sequence `i` is stored item `i`, MISSION_COUNT is
//!   the number of items, no home item.
//!
//! The transfers:
//!
//! * Upload: MISSION_COUNT, then the vehicle requests each item (MISSION_REQUEST_INT) and
//!   checks it; an item it refuses ends the upload with that error and its sequence
//!   number. Under HomeAtZero item 0 is only checked for being well formed
//!   ([`check_home`]) and is not stored: the vehicle keeps its own home, as ArduPilot
//!   does. Items out of sequence are ignored and the expected one requested again. The
//!   new mission replaces the old only after the last item, atomically; a refused,
//!   timed-out or interrupted upload leaves the old one untouched. A second peer
//!   starting an upload meanwhile is DENIED; the same peer sending a new COUNT restarts.
//!   At most [`MAX_ITEMS`] stored items, else NO_SPACE. COUNT 0 clears, and so does a
//!   HomeAtZero COUNT 1 (home only) once its item 0 is in.
//! * Download: MISSION_REQUEST_LIST, MISSION_COUNT (also with no mission: 1 under
//!   HomeAtZero, 0 under FromZero), items on request (INT or legacy), the peer's
//!   MISSION_ACK. Under HomeAtZero item 0 is the home given by [`Protocol::set_home`],
//!   else the origin of the limits on the surface, else 0, 0, 0. The items come from a
//!   snapshot taken at the request, so a download is consistent even if an upload
//!   lands meanwhile. A request from a peer with no download open is answered from the
//!   stored mission under HomeAtZero, there being no transfer to give the numbering.
//! * `mission_type` other than MISSION (fence, rally) is UNSUPPORTED.

use std::collections::VecDeque;
use std::time::Duration;

use crate::home::{HomeItem, Numbering, check_home, wire_seq};
use crate::items::{Item, Limits, Mission, MissionResult, check_mission, check_reach};

mod messages;

pub use messages::{Event, In, MissionType, Out, Peer};

/// Time allowed for an item the vehicle requested.
pub const ITEM_TIMEOUT: Duration = Duration::from_millis(250);
/// Time allowed for other answers.
pub const TIMEOUT: Duration = Duration::from_millis(1500);
/// Retries before a transfer fails.
pub const RETRIES: u32 = 5;
/// Largest mission accepted (stored items, home not counted).
pub const MAX_ITEMS: u16 = 1000;

#[derive(Debug, Clone)]
struct Upload {
    peer: Peer,
    numbering: Numbering,
    /// The COUNT received, in `numbering`.
    count: u16,
    /// The wire sequence to come next.
    next: u16,
    items: Vec<Item>,
    retries: u32,
    deadline: Duration,
}

#[derive(Debug, Clone)]
struct Download {
    peer: Peer,
    numbering: Numbering,
    mission: Mission,
    home: Item,
    /// What was sent last: None = the COUNT, Some(seq) = an item.
    last: Option<(u16, bool)>,
    retries: u32,
    deadline: Duration,
}

/// Item `seq` of `mission` numbered by `numbering` (`home` at 0 under HomeAtZero).
fn wire_item(mission: &Mission, home: Item, numbering: Numbering, seq: u16) -> Option<Item> {
    match numbering.stored_seq(seq) {
        None => Some(home),
        Some(i) => mission
            .items
            .get(i as usize)
            .map(|&item| numbering.to_wire(item)),
    }
}

/// The mission protocol and the stored mission.
#[derive(Debug, Clone)]
pub struct Protocol {
    mission: Mission,
    limits: Limits,
    home: Option<HomeItem>,
    upload: Option<Upload>,
    downloads: Vec<Download>,
    out: VecDeque<(Peer, Out)>,
    events: VecDeque<Event>,
    next_id: u32,
}

impl Protocol {
    /// A protocol holding `mission`, checking uploads against `limits`.
    pub fn new(mission: Mission, limits: Limits) -> Self {
        let next_id = mission.opaque_id.wrapping_add(1).max(1);
        Protocol {
            mission,
            limits,
            home: None,
            upload: None,
            downloads: Vec::new(),
            out: VecDeque::new(),
            events: VecDeque::new(),
            next_id,
        }
    }

    /// The stored mission.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// Changes the limits (e.g. a new origin); the stored mission is kept.
    pub fn set_limits(&mut self, limits: Limits) {
        self.limits = limits;
    }

    /// The home position item 0 of downloads reports (`None`: the origin of the limits).
    pub fn set_home(&mut self, home: Option<HomeItem>) {
        self.home = home;
    }

    /// Item 0 of a download: the home set, else the origin on the surface, else 0, 0, 0
    /// (no position known at all).
    pub fn home_item(&self) -> Item {
        self.home
            .or_else(|| self.limits.origin.map(HomeItem::at_origin))
            .unwrap_or(HomeItem {
                lat: 0,
                lon: 0,
                alt: 0.0,
            })
            .item()
    }

    /// Replaces the stored mission with stored `items` (preloading a file). Checked like
    /// an upload; an error names the item's sequence as a file numbers it (HomeAtZero).
    pub fn load(&mut self, items: Vec<Item>) -> Result<(), (u16, MissionResult)> {
        check_mission(&items, &self.limits).map_err(|(i, e)| (wire_seq(i), e))?;
        self.commit(items);
        Ok(())
    }

    /// Whether an upload is in progress.
    pub fn uploading(&self) -> bool {
        self.upload.is_some()
    }

    fn send(&mut self, peer: Peer, out: Out) {
        self.out.push_back((peer, out));
    }

    fn ack(&mut self, peer: Peer, result: MissionResult, mission_type: MissionType) {
        let opaque_id = self.mission.opaque_id;
        self.send(
            peer,
            Out::Ack {
                result,
                opaque_id,
                mission_type,
            },
        );
    }

    fn commit(&mut self, items: Vec<Item>) {
        let cleared = items.is_empty();
        self.mission = Mission {
            items,
            opaque_id: if cleared { 0 } else { self.next_id },
        };
        self.next_id = self.next_id.wrapping_add(1).max(1);
        self.events.push_back(if cleared {
            Event::Cleared
        } else {
            Event::Replaced
        });
    }

    /// A message from `peer` at wall time `now`.
    pub fn handle(&mut self, peer: Peer, msg: In, now: Duration) {
        let unsupported = |t: MissionType| t != MissionType::Mission;
        match msg {
            In::Count { mission_type, .. }
            | In::RequestList { mission_type, .. }
            | In::ClearAll { mission_type }
                if unsupported(mission_type) =>
            {
                self.ack(peer, MissionResult::Unsupported, mission_type);
            }
            In::Count {
                count, numbering, ..
            } => {
                if self.upload.as_ref().is_some_and(|u| u.peer != peer) {
                    self.ack(peer, MissionResult::Denied, MissionType::Mission);
                    return;
                }
                self.upload = None;
                if count == 0 {
                    self.commit(Vec::new());
                    self.ack(peer, MissionResult::Accepted, MissionType::Mission);
                } else if numbering.items(count) > usize::from(MAX_ITEMS) {
                    self.ack(peer, MissionResult::NoSpace, MissionType::Mission);
                } else {
                    self.upload = Some(Upload {
                        peer,
                        numbering,
                        count,
                        next: 0,
                        items: Vec::with_capacity(numbering.items(count)),
                        retries: 0,
                        deadline: now + ITEM_TIMEOUT,
                    });
                    self.send(peer, Out::Request { seq: 0 });
                }
            }
            In::Item { seq, item, .. } => self.upload_item(peer, seq, item, now),
            In::RequestList { numbering, .. } => {
                self.downloads.retain(|d| d.peer != peer);
                let count = numbering.count(self.mission.items.len());
                let opaque_id = self.mission.opaque_id;
                self.send(peer, Out::Count { count, opaque_id });
                // Open until the peer's ACK, even with nothing to request (a FromZero
                // COUNT 0): the COUNT is sent again until then.
                self.downloads.push(Download {
                    peer,
                    numbering,
                    mission: self.mission.clone(),
                    home: self.home_item(),
                    last: None,
                    retries: 0,
                    deadline: now + TIMEOUT,
                });
            }
            In::Request {
                seq,
                int,
                mission_type,
            } => {
                if unsupported(mission_type) {
                    self.ack(peer, MissionResult::Unsupported, mission_type);
                    return;
                }
                let item = match self.downloads.iter_mut().find(|d| d.peer == peer) {
                    Some(d) => {
                        let item = wire_item(&d.mission, d.home, d.numbering, seq);
                        if item.is_some() {
                            d.last = Some((seq, int));
                            d.retries = 0;
                            d.deadline = now + TIMEOUT;
                        }
                        item
                    }
                    // A request outside a listed download: answer from the stored mission,
                    // in the default numbering as no transfer gives one.
                    None => wire_item(&self.mission, self.home_item(), Numbering::default(), seq),
                };
                match item {
                    Some(item) => self.send(peer, Out::Item { seq, item, int }),
                    None => self.ack(peer, MissionResult::InvalidSequence, MissionType::Mission),
                }
            }
            In::Ack { .. } => self.downloads.retain(|d| d.peer != peer),
            In::ClearAll { .. } => {
                self.commit(Vec::new());
                self.ack(peer, MissionResult::Accepted, MissionType::Mission);
            }
        }
    }

    fn upload_item(&mut self, peer: Peer, seq: u16, item: Item, now: Duration) {
        let Some(up) = self.upload.as_mut().filter(|u| u.peer == peer) else {
            return;
        };
        if seq != up.next {
            // Duplicate or out of sequence: ignore, ask again for the expected one.
            let next = up.next;
            self.send(peer, Out::Request { seq: next });
            return;
        }
        // Under HomeAtZero item 0 is the planner's home: checked for its form, then
        // dropped.
        let checked = match up.numbering.stored_seq(seq) {
            None => check_home(&item).map(|()| None),
            Some(_) => {
                let stored = up.numbering.from_wire(item);
                let n = up.numbering.items(up.count);
                stored.check(n, &self.limits).map(|()| Some(stored))
            }
        };
        match checked {
            Err(e) => {
                self.upload = None;
                self.events.push_back(Event::UploadFailed(e, seq));
                self.ack(peer, e, MissionType::Mission);
                return;
            }
            Ok(stored) => up.items.extend(stored),
        }
        up.next += 1;
        up.retries = 0;
        up.deadline = now + ITEM_TIMEOUT;
        if up.next < up.count {
            let next = up.next;
            self.send(peer, Out::Request { seq: next });
            return;
        }
        let up = self.upload.take().expect("just used");
        match check_mission(&up.items, &self.limits) {
            Ok(()) => match check_reach(&up.items, &self.limits) {
                Ok(()) => {
                    self.commit(up.items);
                    self.ack(peer, MissionResult::Accepted, MissionType::Mission);
                }
                Err((i, why)) => {
                    let seq = up.numbering.wire_seq(i);
                    self.events.push_back(Event::Unflyable(why, seq));
                    self.ack(peer, MissionResult::Error, MissionType::Mission);
                }
            },
            Err((i, e)) => {
                let seq = up.numbering.wire_seq(i);
                self.events.push_back(Event::UploadFailed(e, seq));
                self.ack(peer, e, MissionType::Mission);
            }
        }
    }

    /// Retries and time-outs.
    pub fn handle_timeout(&mut self, now: Duration) {
        if let Some(up) = self.upload.as_mut().filter(|u| now >= u.deadline) {
            if up.retries < RETRIES {
                up.retries += 1;
                up.deadline = now + ITEM_TIMEOUT;
                let (peer, seq) = (up.peer, up.next);
                self.send(peer, Out::Request { seq });
            } else {
                let (peer, seq) = (up.peer, up.next);
                self.upload = None;
                self.events
                    .push_back(Event::UploadFailed(MissionResult::OperationCancelled, seq));
                self.ack(
                    peer,
                    MissionResult::OperationCancelled,
                    MissionType::Mission,
                );
            }
        }
        let mut resend = Vec::new();
        self.downloads.retain_mut(|d| {
            if now < d.deadline {
                return true;
            }
            if d.retries >= RETRIES {
                return false;
            }
            d.retries += 1;
            d.deadline = now + TIMEOUT;
            resend.push(match d.last {
                None => (
                    d.peer,
                    Out::Count {
                        count: d.numbering.count(d.mission.items.len()),
                        opaque_id: d.mission.opaque_id,
                    },
                ),
                Some((seq, int)) => (
                    d.peer,
                    Out::Item {
                        seq,
                        item: wire_item(&d.mission, d.home, d.numbering, seq).expect("sent before"),
                        int,
                    },
                ),
            });
            true
        });
        for (peer, out) in resend {
            self.send(peer, out);
        }
    }

    /// The earliest deadline.
    pub fn poll_timeout(&self) -> Option<Duration> {
        self.upload
            .iter()
            .map(|u| u.deadline)
            .chain(self.downloads.iter().map(|d| d.deadline))
            .min()
    }

    /// The next message to send.
    pub fn poll_transmit(&mut self) -> Option<(Peer, Out)> {
        self.out.pop_front()
    }

    /// The next change of the stored mission.
    pub fn poll_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }
}
