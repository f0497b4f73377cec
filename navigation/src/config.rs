//! The front end's configuration: one typed struct per section, every field with a
//! default (so an empty table is the default configuration), unknown fields refused,
//! and [`NavConfig::validate`] listing every problem at once.

use serde::Deserialize;

use model::Problems;

/// The crate's one error type.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is not allowed (every problem is listed).
    #[error("invalid navigation configuration: {0}")]
    Invalid(Problems),
}

/// How a fix is fused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FixTiming {
    /// At its time of validity, then propagated to now through the stored history
    /// (the default and the right thing).
    AtValidity,
    /// As if it were valid when it arrives: kept for comparison (the tests measure what
    /// it costs) and for sources that give no time of validity.
    AtArrival,
}

/// Physical constants of the site.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Environment {
    /// Water density rho (kg/m^3).
    pub water_density: f64,
    /// Atmospheric pressure at the surface p_atm (Pa).
    pub atmospheric_pressure: f64,
    /// Gravity g (m/s^2).
    pub gravity: f64,
    /// Magnetic declination: azimuth of magnetic north east of true north (rad).
    pub magnetic_declination: f64,
}

/// The attitude filter (complementary, Mahony-type with decoupled heading).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AhrsConfig {
    /// Proportional gain of the tilt correction from the accelerometer (rad/s per rad).
    pub tilt_kp: f64,
    /// Integral gain of the tilt correction: x/y gyro bias (1/s^2).
    pub tilt_ki: f64,
    /// Proportional gain of the heading correction from the magnetometer (1/s).
    pub heading_kp: f64,
    /// Integral gain of the heading correction: yaw gyro bias (1/s^2).
    pub heading_ki: f64,
    /// The accelerometer corrects tilt only while `| |f - w x v| - g |` is below this
    /// (m/s^2).
    pub accel_tolerance: f64,
    /// Gyro white-noise density (rad/s/sqrt(Hz)).
    pub gyro_noise: f64,
    /// Gyro bias random walk (rad/s/sqrt(s)).
    pub gyro_bias_walk: f64,
    /// Initial yaw gyro bias uncertainty, 1 sigma (rad/s).
    pub gyro_bias_sigma: f64,
    /// Magnetometer noise per axis and sample, 1 sigma (gauss).
    pub mag_noise: f64,
    /// The tilt is corrected from the DVL's velocity change (the mean earth-frame
    /// specific force between two DVL velocities against their difference, as
    /// ArduPilot's DCM does with GPS velocity), so that no acceleration is taken for a
    /// tilt; from each accelerometer sample alone while the DVL is silent. `false`:
    /// always from each sample (the ablation).
    pub velocity_aided: bool,
    /// Allowed range of the magnetic field norm (gauss).
    pub mag_norm: [f64; 2],
    /// Heading gate (sigmas of the innovation).
    pub mag_gate_sigmas: f64,
    /// Consecutive consistent refusals before the heading re-acquires the magnetometer.
    pub mag_reacquire: u32,
}

/// The depth filter: [z, w, vertical accelerometer bias].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthConfig {
    /// Depth noise of one pressure sample, 1 sigma (m).
    pub depth_noise: f64,
    /// Vertical accelerometer white-noise density (m/s^2/sqrt(Hz)).
    pub accel_noise: f64,
    /// Vertical accelerometer bias random walk (m/s^2/sqrt(s)).
    pub accel_bias_walk: f64,
    /// Allowed pressure range (Pa).
    pub pressure_range: [f64; 2],
    /// Gate (sigmas of the innovation).
    pub gate_sigmas: f64,
    /// Consecutive consistent refusals before re-acquiring the pressure depth.
    pub reacquire: u32,
    /// The very same pressure value for this long means stuck (s); 0 disables.
    pub stuck_time: f64,
    /// Largest age `now - t` of a pressure sample (s).
    pub max_age: f64,
}

