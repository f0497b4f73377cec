//! The pressure sensor (a Bar30-class absolute transducer): `p = p_atm + rho g d`, with
//! `d` the depth (m, NED z, positive down; 0 above the surface: the sensor then reads
//! the atmosphere), `rho` the water density (kg/m^3), `g` gravity (m/s^2) and `p_atm`
//! the atmospheric pressure (Pa). Noise, bias, random walk and outliers are given as
//! depth (m) and act on `d` after its floor at the surface (a surfaced vehicle reads
//! the atmosphere plus noise). The sensor reports the pressure (Pa; HIL_SENSOR's
//! abs_pressure, in hPa), the depth it implies (HIL_SENSOR's pressure_alt is its
//! negative) and the water temperature (deg C, a constant).
//!
//! A scripted failure: in the windows `failures` (simulation time, s, `[start, end)`
//! on the sample's time of validity) each reading is NaN (`failure = "nan"`, the
//! default) or the last reading before the window, repeated bit for bit (`"stuck"`;
//! NaN when the window starts with the first sample). The noise streams draw as ever,
//! so the rest of the run is unchanged.

use super::channel::{self, Channel, ChannelStats, Spec};
use super::config::{self, PressureConfig, PressureFailure};

/// Absolute pressure (Pa) at depth `depth` (m, positive down).
pub fn pascal(depth: f64, density: f64, gravity: f64, atmosphere: f64) -> f64 {
    atmosphere + density * gravity * depth.max(0.0)
}

/// Depth (m) of absolute pressure `pa` (Pa): the inverse of [`pascal`] below the surface.
pub fn depth_of(pa: f64, density: f64, gravity: f64, atmosphere: f64) -> f64 {
    (pa - atmosphere) / (density * gravity)
}

/// One reading of the pressure sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// Time of validity (us).
    pub t_us: u64,
    /// Absolute pressure (Pa).
    pub pressure_pa: f64,
    /// The depth it implies (m).
    pub depth: f64,
    /// Temperature (deg C).
    pub temperature: f64,
}

/// The pressure sensor.
#[derive(Debug, Clone)]
pub struct Pressure {
    channel: Channel<1>,
    density: f64,
    gravity: f64,
    atmosphere: f64,
    temperature: f64,
    failures: Vec<(u64, u64)>,
    failure: PressureFailure,
    /// The latest reading outside the failure windows.
    last: Option<Reading>,
    failed: u64,
}

impl Pressure {
    /// The sensor of `cfg` (checked), gravity `gravity`, on tick `tick_us`, its noise on
    /// the streams of sensor `k` of `seed`.
    pub fn new(cfg: &PressureConfig, gravity: f64, tick_us: u64, seed: u64, k: u64) -> Self {
        let (density, atmosphere, temperature) = config::WATER;
        Pressure {
            channel: Channel::new(
                Spec::resolve(&cfg.common(), &config::PRESSURE, tick_us),
                seed,
                k,
            ),
            density: cfg.water_density.unwrap_or(density),
            gravity,
            atmosphere: cfg.atmospheric_pressure.unwrap_or(atmosphere),
            temperature: cfg.temperature.unwrap_or(temperature),
            failures: channel::windows_us(cfg.failures.as_deref().unwrap_or_default()),
            failure: cfg.failure.unwrap_or_default(),
            last: None,
            failed: 0,
        }
    }

    /// The reading delivered at tick `t_us` (none when no sample is due or it was
    /// lost), the true depth being `depth` (m).
    pub fn tick(&mut self, t_us: u64, depth: f64) -> Option<Reading> {
        let s = self.channel.tick(t_us, || [depth.max(0.0)])?;
        if s.dropped {
            return None;
        }
        // The truth is floored at the surface, the noise is not.
        let pa = self.atmosphere + self.density * self.gravity * s.value[0];
        let r = Reading {
            t_us: s.t_us,
            pressure_pa: pa,
            depth: depth_of(pa, self.density, self.gravity, self.atmosphere),
            temperature: self.temperature,
        };
        if !channel::in_windows(&self.failures, s.t_us) {
            self.last = Some(r);
            return Some(r);
        }
        self.failed += 1;
        let nan = Reading {
            pressure_pa: f64::NAN,
            depth: f64::NAN,
            ..r
        };
        Some(match (self.failure, self.last) {
            (PressureFailure::Stuck, Some(last)) => Reading {
                t_us: s.t_us,
                ..last
            },
            _ => nan,
        })
    }

