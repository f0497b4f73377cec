//! The inertial and magnetic sensors of HIL_SENSOR: accelerometer, gyroscope,
//! magnetometer (and, through [`super::pressure`], the pressure sensor), on the
//! 4-DOF vehicle: roll and pitch are zero, the body frame is FRD turned by the yaw
//! `psi` about the NED vertical.
//!
//! * Accelerometer (m/s^2): the specific force in the body frame,
//!   `f_b = R_z(psi)^T (a_n - g_n)`, with `a_n` the kinematic acceleration of the
//!   vehicle in NED and `g_n = (0, 0, g)`: at rest `f_b = (0, 0, -g)`.
//! * Gyroscope (rad/s): the body rates `(p, q, r) = (0, 0, r)`.
//! * Magnetometer (gauss): the earth's field `m_n = B (cos I cos D, cos I sin D, sin I)`
//!   (intensity B, inclination I positive down, declination D positive east) in the
//!   body frame, `m_b = R_z(psi)^T m_n`; the heading is `atan2(-m_b.y, m_b.x) + D`.
//!
//! [`Hil`] samples each of the four at its own rate and assembles one [`HilSample`]
//! per lockstep tick, with the `fields_updated` of the sensors whose sample is
//! delivered at that tick (PX4's convention: a field whose bit is clear holds its last
//! value and is not to be read).

use model::Vector4;

use super::channel::{Channel, ChannelStats, Spec};
use super::config::{self, SensorsConfig};
use super::pressure::Pressure;

/// The specific force (m/s^2, body FRD) of kinematic acceleration `a_ned` (m/s^2,
/// NED) at yaw `psi` (rad), gravity `g` (m/s^2).
pub fn specific_force(psi: f64, a_ned: [f64; 3], g: f64) -> [f64; 3] {
    to_body(psi, [a_ned[0], a_ned[1], a_ned[2] - g])
}

/// The body rates (rad/s, body FRD) at yaw rate `r` (rad/s).
pub fn body_rates(r: f64) -> [f64; 3] {
    [0.0, 0.0, r]
}

/// The earth's field (gauss, NED) of intensity `b` (gauss), inclination and
/// declination (deg).
pub fn earth_field(b: f64, inclination_deg: f64, declination_deg: f64) -> [f64; 3] {
    let (si, ci) = inclination_deg.to_radians().sin_cos();
    let (sd, cd) = declination_deg.to_radians().sin_cos();
    [b * ci * cd, b * ci * sd, b * si]
}

/// A NED vector in the body frame at yaw `psi` (rad): `R_z(psi)^T v`.
pub fn to_body(psi: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = psi.sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]]
}

/// The heading (rad, from true north) a level compass reads from body field `m`
/// (gauss) with declination `declination_deg`.
pub fn heading(m: [f64; 3], declination_deg: f64) -> f64 {
    (-m[1]).atan2(m[0]) + declination_deg.to_radians()
}

/// What a HIL_SENSOR carries, SI units (the bridge converts the pressure to hPa).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HilSample {
    /// The lockstep tick (us of simulation time).
    pub time_usec: u64,
    /// Specific force (m/s^2, body FRD).
    pub accel: [f64; 3],
    /// Body rates (rad/s).
    pub gyro: [f64; 3],
    /// Magnetic field (gauss, body FRD).
    pub mag: [f64; 3],
    /// Absolute pressure (Pa).
    pub pressure_pa: f64,
    /// Depth from that pressure (m, positive down): HIL_SENSOR's pressure_alt is its
    /// negative.
    pub depth: f64,
    /// Temperature (deg C).
    pub temperature: f64,
    /// Fields with a new sample at this tick: accel, gyro, mag, pressure.
    pub updated: [bool; 4],
}

/// What the HIL_SENSOR sensors see of the plant at one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Pose `[x, y, z, psi]` (m, rad), NED.
    pub eta: Vector4,
    /// Body velocity `[u, v, w, r]` (m/s, rad/s).
    pub nu: Vector4,
    /// Earth-frame acceleration `[x, y, z, psi]` second derivatives (m/s^2, rad/s^2).
    pub accel: Vector4,
}

/// The accelerometer, gyroscope, magnetometer and pressure sensor.
#[derive(Debug, Clone)]
pub struct Hil {
    gravity: f64,
    field: [f64; 3],
    /// The accelerometer's full-scale range per axis (m/s^2).
    accel_range: f64,
    accel: Option<Channel<3>>,
    gyro: Option<Channel<3>>,
    mag: Option<Channel<3>>,
    pressure: Option<Pressure>,
    held: HilSample,
}

