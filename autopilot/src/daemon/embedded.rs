//! The default configuration, embedded at build time: a copy of the files of `config/`
//! that the daemon and `autopilot sim` read, so that both run from any directory.
//! `--config FILE` (and `autopilot sim --scenario FILE`) read files instead.

use std::path::Path;

use model::embedded::{Embedded, ROOT};

use plant_sim::Scenario;

use super::config::{AutopilotConfig, DaemonConfig};

/// Every embedded file, relative to `config/`.
const FILES: Embedded = model::embed_config!(
    "autopilot.toml",
    "vehicle.toml",
    "frames/vectored6.toml",
    "controllers.toml",
    "fdi.toml",
    "scenarios/dive.toml",
);

/// An embedded file by its path under `config/` (loaders resolve `..` first).
pub fn read(path: &Path) -> std::io::Result<String> {
    FILES.read(path)
}

/// The embedded `autopilot.toml` and the files it names, checked.
pub fn config() -> Result<DaemonConfig, model::Error> {
    let path = Path::new(ROOT).join("autopilot.toml");
    let text = read(&path).map_err(|error| model::Error::Io {
        path: path.clone(),
        error,
    })?;
    let cfg: AutopilotConfig = model::config::parse_toml(&text, &path)?;
    cfg.validate_with(Path::new(ROOT), &read)
        .map_err(|e| e.in_file(&path))
}

/// The embedded calm-dive scenario of `autopilot sim`.
pub fn scenario() -> Result<Scenario, plant_sim::Error> {
    Scenario::load_with(&Path::new(ROOT).join("scenarios/dive.toml"), &read)
}

#[cfg(test)]
mod tests {
    /// The embedded configuration is the shipped one, and it is valid.
    #[test]
    fn the_embedded_configuration_loads() {
        let embedded = super::config().unwrap();
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config");
        let files =
            super::super::config::AutopilotConfig::load(&dir.join("autopilot.toml")).unwrap();
        assert_eq!(embedded.vehicle, files.vehicle);
        assert_eq!(embedded.frame, files.frame);
        assert_eq!(embedded.controllers, files.controllers);
        let s = super::scenario().unwrap();
        assert_eq!(s.frame, embedded.frame);
    }
}
