//! The configurations a campaign flies: the daemon's base configuration (the one
//! embedded in the binary, or a file) and named variants, each a TOML table of
//! overrides merged over the base file (tables merged key by key, any other value
//! replaced), then checked as the daemon checks its file. `baseline` is the base
//! configuration unchanged: today's behaviour.
//!
//! A variant that names a setting this build does not know is refused with the
//! daemon's own message (every section denies unknown fields), not flown as the
//! baseline.

use std::path::{Path, PathBuf};

use autopilot::daemon::embedded;
use autopilot::daemon::{AutopilotConfig, DaemonConfig};
use model::embedded::ROOT;

use crate::Error;

/// The name of the base configuration, flown first.
pub const BASELINE: &str = "baseline";

/// The daemon's configuration file and where the files it names are read.
#[derive(Debug, Clone)]
pub struct Base {
    /// The file's text.
    text: String,
    /// The file's path (embedded: `config/autopilot.toml`).
    path: PathBuf,
    /// Read from the binary's embedded copy of `config/`.
    embedded: bool,
}

/// A named set of overrides.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Its name in the reports.
    pub name: String,
    /// The overrides (empty for the baseline).
    pub overrides: toml::Table,
    /// The file they came from.
    pub file: Option<PathBuf>,
}

impl Variant {
    /// The base configuration unchanged.
    pub fn baseline() -> Variant {
        Variant {
            name: BASELINE.into(),
            overrides: toml::Table::new(),
            file: None,
        }
    }

    /// `NAME=FILE.toml`: the overrides of FILE under NAME.
    pub fn parse(arg: &str) -> Result<Variant, Error> {
        let bad = |message: String| Error::Variant {
            name: arg.into(),
            message,
        };
        let (name, file) = arg
            .split_once('=')
            .filter(|(n, f)| !n.is_empty() && !f.is_empty())
            .ok_or_else(|| bad("expected NAME=FILE.toml".into()))?;
        let text = std::fs::read_to_string(file).map_err(|e| bad(format!("{file}: {e}")))?;
        let overrides: toml::Table = text.parse().map_err(|e| bad(format!("{file}: {e}")))?;
        Ok(Variant {
            name: name.into(),
            overrides,
            file: Some(file.into()),
        })
    }
}

/// Merges `over` into `base`: tables key by key, every other value replaced.
pub fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

impl Base {
    /// The configuration embedded in the autopilot (a copy of `config/`).
    pub fn embedded() -> Result<Base, Error> {
        let path = Path::new(ROOT).join("autopilot.toml");
        let text = embedded::read(&path).map_err(|error| model::Error::Io {
            path: path.clone(),
            error,
        })?;
        Ok(Base {
            text,
            path,
            embedded: true,
        })
    }

    /// A configuration file (the files it names relative to it).
    pub fn file(path: &Path) -> Result<Base, Error> {
        let text = std::fs::read_to_string(path).map_err(|error| model::Error::Io {
            path: path.into(),
            error,
        })?;
        Ok(Base {
            text,
            path: path.into(),
            embedded: false,
        })
    }

    /// Where the configuration comes from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The configuration of `variant`: its overrides merged over the file, checked.
    pub fn config(&self, variant: &Variant) -> Result<DaemonConfig, Error> {
        let wrap = |e: model::Error| Error::Variant {
            name: variant.name.clone(),
            message: e.to_string(),
        };
        let mut table: toml::Table = model::config::parse_toml(&self.text, &self.path)?;
        merge(&mut table, &variant.overrides);
        let text = toml::to_string(&table).map_err(|e| Error::Variant {
            name: variant.name.clone(),
            message: e.to_string(),
        })?;
        // Errors name the merged text (its line numbers are not the files').
        let merged = match &variant.file {
            Some(f) => PathBuf::from(format!(
                "{} merged with {}",
                self.path.display(),
                f.display()
            )),
            None => self.path.clone(),
        };
        let cfg: AutopilotConfig = model::config::parse_toml(&text, &merged).map_err(wrap)?;
        let dir = self.path.parent().unwrap_or(Path::new("."));
        let checked = if self.embedded {
            cfg.validate_with(dir, &embedded::read)
        } else {
            cfg.validate(dir)
        };
        checked.map_err(|e| wrap(e.in_file(&self.path)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> toml::Table {
        s.parse().unwrap()
    }

    #[test]
    fn overrides_merge_table_by_table() {
        let mut base = table("[a]\nx = 1\ny = [1, 2]\n[b]\nz = \"k\"\n");
        merge(&mut base, &table("[a]\ny = [3]\nw = 2.5\n[c]\nv = true\n"));
        assert_eq!(
            base,
            table("[a]\nx = 1\ny = [3]\nw = 2.5\n[b]\nz = \"k\"\n[c]\nv = true\n")
        );
    }

    #[test]
    fn the_baseline_is_the_embedded_configuration() {
        let base = Base::embedded().unwrap();
        let cfg = base.config(&Variant::baseline()).unwrap();
        let plain = embedded::config().unwrap();
        assert_eq!(cfg.file, plain.file);
        assert_eq!(cfg.frame, plain.frame);
        let mut faster = Variant::baseline();
        faster.name = "faster".into();
        faster.overrides = table("[mission]\nspeed = 0.25\n");
        assert_eq!(base.config(&faster).unwrap().file.mission.speed, 0.25);
    }

    #[test]
    fn an_unknown_setting_is_refused_with_the_reason() {
        let base = Base::embedded().unwrap();
        let v = Variant {
            name: "unknown".into(),
            overrides: table("[control]\nno_such_setting = \"x\"\n"),
            file: None,
        };
        let e = base.config(&v).unwrap_err().to_string();
        assert!(
            e.contains("unknown") && e.contains("no_such_setting"),
            "{e}"
        );
        let out_of_range = Variant {
            overrides: table("[mission]\nspeed = -1.0\n"),
            ..v
        };
        assert!(base.config(&out_of_range).is_err());
        assert!(Variant::parse("no-file").is_err());
        assert!(Variant::parse("x=/nonexistent.toml").is_err());
    }
}