/// Statistics of the four sensors (None: not simulated).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct HilStats {
    /// Accelerometer.
    pub accel: Option<ChannelStats>,
    /// Gyroscope.
    pub gyro: Option<ChannelStats>,
    /// Magnetometer.
    pub mag: Option<ChannelStats>,
    /// Pressure sensor.
    pub pressure: Option<ChannelStats>,
}

impl Hil {
    /// The sensors of `cfg` (checked) on lockstep tick `tick_us`, noise seed `seed`;
    /// None when none of the four is configured.
    pub fn new(cfg: &SensorsConfig, tick_us: u64, seed: u64) -> Option<Hil> {
        let gravity = cfg.gravity.unwrap_or(config::STANDARD_GRAVITY);
        let chan = |c: config::Common, d: &config::Defaults, k| {
            Channel::new(Spec::resolve(&c, d, tick_us), seed, k)
        };
        let (b, i, d) = config::FIELD;
        let field = cfg.mag.as_ref().map_or(earth_field(b, i, d), |m| {
            earth_field(
                m.intensity.unwrap_or(b),
                m.inclination.unwrap_or(i),
                m.declination.unwrap_or(d),
            )
        });
        let hil = Hil {
            gravity,
            field,
            accel_range: cfg
                .accel
                .as_ref()
                .and_then(|a| a.range)
                .unwrap_or(config::ACCEL_RANGE),
            accel: cfg
                .accel
                .as_ref()
                .map(|a| chan(a.common(), &config::ACCEL, 0)),
            gyro: cfg
                .gyro
                .as_ref()
                .map(|g| chan(g.common(), &config::GYRO, 1)),
            mag: cfg.mag.as_ref().map(|m| chan(m.common(), &config::MAG, 2)),
            pressure: cfg
                .pressure
                .as_ref()
                .map(|p| Pressure::new(p, gravity, tick_us, seed, 3)),
            held: HilSample::default(),
        };
        (hil.accel.is_some() || hil.gyro.is_some() || hil.mag.is_some() || hil.pressure.is_some())
            .then_some(hil)
    }

    /// The HIL_SENSOR of the tick at `t_us`, the plant being in `truth`.
    pub fn tick(&mut self, t_us: u64, truth: &Truth) -> HilSample {
        let mut h = self.held;
        h.time_usec = t_us;
        h.updated = [false; 4];
        let psi = truth.eta[3];
        let (g, field) = (self.gravity, self.field);
        let a = [truth.accel[0], truth.accel[1], truth.accel[2]];
        let deliver = |c: &mut Option<Channel<3>>, x: &dyn Fn() -> [f64; 3]| {
            c.as_mut()
                .and_then(|c| c.tick(t_us, x))
                .filter(|s| !s.dropped)
        };
        if let Some(s) = deliver(&mut self.accel, &|| specific_force(psi, a, g)) {
            let r = self.accel_range;
            (h.accel, h.updated[0]) = (s.value.map(|v| v.clamp(-r, r)), true);
        }
        if let Some(s) = deliver(&mut self.gyro, &|| body_rates(truth.nu[3])) {
            (h.gyro, h.updated[1]) = (s.value, true);
        }
        if let Some(s) = deliver(&mut self.mag, &|| to_body(psi, field)) {
            (h.mag, h.updated[2]) = (s.value, true);
        }
        if let Some(r) = self
            .pressure
            .as_mut()
            .and_then(|p| p.tick(t_us, truth.eta[2]))
        {
            h.pressure_pa = r.pressure_pa;
            h.depth = r.depth;
            h.temperature = r.temperature;
            h.updated[3] = true;
        }
        self.held = h;
        h
    }

    /// Whether the accelerometer is simulated (it needs the plant's acceleration).
    pub fn needs_acceleration(&self) -> bool {
        self.accel.is_some()
    }