/// The horizontal filter: [north, east, u_h, v_h], DVL and fixes.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HorizontalConfig {
    /// Length of one filter step (s): IMU samples are accumulated into steps this long.
    pub period: f64,
    /// Oldest fix latency `now - t_valid` accepted (s); sizes the history.
    pub max_latency: f64,
    /// Position random walk (m^2/s): lever arm, heading error, unmodelled motion.
    pub position_noise: f64,
    /// Velocity random walk (m^2/s^3): the accelerometer's error when
    /// `accel_aided`, else the vehicle's accelerations.
    pub velocity_noise: f64,
    /// The accelerometer's horizontal bias left uncompensated, 1 sigma (m/s^2). Once
    /// the DVL is silent for `health.dvl_timeout` the velocity is the accelerometer's
    /// alone and this bias integrates: the velocity's variance then grows at
    /// `2 b^2 (t - t_dvl)` on top of `velocity_noise` (docs/navigation.md). 0: off.
    pub accel_bias: f64,
    /// Propagate the velocity with the levelled accelerometer (the default); false:
    /// the constant-velocity model, kept for comparison.
    pub accel_aided: bool,
    /// Initial position 1 sigma (m), before the first fix.
    pub initial_position_sigma: f64,
    /// Initial velocity 1 sigma (m/s), before the first DVL sample.
    pub initial_velocity_sigma: f64,
    /// DVL noise per axis, 1 sigma (m/s).
    pub dvl_sigma: f64,
    /// DVL gate: chi-square, 2 degrees of freedom.
    pub dvl_gate_chi2: f64,
    /// Consecutive consistent DVL refusals before re-acquiring the velocity.
    pub dvl_reacquire: u32,
    /// Largest age `now - t` of a DVL sample (s).
    pub dvl_max_age: f64,
    /// Fix gate: chi-square, 2 degrees of freedom (13.8 = 99.9 %).
    pub fix_gate_chi2: f64,
    /// Consecutive consistent fix refusals before re-acquiring the position.
    pub fix_reacquire: u32,
    /// How fixes are fused.
    pub fix_timing: FixTiming,
}

/// Bounds on the inputs; anything beyond is refused as out of range.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Largest angular rate per axis (rad/s).
    pub max_rate: f64,
    /// Largest specific force per axis (m/s^2).
    pub max_accel: f64,
    /// A specific force component at or beyond this (m/s^2) is taken as clipped: the
    /// accelerometer's full-scale range less 1 % (default for 16 g, 156.9 m/s^2). A
    /// clipped sample still turns the attitude (the gyro), but neither corrects the
    /// tilt nor is trusted for the velocity: its noise is taken as
    /// [`crate::navigator::CLIPPED_ACCEL_NOISE`].
    pub accel_clip: f64,
    /// Largest DVL speed per axis (m/s).
    pub max_speed: f64,
    /// Largest fix coordinate (m).
    pub max_range: f64,
    /// Allowed fix sigma (m).
    pub fix_sigma: [f64; 2],
    /// Largest IMU gap integrated as such (s); a longer gap is integrated as this long.
    pub imu_max_gap: f64,
    /// Largest age `now - t` of an IMU sample (s).
    pub imu_max_age: f64,
    /// Tolerance on a sample later than `now` (s).
    pub future_tolerance: f64,
    /// Longest extrapolation of the estimate past its last input (s).
    pub max_extrapolation: f64,
}

/// Bounds behind the health flags.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HealthConfig {
    /// Position ok while its 1 sigma is under this (m).
    pub position_sigma: f64,
    /// Depth ok while its 1 sigma is under this (m).
    pub depth_sigma: f64,
    /// Attitude ok while the heading 1 sigma is under this (rad).
    pub heading_sigma: f64,
    /// Dead reckoning once no fix was accepted for this long (s).
    pub dead_reckoning_after: f64,
    /// IMU silent for this long: attitude not ok (s).
    pub imu_timeout: f64,
    /// Pressure silent for this long: depth not ok (s).
    pub pressure_timeout: f64,
    /// DVL silent (or lost) for this long: velocity not ok (s).
    pub dvl_timeout: f64,
}

/// The whole configuration (a `[navigation]`-style table).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct NavConfig {
    /// Site constants.
    pub environment: Environment,
    /// Attitude filter.
    pub ahrs: AhrsConfig,
    /// Depth filter.
    pub depth: DepthConfig,
    /// Horizontal filter.
    pub horizontal: HorizontalConfig,
    /// Input bounds.
    pub limits: Limits,
    /// Health bounds.
    pub health: HealthConfig,
}