    /// Readings sent failed (in a `failures` window).
    pub fn failed(&self) -> u64 {
        self.failed
    }

    /// What it produced.
    pub fn stats(&self) -> ChannelStats {
        self.channel.stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensor(text: &str) -> Pressure {
        let cfg: PressureConfig =
            model::config::parse_toml(text, std::path::Path::new("t.toml")).unwrap();
        Pressure::new(&cfg, 9.80665, 4000, 5, 3)
    }

    #[test]
    fn pressure_is_atmosphere_plus_the_water_column() {
        // 10 m of sea water: 1025 x 9.80665 x 10 = 100518 Pa above 101325.
        let p = pascal(10.0, 1025.0, 9.80665, 101_325.0);
        assert!((p - 201_843.16).abs() < 0.01, "{p}");
        assert_eq!(pascal(-0.3, 1025.0, 9.80665, 101_325.0), 101_325.0);
        assert!((depth_of(p, 1025.0, 9.80665, 101_325.0) - 10.0).abs() < 1e-12);
        // 1 cm of depth is 1.005 hPa.
        let cm = pascal(0.01, 1025.0, 9.80665, 0.0) / 100.0;
        assert!((cm - 1.005).abs() < 1e-3, "{cm}");
    }

    #[test]
    fn depth_noise_is_the_configured_sigma() {
        let mut s = sensor("sigma = 0.01\nbias = 0.05\natmospheric_pressure = 100000.0\n");
        let d: Vec<f64> = (0..20_000u64)
            .map(|k| s.tick(k * 4000, 3.0).unwrap())
            .map(|r| {
                assert!((r.depth - depth_of(r.pressure_pa, 1025.0, 9.80665, 1e5)).abs() < 1e-9);
                r.depth
            })
            .collect();
        let m = d.iter().sum::<f64>() / d.len() as f64;
        let sd = (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt();
        println!("depth: mean {m:.5} (3.05), sd {sd:.5} (0.01)");
        assert!((m - 3.05).abs() < 4e-4 && (sd / 0.01 - 1.0).abs() < 0.03);
        assert_eq!(s.stats().samples, 20_000);
    }

    #[test]
    fn a_failure_window_gives_nan_or_the_last_reading_and_changes_nothing_else() {
        let base = "sigma = 0.01\nrate_hz = 50.0\n";
        let mut ok = sensor(base);
        let mut nan = sensor(&format!("{base}failures = [[1.0, 2.0]]\n"));
        let mut stuck = sensor(&format!(
            "{base}failures = [[1.0, 2.0]]\nfailure = \"stuck\"\n"
        ));
        let (mut before, mut failed) = (None, 0);
        for k in 0..1000u64 {
            let t = k * 4000;
            let (a, b, c) = (ok.tick(t, 3.0), nan.tick(t, 3.0), stuck.tick(t, 3.0));
            let Some(a) = a else {
                assert!(b.is_none() && c.is_none());
                continue;
            };
            let (b, c) = (b.unwrap(), c.unwrap());
            if (1_000_000..2_000_000).contains(&a.t_us) {
                failed += 1;
                assert!(b.pressure_pa.is_nan() && b.depth.is_nan());
                let last: Reading = before.unwrap();
                assert_eq!((c.pressure_pa, c.t_us), (last.pressure_pa, a.t_us));
            } else {
                assert_eq!((a, a), (b, c), "the same noise outside the window");
                before = Some(a);
            }
        }
        assert_eq!((failed, nan.failed(), stuck.failed()), (50, 50, 50));
        let bad: config::SensorsConfig = model::config::parse_toml(
            "[pressure]\nfailures = [[2.0, 1.0]]\n",
            std::path::Path::new("t.toml"),
        )
        .unwrap();
        let mut p = model::Problems::new();
        bad.check(0.004, &mut p);
        assert!(
            format!("{p:?}").contains("sensors.pressure.failures[0]"),
            "{p:?}"
        );
    }
}
