//! Signing at a link's edge: every frame a link task reads passes [`Guard::admit`]
//! before it is decoded for the core, and every frame it writes passes
//! [`Writer::sign`]. A refused frame never reaches the core; the ground stations
//! are told (a STATUSTEXT through the core, at most one per link every
//! [`NOTE_INTERVAL`], with the count) and the counters keep every one.
//!
//! SETUP_SIGNING over a trusted link sets the key: it is written to the state
//! directory first, and takes effect, with a STATUSTEXT saying so, once it is there.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::MAVLinkMessageRaw;
use mavlink::dialects::common::MavMessage;

use super::io::{LinkId, Severity};
use super::link_spec::LinkOptions;
use super::signing::{self, Policy, Refusal, SETUP_SIGNING, Shared};
use super::signing_store;

/// At most one refusal report per link this often.
pub const NOTE_INTERVAL: Duration = Duration::from_secs(5);

/// What signing tells the ground stations (through the core, a STATUSTEXT).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Note {
    /// How serious.
    pub severity: Severity,
    /// The text.
    pub text: String,
}

/// A frame the guard did not pass on.
#[derive(Debug)]
pub enum Dropped {
    /// Refused, with a report when one is due.
    Refused(Option<Note>),
    /// SETUP_SIGNING for this vehicle over a trusted link: [`KeyChange::apply`] it.
    KeyChange(KeyChange),
}

/// A new key (or none) to save, then use.
#[derive(Debug)]
pub struct KeyChange {
    signer: Signer,
    key: Option<[u8; 32]>,
    initial: u64,
    link: String,
}

impl KeyChange {
    /// Saves the key (off the async threads), then puts it in force; the report.
    pub async fn apply(self) -> Note {
        let KeyChange {
            signer,
            key,
            initial,
            link,
        } = self;
        let dir = signer.state_dir.clone();
        let saved =
            tokio::task::spawn_blocking(move || signing_store::save_key(&dir, key.as_ref()))
                .await
                .map_err(std::io::Error::other)
                .and_then(|r| r);
        match saved {
            Ok(()) => {
                signer.shared.lock().set_key(key, initial);
                let what = if key.is_some() {
                    "Signing key set"
                } else {
                    "Signing disabled (key removed)"
                };
                Note {
                    severity: Severity::Notice,
                    text: format!("{what} over {link} (on disk)"),
                }
            }
            Err(e) => Note {
                severity: Severity::Error,
                text: format!("Signing key not saved, unchanged: {e}"),
            },
        }
    }
}

/// What every link of the daemon shares for signing.
#[derive(Debug, Clone)]
pub struct Signer {
    /// The state.
    pub shared: Shared,
    /// This vehicle's system id (the target of SETUP_SIGNING).
    pub system_id: u8,
    /// Where the key is kept.
    pub state_dir: Arc<PathBuf>,
    /// One timestamps write at a time, in the order taken (a periodic save never
    /// lands after the clean stop's).
    writing: Arc<tokio::sync::Mutex<()>>,
}

/// One link's (or TCP client's, or UDP sender's) signing edge.
#[derive(Debug)]
pub struct Guard {
    signer: Signer,
    options: LinkOptions,
    link: LinkId,
    name: String,
    last_note: Option<Instant>,
    unreported: u64,
    admitted: bool,
}

impl Guard {
    /// The edge of link `link` (`name` for logs and reports).
    pub fn new(signer: Signer, options: LinkOptions, link: LinkId, name: String) -> Self {
        Guard {
            signer,
            options,
            link,
            name,
            last_note: None,
            unreported: 0,
            admitted: false,
        }
    }

    /// Whether `frame` goes on to the core.
    pub fn admit(&mut self, frame: &MAVLinkMessageRaw) -> Result<(), Dropped> {
        let bytes = match frame {
            MAVLinkMessageRaw::V1(f) => f.raw_bytes(),
            MAVLinkMessageRaw::V2(f) => f.raw_bytes(),
        };
        let now = signing::stamp(unix_us());
        let verdict = self.signer.shared.lock().verify(
            bytes,
            self.options.signing,
            self.options.trusted,
            now,
        );
        match verdict {
            Ok(()) if frame.message_id() == SETUP_SIGNING => match self.key_change(frame) {
                Some(change) => Err(Dropped::KeyChange(change)),
                None => Err(Dropped::Refused(None)),
            },
            Ok(()) => {
                self.admitted = true;
                Ok(())
            }
            Err(why) => Err(Dropped::Refused(self.refused(why))),
        }
    }

    /// Whether a frame of this link was ever passed on.
    pub fn admitted(&self) -> bool {
        self.admitted
    }