impl Default for Environment {
    fn default() -> Self {
        Environment {
            water_density: 1025.0,
            atmospheric_pressure: 101_325.0,
            gravity: 9.80665,
            magnetic_declination: 0.0,
        }
    }
}

impl Default for AhrsConfig {
    fn default() -> Self {
        AhrsConfig {
            tilt_kp: 1.0,
            tilt_ki: 0.05,
            heading_kp: 0.3,
            heading_ki: 0.0225,
            accel_tolerance: 0.5,
            gyro_noise: 3e-4,
            gyro_bias_walk: 1e-5,
            gyro_bias_sigma: 0.01,
            mag_noise: 0.003,
            velocity_aided: true,
            mag_norm: [0.1, 2.0],
            mag_gate_sigmas: 5.0,
            mag_reacquire: 100,
        }
    }
}

impl Default for DepthConfig {
    fn default() -> Self {
        DepthConfig {
            depth_noise: 0.01,
            accel_noise: 0.02,
            accel_bias_walk: 1e-3,
            pressure_range: [50_000.0, 12_000_000.0],
            gate_sigmas: 5.0,
            reacquire: 10,
            stuck_time: 1.0,
            max_age: 0.5,
        }
    }
}

impl Default for HorizontalConfig {
    fn default() -> Self {
        HorizontalConfig {
            period: 0.02,
            max_latency: 1.5,
            position_noise: 1e-4,
            velocity_noise: 5e-4,
            accel_bias: 0.05,
            accel_aided: true,
            initial_position_sigma: 100.0,
            initial_velocity_sigma: 1.0,
            dvl_sigma: 0.01,
            dvl_gate_chi2: 25.0,
            dvl_reacquire: 10,
            dvl_max_age: 0.5,
            fix_gate_chi2: 13.8,
            fix_reacquire: 5,
            fix_timing: FixTiming::AtValidity,
        }
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_rate: 35.0,
            max_accel: 160.0,
            accel_clip: 155.3,
            max_speed: 10.0,
            max_range: 1e6,
            fix_sigma: [1e-3, 100.0],
            imu_max_gap: 0.1,
            imu_max_age: 0.5,
            future_tolerance: 0.05,
            max_extrapolation: 2.0,
        }
    }
}

impl Default for HealthConfig {
    fn default() -> Self {
        HealthConfig {
            position_sigma: 1.0,
            depth_sigma: 0.2,
            heading_sigma: 5f64.to_radians(),
            dead_reckoning_after: 3.0,
            imu_timeout: 0.1,
            pressure_timeout: 1.0,
            dvl_timeout: 1.0,
        }
    }
}

