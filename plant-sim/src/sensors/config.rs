//! The `[sensors]` table of a scenario file and its checks ([docs/sensors.md]).
//!
//! Every sensor table takes the same error-model keys (rate, noise, bias, random walk,
//! latency, dropouts, outliers, see [`Common`]) plus its own; each key is optional and
//! falls back to the sensor's default ([`Defaults`]). A sensor whose table is absent is
//! not simulated. Unknown keys are refused by the parser; values by [`SensorsConfig::check`].
//!
//! [docs/sensors.md]: ../../../docs/sensors.md

use serde::Deserialize;

use model::Problems;

/// A number for every axis, or one array element per axis.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged, expecting = "a number or an array of numbers, one per axis")]
pub enum Axes {
    /// The same value on every axis.
    All(f64),
    /// One value per axis.
    Each(Vec<f64>),
}

impl Axes {
    /// The values of `n` axes (`None` when an array has another length).
    pub fn values<const N: usize>(&self) -> Option<[f64; N]> {
        match self {
            Axes::All(v) => Some([*v; N]),
            Axes::Each(v) => v.as_slice().try_into().ok(),
        }
    }
}

/// The error-model keys every sensor table takes, as written (None: the default).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Common {
    /// Sample rate (Hz); its period must be a whole number of lockstep ticks.
    pub rate_hz: Option<f64>,
    /// White-noise standard deviation, per axis (the sensor's unit).
    pub sigma: Option<f64>,
    /// Constant bias (the sensor's unit), a number or one per axis.
    pub bias: Option<Axes>,
    /// Random walk of the bias (the sensor's unit per square root of a second).
    pub random_walk: Option<f64>,
    /// Delay from the time of validity to the emission (s), a whole number of ticks.
    pub latency: Option<f64>,
    /// Probability that a sample is lost.
    pub dropout_probability: Option<f64>,
    /// Windows `[start, end)` of simulation time (s) whose samples are lost.
    pub dropouts: Vec<[f64; 2]>,
    /// Probability that a sample is an outlier.
    pub outlier_probability: Option<f64>,
    /// Size of an outlier (the sensor's unit), in a random direction.
    pub outlier_magnitude: Option<f64>,
}

