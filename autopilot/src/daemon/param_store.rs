//! [`ParamStore`]: parameter values made durable before they are confirmed. A PARAM_SET
//! that is accepted takes effect at once, but its PARAM_VALUE is held until the value
//! is on disk: the I/O layer takes a snapshot ([`ParamStore::take_write`]), writes it
//! (fsync, rename, directory fsync) off the control loop, and reports the outcome
//! ([`ParamStore::written`]). One write is in flight at a time; the changes made
//! meanwhile go in the next one, so a burst of sets costs one write per round trip of
//! the writer, not one per set.
//!
//! A write that fails confirms nothing: every change since the last durable values is
//! undone in memory, and each held PARAM_SET is answered as refused (the core sends
//! PARAM_ERROR, the value in effect and a STATUSTEXT with the reason).

use std::collections::{BTreeMap, VecDeque};

use super::io::{LinkId, Out};

/// Values to write: the parameters as they stand, and the change count they include.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSnapshot {
    /// The number of accepted sets the values include.
    pub generation: u64,
    /// Every parameter's value, by id.
    pub values: BTreeMap<String, f64>,
}

/// A confirmation waiting for its value to be on disk.
#[derive(Debug, Clone)]
pub struct Held {
    /// The set it answers (its place in the change count).
    pub generation: u64,
    /// Its PARAM_VALUE, as it was when the set was accepted.
    pub answer: Out,
    /// Who set it: (link, (system, component)).
    pub from: (LinkId, (u8, u8)),
    /// The parameter.
    pub id: String,
}

/// What a write's outcome releases or undoes.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Confirmations whose values are now on disk.
    pub confirmed: Vec<Held>,
    /// Confirmations refused (the write failed): the core sets every parameter back
    /// to its [`ParamStore::durable`] value.
    pub refused: Vec<Held>,
}

/// The durable state of the parameters.
#[derive(Debug, Default)]
pub struct ParamStore {
    changes: u64,
    written: u64,
    in_flight: Option<ParamSnapshot>,
    durable: BTreeMap<String, f64>,
    held: VecDeque<Held>,
}

impl ParamStore {
    /// The values in effect at start are the durable ones (loaded from disk, or the
    /// defaults the disk does not contradict).
    pub(super) fn start(&mut self, values: BTreeMap<String, f64>) {
        self.durable = values;
    }

    /// An accepted set: its confirmation is held until a write includes it.
    pub(super) fn changed(&mut self, answer: Out, from: (LinkId, (u8, u8)), id: String) {
        self.changes += 1;
        self.held.push_back(Held {
            generation: self.changes,
            answer,
            from,
            id,
        });
    }

    /// Whether a change waits to be written and no write is in flight.
    pub(super) fn wants_write(&self) -> bool {
        self.in_flight.is_none() && self.changes > self.written
    }

    /// Hands `values` (every parameter as it stands) to the writer.
    pub(super) fn take_write(&mut self, values: BTreeMap<String, f64>) -> ParamSnapshot {
        let snapshot = ParamSnapshot {
            generation: self.changes,
            values,
        };
        self.in_flight = Some(snapshot.clone());
        snapshot
    }

    /// The writer's outcome for `generation`: `Ok` releases the confirmations it
    /// includes; an error refuses every held one (memory is to go back to the durable
    /// values). An outcome for a write not in flight changes nothing.
    pub(super) fn written(&mut self, generation: u64, result: Result<(), String>) -> Outcome {
        let Some(snapshot) = self.in_flight.take_if(|s| s.generation == generation) else {
            return Outcome::default();
        };
        match result {
            Ok(()) => {
                self.written = generation;
                self.durable = snapshot.values;
                let n = self
                    .held
                    .iter()
                    .take_while(|h| h.generation <= generation)
                    .count();
                Outcome {
                    confirmed: self.held.drain(..n).collect(),
                    ..Outcome::default()
                }
            }
            Err(_) => {
                // Memory goes back to what the disk holds; nothing waits any more.
                self.written = self.changes;
                Outcome {
                    refused: self.held.drain(..).collect(),
                    ..Outcome::default()
                }
            }
        }
    }

    /// The durable value of `id` (as last written or loaded).
    pub(super) fn durable(&self, id: &str) -> Option<f64> {
        self.durable.get(id).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn answer(id: &str, value: f64) -> Out {
        Out::ParamValue {
            id: id.into(),
            value,
            kind: super::super::params::ParamType::Real32,
            index: 0,
            count: 1,
        }
    }

    fn values(v: f64) -> BTreeMap<String, f64> {
        BTreeMap::from([("A".to_string(), v)])
    }

    #[test]
    fn confirmed_only_once_written_and_a_burst_is_one_write() {
        let mut s = ParamStore::default();
        s.start(values(1.0));
        assert!(!s.wants_write());
        s.changed(answer("A", 2.0), (1, (255, 190)), "A".into());
        assert!(s.wants_write());
        let w = s.take_write(values(2.0));
        assert_eq!(w.generation, 1);
        // A second set while the first write is in flight waits for the next write.
        s.changed(answer("A", 3.0), (1, (255, 190)), "A".into());
        assert!(!s.wants_write(), "one write in flight");
        assert!(s.written(7, Ok(())).confirmed.is_empty(), "not in flight");
        let out = s.written(1, Ok(()));
        assert_eq!(out.confirmed.len(), 1);
        assert!(matches!(out.confirmed[0].answer, Out::ParamValue { value, .. } if value == 2.0));
        assert_eq!(s.durable("A"), Some(2.0));
        assert!(s.wants_write());
        let w = s.take_write(values(3.0));
        assert_eq!(w.generation, 2);
        assert_eq!(s.written(2, Ok(())).confirmed.len(), 1);
        assert!(!s.wants_write());
    }

    #[test]
    fn a_failed_write_refuses_everything_held_and_restores_the_durable_values() {
        let mut s = ParamStore::default();
        s.start(values(1.0));
        s.changed(answer("A", 2.0), (1, (255, 190)), "A".into());
        let w = s.take_write(values(2.0));
        s.changed(answer("A", 3.0), (2, (245, 190)), "A".into());
        let out = s.written(w.generation, Err("disk full".into()));
        assert!(out.confirmed.is_empty());
        assert_eq!(out.refused.len(), 2);
        assert!(
            !s.wants_write(),
            "nothing left to write: memory is the disk's again"
        );
        assert_eq!(s.durable("A"), Some(1.0));
    }
}
