//! [`Outbox`]: what goes out to ground stations, in order, and the STATUSTEXTs among it.
//!
//! * Outputs wait in one queue until the I/O layer polls them (`Outbox::poll`).
//! * Every STATUSTEXT gets the next id (wrapping at 65535) and is logged (tracing:
//!   error for CRITICAL and ERROR, warn for WARNING, info below).
//! * Below CRITICAL, texts are rate-limited by a token bucket ([`RATE`] per second,
//!   [`BURST`] at once), so that a flood of bad input is not answered one-for-one on
//!   every ground-station link (a telemetry radio carries a few kB/s): one that does not
//!   fit is only logged at debug level, and the next one that goes out is preceded by a
//!   NOTICE with the number suppressed. CRITICAL and above always go out.

use std::collections::VecDeque;
use std::time::Duration;

use super::io::{Dest, Out, Severity};

/// Low-severity texts per second in the long run.
pub const RATE: f64 = 5.0;
/// Low-severity texts that may go out at once.
pub const BURST: f64 = 10.0;

/// The output queue, the STATUSTEXT id counter and the STATUSTEXT budget.
#[derive(Debug, Default)]
pub struct Outbox {
    queue: VecDeque<(Dest, Out)>,
    text_id: u16,
    budget: TextBudget,
}

impl Outbox {
    /// Queues `out` for `dest`.
    pub(super) fn send(&mut self, dest: Dest, out: Out) {
        self.queue.push_back((dest, out));
    }

    /// Queues a STATUSTEXT for every ground station at wall time `now` (since start),
    /// and logs it; below CRITICAL, within the budget (see the module header).
    pub(super) fn say(&mut self, severity: Severity, text: String, now: Duration) {
        if !matches!(severity, Severity::Critical | Severity::Error) {
            match self.budget.admit(now) {
                None => {
                    tracing::debug!("{text} (suppressed)");
                    return;
                }
                Some(0) => {}
                Some(n) => self.send_text(Severity::Notice, format!("{n} messages suppressed")),
            }
        }
        match severity {
            Severity::Critical | Severity::Error => tracing::error!("{text}"),
            Severity::Warning => tracing::warn!("{text}"),
            _ => tracing::info!("{text}"),
        }
        self.send_text(severity, text);
    }

    fn send_text(&mut self, severity: Severity, text: String) {
        self.text_id = self.text_id.wrapping_add(1);
        self.send(
            Dest::AllGcs,
            Out::StatusText {
                severity,
                text,
                id: self.text_id,
            },
        );
    }

    /// The oldest output not yet polled.
    pub(super) fn poll(&mut self) -> Option<(Dest, Out)> {
        self.queue.pop_front()
    }
}

/// The token bucket of low-severity texts.
#[derive(Debug, Clone)]
struct TextBudget {
    /// Texts that may go out now (at most [`BURST`]).
    tokens: f64,
    /// Wall time of the latest refill (since start).
    at: Duration,
    /// Texts suppressed since the last one that went out.
    suppressed: u64,
}

impl Default for TextBudget {
    fn default() -> Self {
        TextBudget {
            tokens: BURST,
            at: Duration::ZERO,
            suppressed: 0,
        }
    }
}

impl TextBudget {
    /// Whether a low-severity text may go out at wall time `now`: `Some(n)` with the
    /// number suppressed since the last one that went out, `None` when it may not.
    fn admit(&mut self, now: Duration) -> Option<u64> {
        let dt = now.saturating_sub(self.at).as_secs_f64();
        self.at = self.at.max(now);
        self.tokens = (self.tokens + dt * RATE).min(BURST);
        if self.tokens < 1.0 {
            self.suppressed += 1;
            return None;
        }
        self.tokens -= 1.0;
        Some(std::mem::take(&mut self.suppressed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_burst_then_the_rate() {
        let mut b = TextBudget::default();
        let t = Duration::from_secs(10);
        let sent = (0..100).filter(|_| b.admit(t).is_some()).count();
        assert_eq!(sent, BURST as usize);
        assert_eq!(b.admit(t + Duration::from_millis(200)), Some(90));
        assert!(b.admit(t + Duration::from_millis(200)).is_none());
        assert_eq!(b.suppressed, 1);
    }

    #[test]
    fn suppressed_texts_are_counted_in_a_notice() {
        let mut o = Outbox::default();
        let t = Duration::from_secs(10);
        for i in 0..12 {
            o.say(Severity::Info, format!("text {i}"), t);
        }
        o.say(Severity::Critical, "critical".into(), t);
        o.say(Severity::Info, "later".into(), t + Duration::from_secs(1));
        let texts: Vec<(Severity, String, u16)> = std::iter::from_fn(|| o.poll())
            .map(|(_, out)| match out {
                Out::StatusText { severity, text, id } => (severity, text, id),
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(texts.len(), 13);
        assert_eq!(texts[10].1, "critical");
        assert_eq!(
            texts[11],
            (Severity::Notice, "2 messages suppressed".into(), 12)
        );
        assert_eq!(texts[12].1, "later");
        assert_eq!(o.budget.suppressed, 0);
    }
}