    /// What the sensors produced.
    pub fn stats(&self) -> HilStats {
        HilStats {
            accel: self.accel.as_ref().map(Channel::stats),
            gyro: self.gyro.as_ref().map(Channel::stats),
            mag: self.mag.as_ref().map(Channel::stats),
            pressure: self.pressure.as_ref().map(Pressure::stats),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn at_rest_the_accelerometer_reads_minus_g_on_z() {
        for psi in [0.0, 0.7, -2.0] {
            let f = specific_force(psi, [0.0; 3], 9.80665);
            assert!(f[0].abs() < 1e-15 && f[1].abs() < 1e-15 && f[2] == -9.80665);
        }
        // Accelerating north at 1 m/s^2 while heading east: the body feels it on -y
        // (to port), and sinking at 0.5 m/s^2 lightens z.
        let f = specific_force(PI / 2.0, [1.0, 0.0, 0.5], 9.8);
        assert!(f[0].abs() < 1e-12 && (f[1] + 1.0).abs() < 1e-12 && (f[2] + 9.3).abs() < 1e-12);
        assert_eq!(body_rates(0.25), [0.0, 0.0, 0.25]);
    }

    #[test]
    fn the_compass_heading_is_the_yaw() {
        let m = earth_field(0.5, 60.0, 0.0);
        assert!((m[0] - 0.25).abs() < 1e-12 && m[1].abs() < 1e-12);
        assert!((m[2] - 0.5 * 60f64.to_radians().sin()).abs() < 1e-12);
        for psi in [-3.0, -1.0, 0.0, 0.4, 2.5] {
            let b = to_body(psi, earth_field(0.5, 60.0, 10.0));
            let err = (heading(b, 10.0) - psi + PI).rem_euclid(2.0 * PI) - PI;
            assert!(err.abs() < 1e-12, "{psi}: {err}");
            assert!((b.iter().map(|x| x * x).sum::<f64>().sqrt() - 0.5).abs() < 1e-12);
        }
    }

    fn suite(text: &str) -> SensorsConfig {
        model::config::parse_toml(text, std::path::Path::new("test.toml")).unwrap()
    }

    #[test]
    fn each_sensor_at_its_rate_with_its_noise() {
        // 250 Hz tick; accel and gyro every tick, mag and pressure at 50 Hz; 100 s.
        let cfg = suite(
            "[accel]\nsigma = 0.02\nbias = [0.05, -0.03, 0.02]\n[gyro]\nsigma = 0.001\n\
             [mag]\nrate_hz = 50.0\nsigma = 0.002\n[pressure]\nrate_hz = 50.0\nsigma = 0.01\n",
        );
        let mut hil = Hil::new(&cfg, 4000, 9).unwrap();
        let truth = Truth {
            eta: Vector4::new(0.0, 0.0, 2.0, 1.0),
            nu: Vector4::new(0.0, 0.0, 0.0, 0.1),
            accel: Vector4::zeros(),
        };
        let (mut az, mut gz, mut heads, mut depths) = (vec![], vec![], vec![], vec![]);
        for k in 0..25_000u64 {
            let h = hil.tick(k * 4000, &truth);
            assert_eq!(h.time_usec, k * 4000);
            assert_eq!(h.updated, [true, true, k % 5 == 0, k % 5 == 0], "tick {k}");
            az.push(h.accel[2]);
            gz.push(h.gyro[2]);
            if h.updated[2] {
                heads.push(heading(h.mag, 0.0));
                depths.push(h.depth);
            }
        }
        let stats = |x: &[f64]| {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64;
            (m, v.sqrt())
        };
        let (m, sd) = stats(&az);
        println!("accel z: mean {m:.5} (-9.78665), sd {sd:.5} (0.02)");
        assert!((m + 9.80665 - 0.02).abs() < 1e-3 && (sd / 0.02 - 1.0).abs() < 0.02);
        let (m, sd) = stats(&gz);
        println!("gyro z: mean {m:.6} (0.1), sd {sd:.6} (0.001)");
        assert!((m - 0.1).abs() < 3e-5 && (sd / 0.001 - 1.0).abs() < 0.02);
        let (m, sd) = stats(&heads);
        println!(
            "mag heading: mean {m:.5} (1.0), sd {:.3} deg",
            sd.to_degrees()
        );
        // sigma / B_h = 0.002 / 0.25 rad = 0.46 deg per sample.
        assert!((m - 1.0).abs() < 1e-3 && (sd.to_degrees() - 0.458).abs() < 0.03);
        let (m, sd) = stats(&depths);
        println!("pressure depth: mean {m:.5} (2.0), sd {sd:.5} (0.01)");
        assert!((m - 2.0).abs() < 7e-4 && (sd / 0.01 - 1.0).abs() < 0.04);
        assert_eq!(hil.stats().mag.unwrap().samples, 5000);
    }

    #[test]
    fn dropped_fields_keep_their_bits_clear() {
        let cfg = suite("[gyro]\ndropouts = [[0.1, 0.2]]\n");
        let mut hil = Hil::new(&cfg, 4000, 1).unwrap();
        let truth = Truth {
            eta: Vector4::zeros(),
            nu: Vector4::new(0.0, 0.0, 0.0, 0.3),
            accel: Vector4::zeros(),
        };
        for k in 0..100u64 {
            let h = hil.tick(k * 4000, &truth);
            let lost = (100_000..200_000).contains(&(k * 4000));
            assert_eq!(h.updated, [false, !lost, false, false], "tick {k}");
            assert!((h.gyro[2] - 0.3).abs() < 0.01, "held during the dropout");
        }
        assert_eq!(hil.stats().gyro.unwrap().dropped, 25);
        assert!(Hil::new(&suite("[dvl]\n"), 4000, 1).is_none());
    }
}
