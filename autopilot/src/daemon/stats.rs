//! Loop timing measured by the daemon itself: control-period jitter,
//! measurement-to-actuator latency and, in real time, the lateness of each deadline and
//! the deadlines missed, as fixed-bucket histograms (no allocation after start).

use serde::Serialize;

/// Microsecond histogram up to 20 ms (larger values land in the last bucket).
#[derive(Debug, Clone)]
pub struct Histogram {
    buckets: Vec<u32>,
    count: u64,
    sum: f64,
    max: f64,
}

const BUCKETS: usize = 20_001;

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            buckets: vec![0; BUCKETS],
            count: 0,
            sum: 0.0,
            max: 0.0,
        }
    }
}

impl Histogram {
    /// Records a value (us).
    #[inline]
    pub fn record(&mut self, us: f64) {
        let us = us.max(0.0);
        self.buckets[(us as usize).min(BUCKETS - 1)] += 1;
        self.count += 1;
        self.sum += us;
        self.max = self.max.max(us);
    }

    /// The `q` quantile (0..1) in us, to the bucket (1 us).
    pub fn quantile(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let rank = (q * self.count as f64).ceil().max(1.0) as u64;
        let mut seen = 0u64;
        for (i, n) in self.buckets.iter().enumerate() {
            seen += u64::from(*n);
            if seen >= rank {
                return i as f64;
            }
        }
        (BUCKETS - 1) as f64
    }

    /// Summary.
    pub fn summary(&self) -> Summary {
        Summary {
            count: self.count,
            mean_us: if self.count > 0 {
                self.sum / self.count as f64
            } else {
                0.0
            },
            p50_us: self.quantile(0.5),
            p99_us: self.quantile(0.99),
            max_us: self.max,
        }
    }
}

/// A histogram's figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Samples.
    pub count: u64,
    /// Mean (us).
    pub mean_us: f64,
    /// Median (us).
    pub p50_us: f64,
    /// 99th percentile (us).
    pub p99_us: f64,
    /// Largest (us).
    pub max_us: f64,
}

/// Jitter, latency and, in real time, deadlines of the control loop.
#[derive(Debug, Clone, Default)]
pub struct LoopStats {
    /// |actual control period - nominal| (us), wall clock.
    pub jitter: Histogram,
    /// In lockstep: measurement received to actuator command written (us); in real
    /// time: the deadline's wake-up to the actuator command written (us).
    pub latency: Histogram,
    /// Control steps.
    pub steps: u64,
    /// Real time: wake-up minus deadline of each deadline served (us).
    pub lateness: Histogram,
    /// Real time: deadlines skipped because the loop woke a period late or more.
    pub missed_deadlines: u64,
    /// Real time: deadlines with no new measurement (no step, the plant holds).
    pub without_measurement: u64,
}

/// What `--stats FILE` and the exit log report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopReport {
    /// Control steps.
    pub steps: u64,
    /// Period jitter.
    pub jitter: Summary,
    /// Latency.
    pub latency: Summary,
    /// Lateness of the deadlines served (real time; count 0 in lockstep).
    pub lateness: Summary,
    /// Deadlines skipped (real time).
    pub missed_deadlines: u64,
    /// Deadlines with no new measurement (real time).
    pub without_measurement: u64,
}

impl LoopStats {
    /// The report.
    pub fn report(&self) -> LoopReport {
        LoopReport {
            steps: self.steps,
            jitter: self.jitter.summary(),
            latency: self.latency.summary(),
            lateness: self.lateness.summary(),
            missed_deadlines: self.missed_deadlines,
            without_measurement: self.without_measurement,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles() {
        let mut h = Histogram::default();
        for i in 0..100 {
            h.record(i as f64);
        }
        assert_eq!(h.quantile(0.5), 49.0);
        assert_eq!(h.quantile(0.99), 98.0);
        h.record(1e9);
        assert_eq!(h.summary().max_us, 1e9);
        assert_eq!(h.quantile(1.0), 20_000.0);
    }
}
