//! The check of the daemon's configuration: every field of `autopilot.toml` against
//! its declared range (`params::table`), the links, the telemetry rates, the speeds
//! the frame can reach, and the files it names (vehicle, frame, controllers, fault
//! detector), with every problem reported at once.
//!
//! Kept apart from [`super::config`], the file's format, which the parts it checks
//! against (`params`, `limits`, `telemetry`) import.

use std::path::{Path, PathBuf};

use control::ControllersFile;
use control::fdi::FdiConfig;
use model::{Error, FrameConfig, Problems, VehicleConfig};

use super::config::{AutopilotConfig, DaemonConfig};
use super::params::table::{MIN_DEPTH, ORIGIN, SENSING};

/// Checks that `s` is a link address the daemon opens (rust-mavlink notation).
pub fn check_address(p: &mut Problems, field: &str, s: &str) {
    if let Err(e) = s.parse::<link::Address>() {
        p.push(field, e);
    }
}

impl AutopilotConfig {
    /// Loads the file and everything it names, checks every field, and returns all
    /// problems at once.
    pub fn load(path: &Path) -> Result<DaemonConfig, Error> {
        let cfg: AutopilotConfig = model::load_toml(path)?;
        cfg.validate(path.parent().unwrap_or(Path::new(".")))
            .map_err(|e| e.in_file(path))
    }

    /// Validates against files resolved relative to `dir`.
    pub fn validate(self, dir: &Path) -> Result<DaemonConfig, Error> {
        self.validate_with(dir, &|p| std::fs::read_to_string(p))
    }

    /// Validates against files resolved relative to `dir` and read by `read` (the file
    /// system, or the configuration embedded in the binary).
    pub fn validate_with(
        self,
        dir: &Path,
        read: &dyn Fn(&Path) -> std::io::Result<String>,
    ) -> Result<DaemonConfig, Error> {
        let mut p = Problems::new();
        p.check(
            self.mavlink.system_id > 0,
            "mavlink.system_id",
            "0 is broadcast: use 1..=255",
        );
        check_address(&mut p, "links.plant", &self.links.plant);
        p.check(
            matches!(
                self.links.plant.split_once(':'),
                Some(("tcpout" | "tcpin", _))
            ),
            "links.plant",
            format!(
                "{:?}: the plant link is TCP (tcpout: or tcpin:)",
                self.links.plant
            ),
        );
        for (i, g) in self.links.gcs.iter().enumerate() {
            if let Err(e) = g.parse::<super::link_spec::GcsLink>() {
                p.push(format!("links.gcs[{i}]"), e);
            }
        }
        for e in super::params::table::entries() {
            if let Some(value) = e.file {
                e.tunable.check(&mut p, e.tunable.field, value(&self));
            }
        }
        if let Some(origin) = self.mission.origin {
            for (t, v) in ORIGIN.iter().zip(origin) {
                t.check(&mut p, t.field, v);
            }
        }
        MIN_DEPTH.check(&mut p, MIN_DEPTH.field, self.limits.min_depth);
        let sensing = &self.sensing;
        let mut q = Problems::new();
        for (t, v) in SENSING[1..].iter().zip([
            sensing.water_density,
            sensing.atmospheric_pressure,
            sensing.velocity_noise,
        ]) {
            t.check(&mut q, t.field, v);
        }
        // The navigator's own check of its configuration (which the ranges above are
        // its ranges of), so that `Sensing::new` cannot fail.
        if let (true, Err(navigation::Error::Invalid(nav))) =
            (q.is_empty(), sensing.nav_config().validate())
        {
            q.absorb("sensing", nav);
        }
        p.list.extend(q.list);
        p.check(
            self.realtime.priority <= 99,
            "realtime.priority",
            "SCHED_FIFO priorities are 1..=99 (0: SCHED_OTHER)",
        );
        if let Err(e) = self.battery.check() {
            p.push("battery", e);
        }
        for (field, message) in self.navigation.gate().check() {
            p.push(format!("navigation.{field}"), message);
        }
        super::telemetry::check_rates(&mut p, &self.telemetry);

        let load = |p: &mut Problems, field: &str, rel: &Path| -> Option<(PathBuf, String)> {
            let path = dir.join(rel);
            match read(&path) {
                Ok(text) => Some((path, text)),
                Err(e) => {
                    p.push(field, format!("{}: {e}", path.display()));
                    None
                }
            }
        };
        let nested = |p: &mut Problems, e: Error| match e {
            Error::Invalid(inner) => {
                let file = inner.file.clone();
                for q in inner.list {
                    let prefix = file
                        .as_ref()
                        .map_or(String::new(), |f| format!("{}: ", f.display()));
                    p.push(format!("{prefix}{}", q.field), q.message);
                }
            }
            other => p.push("vehicle", other.to_string()),
        };
        let vehicle =
            load(&mut p, "vehicle.model", &self.vehicle.model).and_then(|(path, text)| {
                model::config::parse_toml::<VehicleConfig>(&text, &path)
                    .and_then(|c| c.validate().map_err(|e| e.in_file(&path)))
                    .map_err(|e| nested(&mut p, e))
                    .ok()
            });
        let frame = load(&mut p, "vehicle.frame", &self.vehicle.frame).and_then(|(path, text)| {
            model::config::parse_toml::<FrameConfig>(&text, &path)
                .and_then(|c| c.validate().map_err(|e| e.in_file(&path)))
                .map_err(|e| nested(&mut p, e))
                .ok()
        });
        let controllers = load(&mut p, "vehicle.controllers", &self.vehicle.controllers).and_then(
            |(path, text)| {
                model::config::parse_toml::<ControllersFile>(&text, &path)
                    .and_then(|c| c.validate().map(|_| c).map_err(|e| e.in_file(&path)))
                    .map_err(|e| nested(&mut p, e))
                    .ok()
            },
        );
        let active = controllers.as_ref().and_then(|c| {
            let i = c
                .controller
                .iter()
                .position(|x| x.name == self.vehicle.controller);
            if i.is_none() {
                let names: Vec<&str> = c.controller.iter().map(|x| x.name.as_str()).collect();
                p.push(
                    "vehicle.controller",
                    format!(
                        "{:?} is not in the controllers file: one of {names:?}",
                        self.vehicle.controller
                    ),
                );
            }
            i
        });
        let fdi = load(&mut p, "fdi.settings", &self.fdi.settings).and_then(|(path, text)| {
            model::config::parse_toml::<FdiConfig>(&text, &path)
                .and_then(|c| c.check().map(|()| c).map_err(|e| e.in_file(&path)))
                .map_err(|e| nested(&mut p, e))
                .ok()
        });
        if let (Some(vehicle), Some(frame)) = (&vehicle, &frame) {
            super::limits::check_speeds(
                &mut p,
                vehicle,
                frame,
                &self.reference,
                &self.mission,
                &self.pilot,
            );
        }
        match (vehicle, frame, controllers, active, fdi) {
            (Some(vehicle), Some(frame), Some(c), Some(active), Some(fdi)) if p.is_empty() => {
                Ok(DaemonConfig {
                    file: self,
                    vehicle,
                    frame,
                    controllers: c.controller,
                    active,
                    fdi,
                })
            }
            _ => Err(Error::Invalid(p)),
        }
    }
}
