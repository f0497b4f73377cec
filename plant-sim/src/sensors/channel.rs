//! The error model every sensor shares, on `N` axes, in the sensor's unit:
//!
//! ```text
//! y_k = x(t_k) + b + w_k + sigma n_k (+ m u_k if an outlier)
//! w_0 = 0,  w_{k+1} = w_k + q sqrt(T) n'_k
//! ```
//!
//! at the sample instants `t_k = k T` (T = 1 / rate, a whole number of lockstep ticks);
//! `x` the truth, `b` the constant bias, `w` the bias random walk (`q` per square root
//! of a second), `n`, `n'` standard normal per axis, `m` the outlier magnitude and `u` a
//! random unit vector (a random sign on one axis). A sample is lost with the dropout
//! probability or when `t_k` falls in a dropout window `[start, end)`; it is an outlier
//! with the outlier probability. Each sample is delivered `latency` after `t_k`,
//! carrying `t_k` (its time of validity).
//!
//! Pure and deterministic: time comes in as an argument, randomness from two ChaCha8
//! streams of the scenario seed per sensor, one for the noise and one for the events
//! (dropouts, outliers), each drawing the same count per sample whatever happens, so
//! turning dropouts or outliers on leaves every other number of the run unchanged.

use std::collections::VecDeque;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

use super::config::{Common, Defaults};

/// One sample of a sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<const N: usize> {
    /// Time of validity (us of simulation time).
    pub t_us: u64,
    /// The measured value (the sensor's unit); meaningless when `dropped`.
    pub value: [f64; N],
    /// The sample was lost.
    pub dropped: bool,
    /// The sample is an outlier.
    pub outlier: bool,
}

/// What a sensor produced.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ChannelStats {
    /// Samples taken.
    pub samples: u64,
    /// Samples lost (dropouts).
    pub dropped: u64,
    /// Outliers among the samples not lost.
    pub outliers: u64,
}

/// The resolved error model of one sensor (defaults applied), SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec<const N: usize> {
    /// Sample period (us).
    pub period_us: u64,
    /// Latency (us).
    pub latency_us: u64,
    /// White noise per axis.
    pub sigma: f64,
    /// Constant bias per axis.
    pub bias: [f64; N],
    /// Bias random walk (per square root of a second).
    pub random_walk: f64,
    /// Dropout probability per sample.
    pub dropout_probability: f64,
    /// Dropout windows `[start, end)` (us).
    pub dropouts: Vec<(u64, u64)>,
    /// Outlier probability per sample.
    pub outlier_probability: f64,
    /// Outlier magnitude.
    pub outlier_magnitude: f64,
}

/// Microseconds of `s` seconds, rounded.
pub fn micros(s: f64) -> u64 {
    (s * 1e6).round() as u64
}

impl<const N: usize> Spec<N> {
    /// The model of the keys `c` (checked) with defaults `d`, lockstep tick `tick_us`.
    pub fn resolve(c: &Common, d: &Defaults, tick_us: u64) -> Self {
        let period_us = match c.rate_hz.or(d.rate_hz) {
            Some(r) => micros(1.0 / r).max(tick_us),
            None => tick_us,
        };
        Spec {
            period_us,
            latency_us: micros(c.latency.unwrap_or(d.latency)),
            sigma: c.sigma.unwrap_or(d.sigma),
            bias: c.bias.as_ref().and_then(|b| b.values()).unwrap_or([0.0; N]),
            random_walk: c.random_walk.unwrap_or(0.0),
            dropout_probability: c.dropout_probability.unwrap_or(0.0),
            dropouts: windows_us(&c.dropouts),
            outlier_probability: c.outlier_probability.unwrap_or(0.0),
            outlier_magnitude: c.outlier_magnitude.unwrap_or(0.0),
        }
    }

    /// A noiseless, always-present sensor at `period_us` (for tests).
    pub fn ideal(period_us: u64) -> Self {
        Spec {
            period_us,
            latency_us: 0,
            sigma: 0.0,
            bias: [0.0; N],
            random_walk: 0.0,
            dropout_probability: 0.0,
            dropouts: Vec::new(),
            outlier_probability: 0.0,
            outlier_magnitude: 0.0,
        }
    }
}

/// Windows `[start, end)` (s) in microseconds.
pub fn windows_us(w: &[[f64; 2]]) -> Vec<(u64, u64)> {
    w.iter().map(|[a, b]| (micros(*a), micros(*b))).collect()
}

/// Whether `t_us` falls in one of `windows`.
pub fn in_windows(windows: &[(u64, u64)], t_us: u64) -> bool {
    windows.iter().any(|&(a, b)| a <= t_us && t_us < b)
}