/// Defines a sensor table: the [`Common`] keys plus the sensor's own (all optional).
macro_rules! sensor_table {
    ($(#[$doc:meta])* $name:ident { $($(#[$fdoc:meta])* $field:ident: $ty:ty,)* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Default, PartialEq, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// Sample rate (Hz).
            #[serde(default)]
            pub rate_hz: Option<f64>,
            /// White-noise standard deviation per axis.
            #[serde(default)]
            pub sigma: Option<f64>,
            /// Constant bias, a number or one per axis.
            #[serde(default)]
            pub bias: Option<Axes>,
            /// Random walk of the bias (per square root of a second).
            #[serde(default)]
            pub random_walk: Option<f64>,
            /// Latency (s).
            #[serde(default)]
            pub latency: Option<f64>,
            /// Probability that a sample is lost.
            #[serde(default)]
            pub dropout_probability: Option<f64>,
            /// Windows `[start, end)` (s) whose samples are lost.
            #[serde(default)]
            pub dropouts: Vec<[f64; 2]>,
            /// Probability that a sample is an outlier.
            #[serde(default)]
            pub outlier_probability: Option<f64>,
            /// Size of an outlier.
            #[serde(default)]
            pub outlier_magnitude: Option<f64>,
            $($(#[$fdoc])* #[serde(default)] pub $field: Option<$ty>,)*
        }

        impl $name {
            /// The error-model keys.
            pub fn common(&self) -> Common {
                Common {
                    rate_hz: self.rate_hz,
                    sigma: self.sigma,
                    bias: self.bias.clone(),
                    random_walk: self.random_walk,
                    latency: self.latency,
                    dropout_probability: self.dropout_probability,
                    dropouts: self.dropouts.clone(),
                    outlier_probability: self.outlier_probability,
                    outlier_magnitude: self.outlier_magnitude,
                }
            }
        }
    };
}

sensor_table! {
    /// `[sensors.accel]`: the accelerometer (m/s^2, body FRD).
    AccelConfig {
        /// Full-scale range per axis (m/s^2): a reading beyond it reads the range, as a
        /// MEMS accelerometer clips. Default 16 g ([`ACCEL_RANGE`]).
        range: f64,
    }
}

sensor_table! {
    /// `[sensors.gyro]`: the gyroscope (rad/s, body FRD).
    GyroConfig {}
}

sensor_table! {
    /// `[sensors.mag]`: the magnetometer (gauss, body FRD) and the earth's field.
    MagConfig {
        /// Total intensity of the earth's field (gauss).
        intensity: f64,
        /// Inclination (deg, positive down).
        inclination: f64,
        /// Declination (deg, positive east of true north).
        declination: f64,
    }
}

sensor_table! {
    /// `[sensors.pressure]`: absolute pressure; noise, bias and outliers as depth (m).
    PressureConfig {
        /// Water density (kg/m^3).
        water_density: f64,
        /// Atmospheric pressure at the surface (Pa).
        atmospheric_pressure: f64,
        /// Water temperature the sensor reports (deg C).
        temperature: f64,
        /// Windows `[start, end)` (s) in which the sensor fails (see `failure`).
        failures: Vec<[f64; 2]>,
        /// How it fails in those windows: NaN readings, or stuck at its last reading.
        failure: PressureFailure,
    }
}

/// How the pressure sensor fails in its `failures` windows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureFailure {
    /// Every reading NaN (a dead transducer, a broken I2C read).
    #[default]
    Nan,
    /// The very reading before the window, repeated (a frozen driver).
    Stuck,
}

sensor_table! {
    /// `[sensors.dvl]`: bottom-track velocity over ground (m/s, body FRD).
    DvlConfig {
        /// Probability that a sample has no bottom lock.
        lock_loss_probability: f64,
        /// Windows `[start, end)` (s) without bottom lock.
        lock_losses: Vec<[f64; 2]>,
    }
}

sensor_table! {
    /// `[sensors.fix]`: acoustic position fixes (USBL/LBL), north and east (m).
    FixConfig {
        /// Latitude and longitude (deg) of the local origin (flat earth).
        origin: [f64; 2],
        /// GPS week of simulation time 0 (GPS_INPUT's time_week).
        gps_week: u16,
        /// A lost fix goes out as GPS_FIX_TYPE_NO_FIX (true) or not at all (false).
        report_no_fix: bool,
    }
}

/// The `[sensors]` table of a scenario file.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsConfig {
    /// Keep sending the ideal pose (ODOMETRY) as the lockstep message (default true);
    /// false: HIL_SENSOR is the lockstep message and no ODOMETRY goes out.
    #[serde(default)]
    pub ideal_pose: Option<bool>,
    /// Gravity (m/s^2), for the accelerometer and the pressure.
    #[serde(default)]
    pub gravity: Option<f64>,
    /// The accelerometer.
    #[serde(default)]
    pub accel: Option<AccelConfig>,
    /// The gyroscope.
    #[serde(default)]
    pub gyro: Option<GyroConfig>,
    /// The magnetometer.
    #[serde(default)]
    pub mag: Option<MagConfig>,
    /// The pressure sensor.
    #[serde(default)]
    pub pressure: Option<PressureConfig>,
    /// The Doppler velocity log.
    #[serde(default)]
    pub dvl: Option<DvlConfig>,
    /// The acoustic position fixes.
    #[serde(default)]
    pub fix: Option<FixConfig>,
}

/// Standard gravity (m/s^2), PX4's CONSTANTS_ONE_G.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// A sensor's defaults and bounds, in its unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Defaults {
    /// Number of axes.
    pub axes: usize,
    /// Sample rate (Hz); None: the lockstep tick.
    pub rate_hz: Option<f64>,
    /// White noise.
    pub sigma: f64,
    /// Latency (s).
    pub latency: f64,
    /// Largest sigma, bias and outlier allowed.
    pub max: f64,
}

/// The accelerometer's default full-scale range (m/s^2): 16 g, the largest range of
/// the MEMS IMUs autopilots carry (ICM-20602, ICM-42688-P, BMI088's accelerometer is
/// 24 g).
pub const ACCEL_RANGE: f64 = 16.0 * STANDARD_GRAVITY;