    /// Counts a refusal for the report; the report itself when one is due.
    fn refused(&mut self, why: Refusal) -> Option<Note> {
        self.unreported += 1;
        let due = self.last_note.is_none_or(|t| t.elapsed() >= NOTE_INTERVAL);
        if !due {
            return None;
        }
        self.last_note = Some(Instant::now());
        let n = std::mem::take(&mut self.unreported);
        Some(Note {
            severity: Severity::Warning,
            text: format!("{}: {} ({n})", self.name, why.reason()),
        })
    }

    /// The signing edge of this link's writing half.
    pub fn writer(&self) -> Writer {
        Writer {
            shared: self.signer.shared.clone(),
            link: self.link,
            policy: self.options.signing,
        }
    }

    /// The key change a SETUP_SIGNING asks for, if it is addressed to this vehicle
    /// (an all-zero key turns signing off, as the message defines).
    fn key_change(&self, frame: &MAVLinkMessageRaw) -> Option<KeyChange> {
        let payload = frame.payload();
        let Ok(MavMessage::SETUP_SIGNING(s)) =
            <MavMessage as mavlink::Message>::parse(frame.version(), SETUP_SIGNING, payload)
        else {
            return None;
        };
        (s.target_system == self.signer.system_id).then(|| KeyChange {
            signer: self.signer.clone(),
            key: Some(s.secret_key).filter(|k| k.iter().any(|b| *b != 0)),
            initial: s.initial_timestamp,
            link: self.name.clone(),
        })
    }
}

/// Signs what a link writes.
#[derive(Debug)]
pub struct Writer {
    shared: Shared,
    link: LinkId,
    policy: Policy,
}

impl Writer {
    /// `frame` as this link sends it: signed when the vehicle has a key and the link
    /// signs (the signature's link id is the link's id, modulo 256).
    pub fn sign(&self, frame: Vec<u8>) -> Vec<u8> {
        let now = signing::stamp(unix_us());
        let signed = self
            .shared
            .lock()
            .sign(&frame, self.link as u8, self.policy, now);
        signed.unwrap_or(frame)
    }
}

fn unix_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
}

impl Signer {
    /// The signing state at start: the key in `dir` (a key file that may be read by
    /// others, or does not parse, is an error) and the saved timestamps, which are
    /// marked unclean on disk at once (a kill from now on leaves them so). Then a task
    /// saves them every [`signing::SAVE_INTERVAL_S`] while they change.
    pub fn start(dir: &std::path::Path, system_id: u8) -> Result<Signer, String> {
        let key = signing_store::load_key(dir)?;
        let now = signing::stamp(unix_us());
        let saved = signing_store::load_timestamps(dir).unwrap_or_else(|e| {
            tracing::warn!("signing timestamps: {e}; frames stamped before now are refused");
            signing::Persisted {
                timestamp: now,
                streams: Vec::new(),
                clean: false,
            }
        });
        let mut state = signing::Signing::new(key, &saved, now);
        if let Some(p) = state.take_persisted(false) {
            signing_store::save_timestamps(dir, &p)
                .map_err(|e| format!("{}: {e}", signing_store::timestamps_file(dir).display()))?;
        }
        match key {
            Some(_) => tracing::info!(
                "MAVLink 2 signing on: key {}",
                signing_store::key_file(dir).display()
            ),
            None => tracing::info!(
                "MAVLink 2 signing off: no key in {} (`autopilot signing-key`, or \
                 SETUP_SIGNING over a trusted link, sets one)",
                dir.display()
            ),
        }
        let signer = Signer {
            shared: Shared::new(state),
            system_id,
            state_dir: Arc::new(dir.to_path_buf()),
            writing: Default::default(),
        };
        let s = signer.clone();
        tokio::spawn(async move {
            let period = Duration::from_secs(signing::SAVE_INTERVAL_S);
            let mut tick = tokio::time::interval_at(tokio::time::Instant::now() + period, period);
            loop {
                tick.tick().await;
                s.save(false).await;
            }
        });
        Ok(signer)
    }

    /// Saves the timestamps if they changed (`clean`: always, marked as a clean stop).
    pub async fn save(&self, clean: bool) {
        let _one = self.writing.lock().await;
        let Some(p) = self.shared.lock().take_persisted(clean) else {
            return;
        };
        let dir = self.state_dir.clone();
        let saved = tokio::task::spawn_blocking(move || signing_store::save_timestamps(&dir, &p))
            .await
            .map_err(std::io::Error::other)
            .and_then(|r| r);
        if let Err(e) = saved {
            tracing::warn!("signing timestamps not saved: {e}");
        }
    }
}
