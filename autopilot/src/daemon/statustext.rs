//! How many STATUSTEXTs of low severity go out: a token bucket, so that a flood of bad
//! input is not answered one-for-one on every ground-station link (a telemetry radio
//! carries a few kB/s). CRITICAL and above always go out.

use std::time::Duration;

/// Low-severity texts per second in the long run.
pub const RATE: f64 = 5.0;
/// Low-severity texts that may go out at once.
pub const BURST: f64 = 10.0;

/// The bucket.
#[derive(Debug, Clone)]
pub struct TextBudget {
    tokens: f64,
    at: Duration,
    suppressed: u64,
    total_suppressed: u64,
}

impl Default for TextBudget {
    fn default() -> Self {
        TextBudget {
            tokens: BURST,
            at: Duration::ZERO,
            suppressed: 0,
            total_suppressed: 0,
        }
    }
}

impl TextBudget {
    /// Whether a low-severity text may go out at wall time `now`: `Some(n)` with the
    /// number suppressed since the last one that went out, `None` when it may not.
    pub fn admit(&mut self, now: Duration) -> Option<u64> {
        let dt = now.saturating_sub(self.at).as_secs_f64();
        self.at = self.at.max(now);
        self.tokens = (self.tokens + dt * RATE).min(BURST);
        if self.tokens < 1.0 {
            self.suppressed += 1;
            self.total_suppressed += 1;
            return None;
        }
        self.tokens -= 1.0;
        Some(std::mem::take(&mut self.suppressed))
    }

    /// Texts suppressed since start.
    pub fn total_suppressed(&self) -> u64 {
        self.total_suppressed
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
        assert_eq!(b.total_suppressed(), 91);
    }
}
