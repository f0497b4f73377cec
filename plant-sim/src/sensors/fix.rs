//! Acoustic position fixes (USBL or LBL, e.g. a Water Linked Underwater GPS): the
//! vehicle's north and east (m) about the local origin, sampled at `rate_hz`,
//! delivered `latency` later (0.2 to 1 s for real systems) with their time of validity,
//! and converted to latitude and longitude on the daemon's flat earth
//! (`mission::items::check::Origin`: north = dlat R, east = dlon R cos(lat0), R the
//! WGS-84 equatorial radius). The depth is not part of the fix (the Underwater GPS
//! takes it from the vehicle's own pressure sensor; GPS_INPUT then ignores alt).
//!
//! Noise, bias, random walk and outliers are horizontal (m, per axis north and east;
//! an outlier is a jump of `outlier_magnitude` in a random horizontal direction). A
//! lost fix (dropout) goes out as "no fix" when `report_no_fix` (what the Underwater
//! GPS extension of BlueOS does) or not at all.

use super::channel::{Channel, ChannelStats, Spec};
use super::config::{self, FixConfig};

/// WGS-84 equatorial radius (m): the daemon's flat-earth radius.
pub const EARTH_RADIUS: f64 = 6_378_137.0;

/// Milliseconds in a GPS week.
pub const WEEK_MS: u64 = 604_800_000;

/// Latitude and longitude (deg) of the point `north`, `east` (m) of `origin` (deg),
/// flat earth: the inverse of the daemon's `Origin::to_local`.
pub fn to_global(origin: [f64; 2], north: f64, east: f64) -> (f64, f64) {
    let lat = origin[0] + (north / EARTH_RADIUS).to_degrees();
    let lon = origin[1] + (east / (EARTH_RADIUS * origin[0].to_radians().cos())).to_degrees();
    (lat, lon)
}

/// GPS week and time of week (ms) of simulation time `t_us`, simulation time 0 being
/// the start of week `week0`.
pub fn gps_time(week0: u16, t_us: u64) -> (u16, u32) {
    let ms = u64::from(week0) * WEEK_MS + t_us / 1000;
    ((ms / WEEK_MS) as u16, (ms % WEEK_MS) as u32)
}

/// One fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixReading {
    /// Time of validity (us of simulation time).
    pub time_usec: u64,
    /// GPS week of the time of validity.
    pub week: u16,
    /// GPS time of week of the time of validity (ms).
    pub week_ms: u32,
    /// Latitude (deg); meaningless without a fix.
    pub lat: f64,
    /// Longitude (deg); meaningless without a fix.
    pub lon: f64,
    /// Standard deviation per horizontal axis (m).
    pub sigma: f64,
    /// A valid fix (false: "no fix").
    pub valid: bool,
}

/// The acoustic positioning system.
#[derive(Debug, Clone)]
pub struct Fix {
    channel: Channel<2>,
    origin: [f64; 2],
    week0: u16,
    report_no_fix: bool,
}

impl Fix {
    /// The system of `cfg` (checked) on tick `tick_us`, streams of sensor `k` of `seed`.
    pub fn new(cfg: &FixConfig, tick_us: u64, seed: u64, k: u64) -> Self {
        Fix {
            channel: Channel::new(Spec::resolve(&cfg.common(), &config::FIX, tick_us), seed, k),
            origin: cfg.origin.unwrap_or(config::ORIGIN),
            week0: cfg.gps_week.unwrap_or(config::GPS_WEEK),
            report_no_fix: cfg.report_no_fix.unwrap_or(true),
        }
    }

    /// The fix delivered at tick `t_us`, the vehicle being at `north`, `east` (m).
    pub fn tick(&mut self, t_us: u64, north: f64, east: f64) -> Option<FixReading> {
        let s = self.channel.tick(t_us, || [north, east])?;
        if s.dropped && !self.report_no_fix {
            return None;
        }
        let (lat, lon) = if s.dropped {
            (0.0, 0.0)
        } else {
            to_global(self.origin, s.value[0], s.value[1])
        };
        let (week, week_ms) = gps_time(self.week0, s.t_us);
        Some(FixReading {
            time_usec: s.t_us,
            week,
            week_ms,
            lat,
            lon,
            sigma: self.channel.spec().sigma,
            valid: !s.dropped,
        })
    }

    /// The local origin (deg).
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }

    /// What it produced.
    pub fn stats(&self) -> ChannelStats {
        self.channel.stats()
    }
}

