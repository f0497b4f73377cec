//! The Doppler velocity log (a Water Linked A50-class DVL, bottom track): the
//! vehicle's velocity over the ground in the body frame (m/s, FRD), `(u, v, w)` of the
//! plant's body velocity (the plant's `nu` is over ground, so a water current does not
//! appear in it: bottom track, not water track).
//!
//! Besides the common error model, the DVL can lose bottom lock (too high above the
//! bottom, a soft or steep bottom, aeration): with `lock_loss_probability` per sample
//! or in the windows `lock_losses` of simulation time, a sample goes out without a
//! velocity (NaN, the bridge's VISION_SPEED_ESTIMATE convention), where a dropout sends
//! nothing at all. The lock draws come from their own stream (one per sample).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use model::Vector4;

use super::channel::{self, Channel, ChannelStats, Spec};
use super::config::{self, DvlConfig};

/// The true bottom-track velocity (m/s, body FRD) of body velocity `nu`.
pub fn velocity(nu: &Vector4) -> [f64; 3] {
    [nu[0], nu[1], nu[2]]
}

/// One DVL reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DvlReading {
    /// Time of validity (us of simulation time).
    pub time_usec: u64,
    /// Velocity over ground (m/s, body FRD); NaN without bottom lock.
    pub velocity: [f64; 3],
    /// Standard deviation of the noise per axis (m/s).
    pub sigma: f64,
    /// Bottom lock (false: the velocity is NaN).
    pub locked: bool,
}

/// The DVL.
#[derive(Debug, Clone)]
pub struct Dvl {
    channel: Channel<3>,
    lock_loss_probability: f64,
    lock_losses: Vec<(u64, u64)>,
    lock: ChaCha8Rng,
    lost: u64,
}

/// The DVL's statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct DvlStats {
    /// The common ones.
    #[serde(flatten)]
    pub channel: ChannelStats,
    /// Readings sent without bottom lock.
    pub lock_lost: u64,
}

impl Dvl {
    /// The DVL of `cfg` (checked) on tick `tick_us`, streams of sensor `k` of `seed`
    /// (and stream `64 + k` for the lock).
    pub fn new(cfg: &DvlConfig, tick_us: u64, seed: u64, k: u64) -> Self {
        Dvl {
            channel: Channel::new(Spec::resolve(&cfg.common(), &config::DVL, tick_us), seed, k),
            lock_loss_probability: cfg.lock_loss_probability.unwrap_or(0.0),
            lock_losses: channel::windows_us(cfg.lock_losses.as_deref().unwrap_or_default()),
            lock: channel::stream(seed, 64 + k),
            lost: 0,
        }
    }

    /// The reading delivered at tick `t_us` (its time of validity `latency` earlier),
    /// the body velocity being `nu`.
    pub fn tick(&mut self, t_us: u64, nu: &Vector4) -> Option<DvlReading> {
        let s = self.channel.tick(t_us, || velocity(nu))?;
        let u: f64 = self.lock.random();
        if s.dropped {
            return None;
        }
        let locked =
            u >= self.lock_loss_probability && !channel::in_windows(&self.lock_losses, s.t_us);
        self.lost += u64::from(!locked);
        Some(DvlReading {
            time_usec: s.t_us,
            velocity: if locked { s.value } else { [f64::NAN; 3] },
            sigma: self.channel.spec().sigma,
            locked,
        })
    }

    /// What it produced.
    pub fn stats(&self) -> DvlStats {
        DvlStats {
            channel: self.channel.stats(),
            lock_lost: self.lost,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dvl(text: &str) -> Dvl {
        let cfg: DvlConfig =
            model::config::parse_toml(text, std::path::Path::new("t.toml")).unwrap();
        Dvl::new(&cfg, 4000, 11, 4)
    }

    #[test]
    fn velocity_at_5_hz_with_its_noise() {
        let mut d = dvl("sigma = 0.01\n");
        let nu = Vector4::new(0.4, -0.1, 0.05, 0.2);
        let mut out = vec![];
        for k in 0..500_000u64 {
            if let Some(r) = d.tick(k * 4000, &nu) {
                assert_eq!(r.time_usec, k * 4000, "no latency by default");
                out.push(r);
            }
        }
        assert_eq!(out.len(), 10_000, "2000 s at 5 Hz");
        for (axis, truth) in [0.4, -0.1, 0.05].into_iter().enumerate() {
            let v: Vec<f64> = out.iter().map(|r| r.velocity[axis]).collect();
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 9999.0).sqrt();
            println!("dvl axis {axis}: mean {m:.5} ({truth}), sd {sd:.5} (0.01)");
            assert!((m - truth).abs() < 5e-4 && (sd / 0.01 - 1.0).abs() < 0.04);
        }
    }

    #[test]
    fn bottom_lock_is_lost_in_its_windows_and_at_its_rate() {
        let mut d =
            dvl("rate_hz = 10.0\nlock_loss_probability = 0.2\nlock_losses = [[30.0, 60.0]]\n");
        let nu = Vector4::new(0.3, 0.0, 0.0, 0.0);
        let (mut n, mut lost) = (0, 0);
        for k in 0..250_000u64 {
            let Some(r) = d.tick(k * 4000, &nu) else {
                continue;
            };
            assert_eq!(r.locked, !r.velocity[0].is_nan());
            assert!(r.velocity.iter().all(|v| v.is_nan() != r.locked));
            if (30_000_000..60_000_000).contains(&r.time_usec) {
                assert!(!r.locked, "in the window");
            } else {
                n += 1;
                lost += u64::from(!r.locked);
            }
        }
        let p = lost as f64 / n as f64;
        println!("lock lost outside the window: {p:.4} of {n} (0.2)");
        assert!(n == 9700 && (p - 0.2).abs() < 0.017, "{p}");
        assert_eq!(d.stats().lock_lost, lost + 300);
    }

    #[test]
    fn dropouts_send_nothing() {
        let mut d = dvl("dropouts = [[1.0, 2.0]]\nlatency = 0.02\n");
        let got: Vec<u64> = (0..1000u64)
            .filter_map(|k| d.tick(k * 4000, &Vector4::zeros()))
            .map(|r| r.time_usec)
            .collect();
        let expected: Vec<u64> = (0..20u64)
            .map(|k| k * 200_000)
            .filter(|t| !(1_000_000..2_000_000).contains(t))
            .collect();
        assert_eq!(got, expected);
        assert_eq!(d.stats().channel.dropped, 5);
    }
}
