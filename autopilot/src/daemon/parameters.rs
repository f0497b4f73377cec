//! Parameters over MAVLink: PARAM_REQUEST_LIST, PARAM_REQUEST_READ, PARAM_SET, and the
//! durability of what a set changes ([`ParamStore`](super::param_store::ParamStore)).
//!
//! * A refused PARAM_SET answers PARAM_ERROR (for the clients that read it, MAVSDK),
//!   then the unchanged value (for those that compare it, QGroundControl, pymavlink),
//!   then the reason for people.
//! * An accepted one takes effect at once; its PARAM_VALUE goes to every ground station
//!   once the value is on disk ([`Autopilot::poll_persist`], then
//!   [`Autopilot::handle_persisted`] from the I/O layer). If the write fails, every
//!   change not yet on disk is undone, and each is answered PARAM_ERROR READ_ONLY (the
//!   protocol has no "could not store"), its value in effect, and a STATUSTEXT.

use std::collections::BTreeMap;
use std::time::Duration;

use super::core::Autopilot;
use super::io::{Dest, LinkId, Out, Severity};
use super::param_store::ParamSnapshot;
use super::params::{ParamError, ParamErrorCode};
use super::telemetry::OnDemand;

impl Autopilot {
    /// PARAM_REQUEST_LIST: every value, at most once a second.
    pub(super) fn param_request_list(&mut self, link: LinkId, now: Duration) {
        if let Err(since) = self.telemetry.on_demand(OnDemand::ParamList, now) {
            self.say(
                Severity::Warning,
                format!(
                    "PARAM_REQUEST_LIST ignored: the list went out {} ms ago (at most once a second)",
                    since.as_millis()
                ),
            );
            return;
        }
        for i in 0..self.params.len() {
            let out = self.param_value(i);
            self.send(Dest::Link(link), out);
        }
    }

    /// PARAM_REQUEST_READ by id, or by index when the id is empty.
    pub(super) fn param_request_read(
        &mut self,
        link: LinkId,
        source: (u8, u8),
        id: Option<String>,
        index: i16,
    ) {
        let i = match id {
            Some(ref id) => self.params.index_of(id),
            None => usize::try_from(index)
                .ok()
                .filter(|i| *i < self.params.len()),
        };
        match i {
            Some(i) => {
                let out = self.param_value(i);
                self.send(Dest::Link(link), out);
            }
            None => self.send(
                Dest::Link(link),
                Out::ParamError {
                    id: id.unwrap_or_default(),
                    index,
                    error: ParamErrorCode::DoesNotExist,
                    target: source,
                },
            ),
        }
    }

    /// PARAM_SET: applied at once, confirmed once on disk. A value that would make the
    /// stored mission fail its check (MIS_MAX_DEPTH or DEPTH_MAX shallower than an item,
    /// MIS_MAX_DIST nearer than one) is refused: clear or change the mission first.
    pub(super) fn param_set(&mut self, link: LinkId, source: (u8, u8), id: String, value: f32) {
        let armed = self.failsafes.armed();
        let mut trial = self.settings.clone();
        let checked = self
            .params
            .set(&mut trial, &id, f64::from(value), armed)
            .and_then(|i| {
                self.missions
                    .still_valid(&trial, self.missions.origin(), &self.settings)
                    .map(|()| i)
                    .map_err(|why| ParamError::Invalid {
                        id: id.clone(),
                        reason: format!("{why}: clear or change the mission first"),
                    })
            });
        match checked {
            Ok(i) => {
                self.settings = trial;
                self.apply_settings();
                let answer = self.param_value(i);
                self.param_store.changed(answer, (link, source), id);
            }
            Err(e) => {
                self.refuse_param(link, source, &id, e.code());
                self.say(Severity::Warning, format!("PARAM_SET refused: {e}"));
            }
        }
    }

    /// PARAM_ERROR `code` for `id` to its setter, then the value in effect.
    fn refuse_param(&mut self, link: LinkId, source: (u8, u8), id: &str, code: ParamErrorCode) {
        self.send(
            Dest::Link(link),
            Out::ParamError {
                id: id.to_string(),
                index: -1,
                error: code,
                target: source,
            },
        );
        if let Some(i) = self.params.index_of(id) {
            let out = self.param_value(i);
            self.send(Dest::Link(link), out);
        }
    }

    /// The parameter values to write when a change waits and no write is in flight;
    /// the I/O layer reports the outcome with [`Autopilot::handle_persisted`].
    pub fn poll_persist(&mut self) -> Option<ParamSnapshot> {
        if !self.param_store.wants_write() {
            return None;
        }
        let values = self.param_values();
        Some(self.param_store.take_write(values))
    }

    /// The outcome of writing the snapshot of `generation`: its confirmations go out,
    /// or (an error) every change not on disk is undone and refused with the reason.
    pub fn handle_persisted(&mut self, generation: u64, result: Result<(), String>) {
        let why = result.as_ref().err().cloned();
        let outcome = self.param_store.written(generation, result);
        for held in outcome.confirmed {
            self.send(Dest::AllGcs, held.answer);
        }
        let Some(why) = why else { return };
        if outcome.refused.is_empty() {
            return;
        }
        for i in 0..self.params.len() {
            let id = self.params.def(i).expect("index in range").id.clone();
            if let Some(v) = self.param_store.durable(&id)
                && self.params.get(&self.settings, i).to_bits() != v.to_bits()
            {
                // A value that was in effect before: the unarmed check cannot refuse it.
                let _ = self.params.set(&mut self.settings, &id, v, false);
            }
        }
        self.apply_settings();
        let n = outcome.refused.len();
        for held in outcome.refused {
            let (link, source) = held.from;
            self.refuse_param(link, source, &held.id, ParamErrorCode::ReadOnly);
        }
        self.say(
            Severity::Error,
            format!("Parameters not saved ({why}): {n} change(s) undone"),
        );
    }

    /// Applies persisted parameter values at start; returns the ids refused. The values
    /// in effect afterwards are the durable ones.
    pub fn load_params(&mut self, values: &BTreeMap<String, f64>) -> Vec<String> {
        let mut refused = Vec::new();
        for (id, v) in values {
            if self.params.set(&mut self.settings, id, *v, false).is_err() {
                refused.push(id.clone());
            }
        }
        self.apply_settings();
        let now = self.param_values();
        self.param_store.start(now);
        refused
    }

    /// Every parameter's value, by id.
    pub(super) fn param_values(&self) -> BTreeMap<String, f64> {
        (0..self.params.len())
            .map(|i| {
                let d = self.params.def(i).expect("index in range");
                (d.id.clone(), self.params.get(&self.settings, i))
            })
            .collect()
    }

    /// PARAM_VALUE of parameter `i`.
    pub(super) fn param_value(&self, i: usize) -> Out {
        let d = self.params.def(i).expect("index in range");
        Out::ParamValue {
            id: d.id.clone(),
            value: self.params.get(&self.settings, i),
            kind: d.kind,
            index: i as u16,
            count: self.params.len() as u16,
        }
    }
}