/// North and east (m) of `lat`, `lon` (deg) about `origin`: the daemon's
/// `Origin::to_local`, for checks.
pub fn to_local(origin: [f64; 2], lat: f64, lon: f64) -> (f64, f64) {
    let north = (lat - origin[0]).to_radians() * EARTH_RADIUS;
    let east = (lon - origin[1]).to_radians() * EARTH_RADIUS * origin[0].to_radians().cos();
    (north, east)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fix(text: &str) -> Fix {
        let cfg: FixConfig =
            model::config::parse_toml(text, std::path::Path::new("t.toml")).unwrap();
        Fix::new(&cfg, 4000, 21, 5)
    }

    #[test]
    fn the_flat_earth_is_the_daemons() {
        // The daemon's survey: 5 m north of 43.2950 is 43.2950449 (survey6.waypoints).
        let (lat, lon) = to_global(config::ORIGIN, 5.0, 0.0);
        assert!((lat - 43.295_044_9).abs() < 1e-7 && lon == 5.37, "{lat}");
        // 5 m east is 5.3700617.
        let (_, lon) = to_global(config::ORIGIN, 0.0, 5.0);
        assert!((lon - 5.370_061_7).abs() < 1e-7, "{lon}");
        let (lat, lon) = to_global(config::ORIGIN, -12.5, 40.25);
        let (n, e) = to_local(config::ORIGIN, lat, lon);
        assert!((n + 12.5).abs() < 1e-9 && (e - 40.25).abs() < 1e-9);
    }

    #[test]
    fn gps_time_rolls_over_at_the_end_of_the_week() {
        assert_eq!(gps_time(2400, 0), (2400, 0));
        assert_eq!(gps_time(2400, 1_500_000), (2400, 1500));
        assert_eq!(gps_time(2400, 604_800_000_000 + 2_000), (2401, 2));
    }

    #[test]
    fn fixes_are_late_noisy_and_sometimes_wild() {
        // 1 Hz, 0.2 m, 0.5 s late, 2 % of 5 m spikes, 5 % lost, 30 s lost from 100 s.
        let mut f = fix(
            "sigma = 0.2\nlatency = 0.5\noutlier_probability = 0.02\noutlier_magnitude = 5.0\n\
             dropout_probability = 0.05\ndropouts = [[100.0, 130.0]]\n",
        );
        let (north, east) = (12.0, -7.0);
        let (mut errs, mut spikes, mut lost, mut n) = (vec![], 0u64, 0u64, 0u64);
        for k in 0..2_500_000u64 {
            let t = k * 4000;
            let Some(r) = f.tick(t, north, east) else {
                continue;
            };
            n += 1;
            assert_eq!(
                t - r.time_usec,
                500_000,
                "delivered 0.5 s after its validity"
            );
            assert_eq!(r.time_usec % 1_000_000, 0, "sampled on the second");
            assert_eq!(gps_time(2400, r.time_usec), (r.week, r.week_ms));
            if (100_000_000..130_000_000).contains(&r.time_usec) {
                assert!(!r.valid);
            }
            if !r.valid {
                lost += 1;
                continue;
            }
            let (dn, de) = to_local(f.origin(), r.lat, r.lon);
            let err = (dn - north).hypot(de - east);
            if err > 2.5 {
                spikes += 1;
            } else {
                errs.push(((dn - north), (de - east)));
            }
        }
        assert_eq!(n, 10_000, "10000 s at 1 Hz");
        let st = f.stats();
        println!(
            "fixes: {n}, lost {lost} ({} by the window), spikes {spikes}",
            30
        );
        assert_eq!((st.dropped, st.outliers), (lost, spikes));
        // 30 in the window, 5 % of the other 9970 (sd 22); 2 % of the kept (sd 14).
        assert!((lost as f64 - 30.0 - 498.5).abs() < 90.0, "{lost}");
        assert!(
            (spikes as f64 - 0.02 * (n - lost) as f64).abs() < 60.0,
            "{spikes}"
        );
        let sd_n = (errs.iter().map(|e| e.0 * e.0).sum::<f64>() / errs.len() as f64).sqrt();
        let sd_e = (errs.iter().map(|e| e.1 * e.1).sum::<f64>() / errs.len() as f64).sqrt();
        println!("fix error sd: north {sd_n:.4}, east {sd_e:.4} (0.2)");
        // lat/lon are quantized to 1e-7 deg by GPS_INPUT only, not here.
        assert!((sd_n / 0.2 - 1.0).abs() < 0.04 && (sd_e / 0.2 - 1.0).abs() < 0.04);
    }

    #[test]
    fn a_lost_fix_can_be_silent() {
        let mut f = fix("dropouts = [[0.0, 3.0]]\nreport_no_fix = false\nlatency = 0.0\n");
        let times: Vec<u64> = (0..1500u64)
            .filter_map(|k| f.tick(k * 4000, 0.0, 0.0))
            .map(|r| r.time_usec)
            .collect();
        assert_eq!(times, [3_000_000, 4_000_000, 5_000_000]);
    }
}
