//! Scenario files `config/scenarios/*.toml`: vehicle, frame, duration, initial state,
//! disturbance, parameter uncertainty, noise, faults, sensor rate, battery, and the
//! realistic sensor suite (`[sensors]`, [`crate::sensors`]).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use model::{Frame, FrameConfig, Problems, State, Vector4, Vehicle, VehicleConfig};

use crate::battery::BatteryConfig;
use crate::sensors::SensorsConfig;
use crate::{Disturbance, DisturbanceConfig, Error, Fault, FaultConfig, NoiseConfig};

/// The initial state table.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct InitialConfig {
    /// `[x, y, z, psi]` (m, rad).
    #[serde(default)]
    pub eta: [f64; 4],
    /// `[u, v, w, r]` (m/s, rad/s).
    #[serde(default)]
    pub nu: [f64; 4],
}

/// A scenario file as written.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScenarioConfig {
    /// Scenario name.
    pub name: String,
    /// What it reproduces.
    #[serde(default)]
    pub description: Option<String>,
    /// Vehicle file, relative to this file.
    pub vehicle: PathBuf,
    /// Frame file, relative to this file.
    pub frame: PathBuf,
    /// Duration (s); absent = endless.
    #[serde(default)]
    pub duration: Option<f64>,
    /// RK4 integration step (s).
    #[serde(default = "default_step")]
    pub step: f64,
    /// Sensor (measurement) rate (Hz).
    #[serde(default = "default_rate")]
    pub sensor_rate_hz: f64,
    /// Initial state.
    #[serde(default)]
    pub initial: InitialConfig,
    /// External disturbance.
    #[serde(default)]
    pub disturbance: DisturbanceConfig,
    /// Parameter uncertainty delta: the true M, C, D, g are `(1 + delta)` times the
    /// nominal ones (Scenario 2: -0.3).
    #[serde(default)]
    pub parameter_uncertainty: f64,
    /// Sensor noise.
    #[serde(default)]
    pub noise: NoiseConfig,
    /// Thruster faults.
    #[serde(default)]
    pub faults: Vec<FaultConfig>,
    /// The battery (absent: the defaults of [`BatteryConfig`]).
    #[serde(default)]
    pub battery: BatteryConfig,
    /// The realistic sensor suite (absent: the ideal pose only, as always).
    #[serde(default)]
    pub sensors: Option<SensorsConfig>,
}

fn default_step() -> f64 {
    1e-3
}
fn default_rate() -> f64 {
    1000.0
}

/// A validated scenario with its vehicle and frame loaded.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Nominal vehicle parameters (what a controller is told).
    pub vehicle_nominal: Vehicle,
    /// True parameters (what the plant integrates).
    pub vehicle_true: Vehicle,
    /// Parameter uncertainty delta.
    pub parameter_uncertainty: f64,
    /// Thruster frame.
    pub frame: Frame,
    /// Duration (s), `None` = endless.
    pub duration: Option<f64>,
    /// Integration step (s).
    pub step: f64,
    /// Sensor period (s).
    pub sensor_period: f64,
    /// Initial state.
    pub initial: State,
    /// Disturbance.
    pub disturbance: Disturbance,
    /// Noise settings.
    pub noise: NoiseConfig,
    /// Faults.
    pub faults: Vec<Fault>,
    /// The battery.
    pub battery: BatteryConfig,
    /// The realistic sensor suite, checked (None: the ideal pose only).
    pub sensors: Option<SensorsConfig>,
}

impl Scenario {
    /// Loads a scenario file and the vehicle and frame files it names.
    pub fn load(path: &Path) -> Result<Scenario, Error> {
        Self::load_with(path, &|p: &Path| std::fs::read_to_string(p))
    }

    /// Like [`Scenario::load`] with a custom reader (used to load embedded copies).
    pub fn load_with(
        path: &Path,
        read: &dyn Fn(&Path) -> std::io::Result<String>,
    ) -> Result<Scenario, Error> {
        let text = |p: &Path| {
            read(p).map_err(|error| model::Error::Io {
                path: p.to_path_buf(),
                error,
            })
        };
        let cfg: ScenarioConfig = model::config::parse_toml(&text(path)?, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let vpath = normalize(&dir.join(&cfg.vehicle));
        let fpath = normalize(&dir.join(&cfg.frame));
        let vehicle = model::config::parse_toml::<VehicleConfig>(&text(&vpath)?, &vpath)?
            .validate()
            .map_err(|e| e.in_file(&vpath))?;
        let frame = model::config::parse_toml::<FrameConfig>(&text(&fpath)?, &fpath)?
            .validate()
            .map_err(|e| e.in_file(&fpath))?;
        Ok(cfg.validate(vehicle, frame).map_err(|e| e.in_file(path))?)
    }
}

/// Removes `dir/../` pairs so that error messages show readable paths.
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir if out.file_name().is_some() => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

impl ScenarioConfig {
    /// Checks every field against the loaded vehicle and frame.
    pub fn validate(&self, vehicle: Vehicle, frame: Frame) -> Result<Scenario, model::Error> {
        let mut p = Problems::new();
        if let Some(d) = self.duration {
            p.range("duration", d, 1e-3, 1e7);
        }
        p.range("step", self.step, 1e-5, 0.1);
        p.range("sensor_rate_hz", self.sensor_rate_hz, 1.0, 10_000.0);
        let sensor_period = 1.0 / self.sensor_rate_hz;
        if self.step.is_finite() && self.sensor_rate_hz.is_finite() && self.sensor_rate_hz > 0.0 {
            let ratio = sensor_period / self.step;
            p.check(
                ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-6,
                "sensor_rate_hz",
                format!(
                    "the sensor period {sensor_period} s must be a whole multiple of the \
                     integration step {} s",
                    self.step
                ),
            );
        }
        for (i, v) in self.initial.eta.iter().chain(&self.initial.nu).enumerate() {
            p.range(format!("initial[{i}]"), *v, -1e6, 1e6);
        }
        p.range(
            "parameter_uncertainty",
            self.parameter_uncertainty,
            -0.9,
            2.0,
        );
        self.noise.check(&mut p);
        self.battery.check(&mut p);
        if let Some(s) = &self.sensors {
            s.check(sensor_period, &mut p);
        }
        let disturbance = self.disturbance.validate(&mut p);
        let faults = self
            .faults
            .iter()
            .enumerate()
            .map(|(i, f)| f.validate(&format!("faults[{i}]"), &mut p))
            .collect();
        p.finish(Scenario {
            name: self.name.clone(),
            vehicle_nominal: vehicle,
            vehicle_true: vehicle.with_uncertainty(self.parameter_uncertainty),
            parameter_uncertainty: self.parameter_uncertainty,
            frame,
            duration: self.duration,
            step: self.step,
            sensor_period,
            initial: State {
                eta: Vector4::from(self.initial.eta),
                nu: Vector4::from(self.initial.nu),
            },
            disturbance,
            noise: self.noise,
            faults,
            battery: self.battery,
            sensors: self.sensors.clone(),
        })
    }
}