impl NavConfig {
    /// Every problem of the configuration, or `Ok`.
    pub fn validate(&self) -> Result<(), Error> {
        let mut p = Problems::new();
        let e = &self.environment;
        p.range("environment.water_density", e.water_density, 900.0, 1100.0);
        p.range(
            "environment.atmospheric_pressure",
            e.atmospheric_pressure,
            50_000.0,
            120_000.0,
        );
        p.range("environment.gravity", e.gravity, 9.7, 9.9);
        p.range(
            "environment.magnetic_declination",
            e.magnetic_declination,
            -std::f64::consts::PI,
            std::f64::consts::PI,
        );
        let a = &self.ahrs;
        p.range("ahrs.tilt_kp", a.tilt_kp, 0.0, 20.0);
        p.range("ahrs.tilt_ki", a.tilt_ki, 0.0, 5.0);
        p.range("ahrs.heading_kp", a.heading_kp, 0.0, 20.0);
        p.range("ahrs.heading_ki", a.heading_ki, 0.0, 5.0);
        p.positive("ahrs.accel_tolerance", a.accel_tolerance);
        p.positive("ahrs.gyro_noise", a.gyro_noise);
        p.positive("ahrs.gyro_bias_walk", a.gyro_bias_walk);
        p.positive("ahrs.gyro_bias_sigma", a.gyro_bias_sigma);
        p.positive("ahrs.mag_noise", a.mag_noise);
        interval(&mut p, "ahrs.mag_norm", a.mag_norm, 1e-3, 100.0);
        p.range("ahrs.mag_gate_sigmas", a.mag_gate_sigmas, 1.0, 100.0);
        p.check(a.mag_reacquire >= 1, "ahrs.mag_reacquire", "must be >= 1");
        let d = &self.depth;
        p.positive("depth.depth_noise", d.depth_noise);
        p.positive("depth.accel_noise", d.accel_noise);
        p.positive("depth.accel_bias_walk", d.accel_bias_walk);
        interval(&mut p, "depth.pressure_range", d.pressure_range, 0.0, 1e9);
        p.range("depth.gate_sigmas", d.gate_sigmas, 1.0, 100.0);
        p.check(d.reacquire >= 1, "depth.reacquire", "must be >= 1");
        p.range("depth.stuck_time", d.stuck_time, 0.0, 3600.0);
        p.positive("depth.max_age", d.max_age);
        let h = &self.horizontal;
        p.range("horizontal.period", h.period, 1e-3, 1.0);
        p.range("horizontal.max_latency", h.max_latency, 0.0, 10.0);
        p.positive("horizontal.position_noise", h.position_noise);
        p.positive("horizontal.velocity_noise", h.velocity_noise);
        p.range("horizontal.accel_bias", h.accel_bias, 0.0, 10.0);
        p.range(
            "horizontal.initial_position_sigma",
            h.initial_position_sigma,
            1e-3,
            1e5,
        );
        p.range(
            "horizontal.initial_velocity_sigma",
            h.initial_velocity_sigma,
            1e-3,
            100.0,
        );
        p.positive("horizontal.dvl_sigma", h.dvl_sigma);
        p.range("horizontal.dvl_gate_chi2", h.dvl_gate_chi2, 1.0, 1e4);
        p.check(
            h.dvl_reacquire >= 1,
            "horizontal.dvl_reacquire",
            "must be >= 1",
        );
        p.positive("horizontal.dvl_max_age", h.dvl_max_age);
        p.range("horizontal.fix_gate_chi2", h.fix_gate_chi2, 1.0, 1e4);
        p.check(
            h.fix_reacquire >= 1,
            "horizontal.fix_reacquire",
            "must be >= 1",
        );
        let l = &self.limits;
        p.positive("limits.max_rate", l.max_rate);
        p.positive("limits.max_accel", l.max_accel);
        p.positive("limits.accel_clip", l.accel_clip);
        p.positive("limits.max_speed", l.max_speed);
        p.range("limits.max_range", l.max_range, 1.0, 1e8);
        interval(&mut p, "limits.fix_sigma", l.fix_sigma, 1e-6, 1e4);
        p.range("limits.imu_max_gap", l.imu_max_gap, 1e-3, 10.0);
        p.positive("limits.imu_max_age", l.imu_max_age);
        p.range("limits.future_tolerance", l.future_tolerance, 0.0, 10.0);
        p.range("limits.max_extrapolation", l.max_extrapolation, 0.0, 60.0);
        let hc = &self.health;
        p.positive("health.position_sigma", hc.position_sigma);
        p.positive("health.depth_sigma", hc.depth_sigma);
        p.positive("health.heading_sigma", hc.heading_sigma);
        p.positive("health.dead_reckoning_after", hc.dead_reckoning_after);
        p.positive("health.imu_timeout", hc.imu_timeout);
        p.positive("health.pressure_timeout", hc.pressure_timeout);
        p.positive("health.dvl_timeout", hc.dvl_timeout);
        if p.is_empty() {
            Ok(())
        } else {
            Err(Error::Invalid(p))
        }
    }

    /// Pressure (Pa) to depth (m): `(p - p_atm) / (rho g)`.
    pub fn depth_of(&self, pascal: f64) -> f64 {
        let e = &self.environment;
        (pascal - e.atmospheric_pressure) / (e.water_density * e.gravity)
    }
}

/// `[lo, hi]` with `min <= lo < hi <= max`.
fn interval(p: &mut Problems, field: &str, v: [f64; 2], min: f64, max: f64) {
    p.range(format!("{field}[0]"), v[0], min, max);
    p.range(format!("{field}[1]"), v[1], min, max);
    p.check(
        v[0] < v[1],
        field,
        "the first bound must be below the second",
    );
}