/// The RNG of stream `stream` of `seed` (stream 0 is the ideal pose's).
pub fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// One sensor's error model and its delivery queue.
#[derive(Debug, Clone)]
pub struct Channel<const N: usize> {
    spec: Spec<N>,
    /// Random walk step per sample: q sqrt(T).
    walk_step: f64,
    walk: [f64; N],
    noise: ChaCha8Rng,
    events: ChaCha8Rng,
    queue: VecDeque<Sample<N>>,
    stats: ChannelStats,
}

impl<const N: usize> Channel<N> {
    /// A sensor with model `spec`, its noise on stream `2 k + 1` of `seed` and its
    /// events on stream `2 k + 2`.
    pub fn new(spec: Spec<N>, seed: u64, k: u64) -> Self {
        let walk_step = spec.random_walk * (spec.period_us as f64 * 1e-6).sqrt();
        Channel {
            spec,
            walk_step,
            walk: [0.0; N],
            noise: stream(seed, 2 * k + 1),
            events: stream(seed, 2 * k + 2),
            queue: VecDeque::new(),
            stats: ChannelStats::default(),
        }
    }

    /// The model.
    pub fn spec(&self) -> &Spec<N> {
        &self.spec
    }

    /// What it produced so far.
    pub fn stats(&self) -> ChannelStats {
        self.stats
    }

    /// One lockstep tick at `t_us`: samples `truth()` if a sample is due, then returns
    /// the sample whose delivery time (`t_k + latency`) is `t_us`, if any.
    pub fn tick(&mut self, t_us: u64, truth: impl FnOnce() -> [f64; N]) -> Option<Sample<N>> {
        if t_us % self.spec.period_us == 0 {
            let s = self.sample(t_us, truth());
            self.queue.push_back(s);
        }
        match self.queue.front() {
            Some(s) if s.t_us + self.spec.latency_us <= t_us => self.queue.pop_front(),
            _ => None,
        }
    }