/// Defaults of the accelerometer (m/s^2).
pub const ACCEL: Defaults = Defaults {
    axes: 3,
    rate_hz: None,
    sigma: 0.02,
    latency: 0.0,
    max: 100.0,
};
/// Defaults of the gyroscope (rad/s).
pub const GYRO: Defaults = Defaults {
    axes: 3,
    rate_hz: None,
    sigma: 0.001,
    latency: 0.0,
    max: 10.0,
};
/// Defaults of the magnetometer (gauss).
pub const MAG: Defaults = Defaults {
    axes: 3,
    rate_hz: None,
    sigma: 0.002,
    latency: 0.0,
    max: 2.0,
};
/// Defaults of the pressure sensor (m of depth).
pub const PRESSURE: Defaults = Defaults {
    axes: 1,
    rate_hz: None,
    sigma: 0.01,
    latency: 0.0,
    max: 100.0,
};
/// Defaults of the DVL (m/s).
pub const DVL: Defaults = Defaults {
    axes: 3,
    rate_hz: Some(5.0),
    sigma: 0.01,
    latency: 0.0,
    max: 10.0,
};
/// Defaults of the acoustic fixes (m, north and east).
pub const FIX: Defaults = Defaults {
    axes: 2,
    rate_hz: Some(1.0),
    sigma: 0.2,
    latency: 0.5,
    max: 1000.0,
};

/// Default earth field: 0.5 gauss, inclination 60 deg, declination 0.
pub const FIELD: (f64, f64, f64) = (0.5, 60.0, 0.0);
/// Default water density (kg/m^3), atmospheric pressure (Pa), temperature (deg C).
pub const WATER: (f64, f64, f64) = (1025.0, 101_325.0, 15.0);
/// Default local origin (deg): the daemon's default (config/autopilot.toml).
pub const ORIGIN: [f64; 2] = [43.2950, 5.3700];
/// Default GPS week of simulation time 0 (January 2026).
pub const GPS_WEEK: u16 = 2400;

/// Whether `x` is a whole multiple (at least 1) of `unit`, as scenario.rs checks the
/// sensor period against the integration step.
pub fn whole_multiple(x: f64, unit: f64) -> bool {
    let ratio = x / unit;
    ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-6
}

impl Common {
    /// Records every problem of the keys of sensor `name` (`sensors.accel`, ...) with
    /// lockstep tick `tick` (s).
    pub fn check(&self, name: &str, d: &Defaults, tick: f64, p: &mut Problems) {
        let f = |key: &str| format!("{name}.{key}");
        if let Some(rate) = self.rate_hz {
            p.range(f("rate_hz"), rate, 1e-3, 1.0 / tick);
            if rate.is_finite() && rate > 0.0 {
                p.check(
                    whole_multiple(1.0 / rate, tick),
                    f("rate_hz"),
                    format!(
                        "the period 1/{rate} s must be a whole number of lockstep ticks \
                         of {tick} s (sensor_rate_hz)"
                    ),
                );
            }
        }
        if let Some(s) = self.sigma {
            p.range(f("sigma"), s, 0.0, d.max);
        }
        match self.bias.as_ref().map(|b| b.clone_values(d.axes)) {
            Some(None) => p.push(
                f("bias"),
                format!("needs one number or an array of {} (one per axis)", d.axes),
            ),
            Some(Some(v)) => {
                for (i, b) in v.iter().enumerate() {
                    p.range(format!("{name}.bias[{i}]"), *b, -d.max, d.max);
                }
            }
            None => {}
        }
        if let Some(w) = self.random_walk {
            p.range(f("random_walk"), w, 0.0, d.max);
        }
        if let Some(l) = self.latency {
            p.range(f("latency"), l, 0.0, 10.0);
            p.check(
                !(l.is_finite() && l > 0.0) || whole_multiple(l, tick),
                f("latency"),
                format!("{l} s must be a whole number of lockstep ticks of {tick} s"),
            );
        }
        for (key, v) in [
            ("dropout_probability", self.dropout_probability),
            ("outlier_probability", self.outlier_probability),
        ] {
            if let Some(v) = v {
                p.range(f(key), v, 0.0, 1.0);
            }
        }
        if let Some(m) = self.outlier_magnitude {
            p.range(f("outlier_magnitude"), m, 0.0, d.max);
        }
        check_windows(&format!("{name}.dropouts"), &self.dropouts, p);
    }
}

impl Axes {
    fn clone_values(&self, n: usize) -> Option<Vec<f64>> {
        match self {
            Axes::All(v) => Some(vec![*v; n]),
            Axes::Each(v) if v.len() == n => Some(v.clone()),
            Axes::Each(_) => None,
        }
    }
}

/// Checks windows `[start, end)` of simulation time: finite, 0 <= start < end.
pub fn check_windows(field: &str, windows: &[[f64; 2]], p: &mut Problems) {
    for (i, [a, b]) in windows.iter().enumerate() {
        p.check(
            a.is_finite() && b.is_finite() && *a >= 0.0 && a < b && *b <= 1e7,
            format!("{field}[{i}]"),
            format!("[{a}, {b}] must be a window [start, end) with 0 <= start < end <= 1e7 s"),
        );
    }
}

impl SensorsConfig {
    /// Records every problem of the table, for lockstep tick `tick` (s).
    pub fn check(&self, tick: f64, p: &mut Problems) {
        if let Some(g) = self.gravity {
            p.range("sensors.gravity", g, 1.0, 20.0);
        }
        if let Some(a) = &self.accel {
            a.common().check("sensors.accel", &ACCEL, tick, p);
            opt_range(p, "sensors.accel.range", a.range, 1.0, 2000.0);
        }
        if let Some(g) = &self.gyro {
            g.common().check("sensors.gyro", &GYRO, tick, p);
        }
        if let Some(m) = &self.mag {
            m.common().check("sensors.mag", &MAG, tick, p);
            opt_range(p, "sensors.mag.intensity", m.intensity, 1e-3, 2.0);
            opt_range(p, "sensors.mag.inclination", m.inclination, -90.0, 90.0);
            opt_range(p, "sensors.mag.declination", m.declination, -180.0, 180.0);
        }
        if let Some(s) = &self.pressure {
            s.common().check("sensors.pressure", &PRESSURE, tick, p);
            opt_range(
                p,
                "sensors.pressure.water_density",
                s.water_density,
                500.0,
                2000.0,
            );
            let atm = s.atmospheric_pressure;
            opt_range(
                p,
                "sensors.pressure.atmospheric_pressure",
                atm,
                10_000.0,
                200_000.0,
            );
            opt_range(p, "sensors.pressure.temperature", s.temperature, -5.0, 50.0);
            let windows = s.failures.as_deref().unwrap_or_default();
            check_windows("sensors.pressure.failures", windows, p);
        }
        if let Some(d) = &self.dvl {
            d.common().check("sensors.dvl", &DVL, tick, p);
            let prob = d.lock_loss_probability;
            opt_range(p, "sensors.dvl.lock_loss_probability", prob, 0.0, 1.0);
            let windows = d.lock_losses.as_deref().unwrap_or_default();
            check_windows("sensors.dvl.lock_losses", windows, p);
        }
        if let Some(x) = &self.fix {
            x.common().check("sensors.fix", &FIX, tick, p);
            if let Some([lat, lon]) = x.origin {
                p.range("sensors.fix.origin[0]", lat, -85.0, 85.0);
                p.range("sensors.fix.origin[1]", lon, -180.0, 180.0);
            }
            p.check(
                x.gps_week != Some(0),
                "sensors.fix.gps_week",
                "must be at least 1",
            );
        }
        let hil = self.accel.is_some()
            || self.gyro.is_some()
            || self.mag.is_some()
            || self.pressure.is_some();
        p.check(
            self.ideal_pose != Some(false) || hil,
            "sensors.ideal_pose",
            "false needs HIL_SENSOR as the lockstep message: add one of [sensors.accel], \
             [sensors.gyro], [sensors.mag], [sensors.pressure]",
        );
    }
}

fn opt_range(p: &mut Problems, field: &str, v: Option<f64>, lo: f64, hi: f64) {
    if let Some(v) = v {
        p.range(field, v, lo, hi);
    }
}