    /// Draws the sample of the truth `x` at `t_us`.
    fn sample(&mut self, t_us: u64, x: [f64; N]) -> Sample<N> {
        let spec = &self.spec;
        let mut value = [0.0; N];
        for (i, v) in value.iter_mut().enumerate() {
            let n: f64 = StandardNormal.sample(&mut self.noise);
            let n_walk: f64 = StandardNormal.sample(&mut self.noise);
            *v = x[i] + spec.bias[i] + self.walk[i] + spec.sigma * n;
            self.walk[i] += self.walk_step * n_walk;
        }
        let u_drop: f64 = self.events.random();
        let u_out: f64 = self.events.random();
        let dir: [f64; N] = std::array::from_fn(|_| StandardNormal.sample(&mut self.events));
        let dropped = u_drop < spec.dropout_probability || in_windows(&spec.dropouts, t_us);
        let outlier = !dropped && u_out < spec.outlier_probability;
        if outlier {
            let norm = dir.iter().map(|d| d * d).sum::<f64>().sqrt();
            for (v, d) in value.iter_mut().zip(dir) {
                *v += spec.outlier_magnitude * if norm > 0.0 { d / norm } else { 1.0 };
            }
        }
        self.stats.samples += 1;
        self.stats.dropped += u64::from(dropped);
        self.stats.outliers += u64::from(outlier);
        Sample {
            t_us,
            value,
            dropped,
            outlier,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run<const N: usize>(spec: Spec<N>, ticks: u64, tick_us: u64) -> Vec<(u64, Sample<N>)> {
        let mut c = Channel::new(spec, 42, 0);
        (0..ticks)
            .filter_map(|k| c.tick(k * tick_us, || [1.0; N]).map(|s| (k * tick_us, s)))
            .collect()
    }

    fn mean_sd(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        (
            m,
            (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
        )
    }

    #[test]
    fn noise_and_bias_have_the_configured_statistics() {
        let spec = Spec {
            sigma: 0.2,
            bias: [0.5, -0.3, 0.0],
            ..Spec::<3>::ideal(4000)
        };
        let out = run(spec, 200_000, 4000);
        assert_eq!(out.len(), 200_000);
        for (axis, bias) in [0.5, -0.3, 0.0].into_iter().enumerate() {
            let v: Vec<f64> = out.iter().map(|(_, s)| s.value[axis]).collect();
            let (m, sd) = mean_sd(&v);
            println!(
                "axis {axis}: mean {m:.5} (truth + bias {}), sd {sd:.5}",
                1.0 + bias
            );
            // sigma/sqrt(n) = 4.5e-4: 5 standard errors.
            assert!((m - (1.0 + bias)).abs() < 2.3e-3, "{m}");
            assert!((sd / 0.2 - 1.0).abs() < 0.01, "{sd}");
        }
    }

    #[test]
    fn random_walk_grows_as_the_square_root_of_time() {
        // 1600 independent sensors (seeds) over 100 s at 10 Hz, q = 0.01 / sqrt(s):
        // the walk's spread after 100 s is q sqrt(100) = 0.1.
        let spec = Spec {
            random_walk: 0.01,
            ..Spec::<1>::ideal(100_000)
        };
        let ends: Vec<f64> = (0..1600)
            .map(|seed| {
                let mut c = Channel::new(spec.clone(), seed, 0);
                let mut last = 0.0;
                for k in 0..=1000u64 {
                    last = c.tick(k * 100_000, || [0.0]).unwrap().value[0];
                }
                last
            })
            .collect();
        let (m, sd) = mean_sd(&ends);
        println!("walk after 100 s: mean {m:.4}, sd {sd:.4} (expected 0, 0.1)");
        // Standard errors: 0.0025 on the mean, 1.8 % on the spread.
        assert!(m.abs() < 0.012 && (sd / 0.1 - 1.0).abs() < 0.08, "{m} {sd}");
    }

    #[test]
    fn rate_and_latency_are_exact() {
        // 5 Hz on a 4 ms tick with 20 ms latency: one sample every 50 ticks, each
        // delivered 5 ticks after its time of validity.
        let spec = Spec {
            period_us: 200_000,
            latency_us: 20_000,
            ..Spec::<3>::ideal(4000)
        };
        let out = run(spec, 2500, 4000);
        assert_eq!(out.len(), 50, "10 s at 5 Hz");
        for (k, (at, s)) in out.iter().enumerate() {
            assert_eq!(s.t_us, k as u64 * 200_000);
            assert_eq!(*at - s.t_us, 20_000);
        }
    }

    #[test]
    fn dropouts_follow_their_probability_and_windows() {
        let spec = Spec {
            dropout_probability: 0.1,
            dropouts: windows_us(&[[100.0, 130.0]]),
            ..Spec::<2>::ideal(1_000_000)
        };
        let out = run(spec, 10_000, 1_000_000);
        let inside = out
            .iter()
            .filter(|(_, s)| (100..130).contains(&(s.t_us / 1_000_000)));
        assert!(inside.clone().count() == 30 && inside.into_iter().all(|(_, s)| s.dropped));
        let outside: Vec<_> = out
            .iter()
            .filter(|(_, s)| !(100..130).contains(&(s.t_us / 1_000_000)))
            .collect();
        let lost = outside.iter().filter(|(_, s)| s.dropped).count() as f64;
        let p = lost / outside.len() as f64;
        println!("dropout rate outside the window: {p:.4} (0.1)");
        // Binomial sd sqrt(0.1 0.9 / 9970) = 0.003: 4 standard errors.
        assert!((p - 0.1).abs() < 0.012, "{p}");
    }

    #[test]
    fn outliers_are_counted_and_have_the_magnitude() {
        let spec = Spec {
            outlier_probability: 0.05,
            outlier_magnitude: 5.0,
            ..Spec::<2>::ideal(1_000_000)
        };
        let mut c = Channel::new(spec, 3, 0);
        let mut spikes = 0;
        for k in 0..20_000u64 {
            let s = c.tick(k * 1_000_000, || [1.0, 2.0]).unwrap();
            let err = (s.value[0] - 1.0).hypot(s.value[1] - 2.0);
            assert_eq!(s.outlier, err > 1.0);
            if s.outlier {
                assert!((err - 5.0).abs() < 1e-9, "{err}");
                spikes += 1;
            }
        }
        assert_eq!(c.stats().outliers, spikes);
        println!("outliers: {spikes} of 20000 (expected 1000)");
        // Binomial sd 30.8: 4 standard errors.
        assert!((spikes as f64 - 1000.0).abs() < 124.0, "{spikes}");
    }

    #[test]
    fn events_do_not_change_the_noise() {
        let noisy = Spec {
            sigma: 1.0,
            ..Spec::<3>::ideal(4000)
        };
        let eventful = Spec {
            dropout_probability: 0.3,
            ..noisy.clone()
        };
        let a = run(noisy, 1000, 4000);
        let b = run(eventful, 1000, 4000);
        let kept: Vec<_> = b.iter().filter(|(_, s)| !s.dropped).collect();
        assert!(kept.len() < 800);
        for (_, s) in kept {
            assert_eq!(s.value, a[(s.t_us / 4000) as usize].1.value);
        }
    }
}
