//! Loading and validating configuration files: one clear error per problem,
//! naming the file, the field and what is allowed; and [`Tunable`], the one
//! declaration of a setting's key, parameter and range that checks read.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

/// One problem found while validating a configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Dotted path of the offending field, e.g. `thrusters[2].max_forward`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

/// Collects every problem of a configuration so that all of them are reported at once.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Problems {
    /// The file the configuration came from, when known.
    pub file: Option<PathBuf>,
    /// The problems found, in field order.
    pub list: Vec<Problem>,
}

impl Problems {
    /// An empty collection.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records a problem with `field` unless `ok` holds.
    pub fn check(&mut self, ok: bool, field: impl Into<String>, message: impl Into<String>) {
        if !ok {
            self.push(field, message);
        }
    }

    /// Records a problem with `field`.
    pub fn push(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.list.push(Problem {
            field: field.into(),
            message: message.into(),
        });
    }

    /// Checks that `value` is finite and within `[lo, hi]`.
    pub fn range(&mut self, field: impl Into<String>, value: f64, lo: f64, hi: f64) {
        if !(value.is_finite() && value >= lo && value <= hi) {
            self.push(
                field,
                format!("{value} is out of range: allowed [{lo}, {hi}]"),
            );
        }
    }

    /// Checks that `value` is finite and strictly positive.
    pub fn positive(&mut self, field: impl Into<String>, value: f64) {
        if !(value.is_finite() && value > 0.0) {
            self.push(field, format!("{value} must be finite and > 0"));
        }
    }

    /// Moves the problems of `other` (a nested section) in, prefixing their fields.
    pub fn absorb(&mut self, prefix: &str, other: Problems) {
        for p in other.list {
            self.list.push(Problem {
                field: format!("{prefix}.{}", p.field),
                message: p.message,
            });
        }
    }

    /// True when no problem was recorded.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// `Ok(value)` when no problem was recorded, otherwise the problems as an error.
    pub fn finish<T>(self, value: T) -> Result<T, Error> {
        if self.list.is_empty() {
            Ok(value)
        } else {
            Err(Error::Invalid(self))
        }
    }

    /// Attaches the file name the configuration was read from.
    pub fn in_file(mut self, file: impl Into<PathBuf>) -> Self {
        self.file = Some(file.into());
        self
    }
}

impl fmt::Display for Problems {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.list.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            match &self.file {
                Some(file) => write!(f, "{}: {}: {}", file.display(), p.field, p.message)?,
                None => write!(f, "{}: {}", p.field, p.message)?,
            }
        }
        Ok(())
    }
}

/// Errors of the model crate: reading, parsing and validating configuration.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error (not a `source`: its text is already in the message).
        error: std::io::Error,
    },
    /// The file is not valid TOML or does not match the expected fields.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (line, column, field).
        message: String,
    },
    /// The file parsed but some values are not allowed.
    #[error("{0}")]
    Invalid(Problems),
}

impl Error {
    /// Attaches a file name to an `Invalid` error that has none yet.
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            Error::Invalid(p) if p.file.is_none() => Error::Invalid(p.in_file(path)),
            other => other,
        }
    }
}

/// Parses TOML text into `T`; `origin` names the source in errors.
pub fn parse_toml<T: DeserializeOwned>(text: &str, origin: &Path) -> Result<T, Error> {
    toml::from_str(text).map_err(|e| Error::Parse {
        path: origin.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// Reads and parses a TOML file into `T`.
pub fn load_toml<T: DeserializeOwned>(path: &Path) -> Result<T, Error> {
    let text = std::fs::read_to_string(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    parse_toml(&text, path)
}

/// What a [`Tunable`] holds. A parameter carries every kind as a number: a whole one
/// for all but [`Kind::Float`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Float,
    /// A whole number.
    Int,
    /// `false` (0) or `true` (1).
    Bool,
    /// One of these names (as written in the file), numbered from [`Tunable::min`].
    Enum(&'static [&'static str]),
}

/// Parameter id suffixes of the four channels x, y, z, psi.
pub const CHANNEL_SUFFIXES: [&str; 4] = ["X", "Y", "Z", "PSI"];

/// One tunable setting, declared once: its key in a configuration file, its parameter,
/// kind, range, unit and meaning. The file's check and the parameter protocol both
/// read the range from here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tunable {
    /// Key in the configuration file, dotted from what the declaring crate reads (the
    /// daemon: its file; the gate: `[navigation]`; a controller: its `[[controller]]`
    /// entry); an element of an array as `key[i]`. Empty: a parameter only.
    pub field: &'static str,
    /// Parameter id; for a controller's tunable, the id after the scheme's prefix
    /// (`K1` of `FADSC_K1_X`). Empty: no parameter.
    pub param: &'static str,
    /// What it holds.
    pub kind: Kind,
    /// One value per channel x, y, z, psi: a 4-array in the file (`key[0]`..`key[3]`),
    /// parameters `{param}_X` .. `{param}_PSI`.
    pub per_channel: bool,
    /// Smallest value allowed (in `unit`).
    pub min: f64,
    /// Largest value allowed (in `unit`).
    pub max: f64,
    /// SI unit of the value (empty: a number without unit).
    pub unit: &'static str,
    /// What it is, in one line.
    pub description: &'static str,
}

impl Tunable {
    /// A real number in `[min, max]`.
    pub const fn float(
        field: &'static str,
        param: &'static str,
        min: f64,
        max: f64,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        Tunable {
            field,
            param,
            kind: Kind::Float,
            per_channel: false,
            min,
            max,
            unit,
            description,
        }
    }

    /// A whole number in `[min, max]`.
    pub const fn int(
        field: &'static str,
        param: &'static str,
        min: f64,
        max: f64,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        Tunable {
            kind: Kind::Int,
            ..Self::float(field, param, min, max, unit, description)
        }
    }

    /// An on/off switch (0 or 1).
    pub const fn flag(field: &'static str, param: &'static str, description: &'static str) -> Self {
        Tunable {
            kind: Kind::Bool,
            ..Self::float(field, param, 0.0, 1.0, "", description)
        }
    }

    /// One of `names`, numbered from `first`.
    pub const fn choice(
        field: &'static str,
        param: &'static str,
        names: &'static [&'static str],
        first: f64,
        description: &'static str,
    ) -> Self {
        Tunable {
            kind: Kind::Enum(names),
            ..Self::float(
                field,
                param,
                first,
                first + names.len() as f64 - 1.0,
                "",
                description,
            )
        }
    }

    /// The same, one value per channel x, y, z, psi.
    pub const fn channels(self) -> Self {
        Tunable {
            per_channel: true,
            ..self
        }
    }

    /// Whether `value` is allowed: finite, in range, and whole unless a [`Kind::Float`].
    pub fn allows(&self, value: f64) -> bool {
        value.is_finite()
            && value >= self.min
            && value <= self.max
            && (self.kind == Kind::Float || value.fract() == 0.0)
    }

    /// What is wrong with `value`, unless it is allowed.
    pub fn refusal(&self, value: f64) -> Option<String> {
        if self.allows(value) {
            return None;
        }
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        let whole = if self.kind == Kind::Float {
            ""
        } else {
            ", a whole number"
        };
        Some(format!(
            "{value} is out of range: allowed [{}, {}]{unit}{whole}",
            self.min, self.max
        ))
    }

    /// Records a problem with `field` (one of [`Self::fields`]) unless `value` is
    /// allowed.
    pub fn check(&self, p: &mut Problems, field: impl Into<String>, value: f64) {
        if let Some(message) = self.refusal(value) {
            p.push(field, message);
        }
    }

    /// The file's keys of its values: [`Self::field`], or `field[0]`..`field[3]`.
    pub fn fields(&self) -> Vec<String> {
        if self.per_channel {
            (0..CHANNEL_SUFFIXES.len())
                .map(|i| format!("{}[{i}]", self.field))
                .collect()
        } else {
            vec![self.field.to_string()]
        }
    }

    /// Its parameter ids, one per [`Self::fields`] entry, after `prefix` (joined with
    /// `_` when not empty); none without a parameter.
    pub fn params(&self, prefix: &str) -> Vec<String> {
        if self.param.is_empty() {
            return Vec::new();
        }
        let id = if prefix.is_empty() {
            self.param.to_string()
        } else {
            format!("{prefix}_{}", self.param)
        };
        if self.per_channel {
            CHANNEL_SUFFIXES
                .iter()
                .map(|c| format!("{id}_{c}"))
                .collect()
        } else {
            vec![id]
        }
    }

    /// The name numbered `value` of a [`Kind::Enum`].
    pub fn name_of(&self, value: f64) -> Option<&'static str> {
        match self.kind {
            Kind::Enum(names) if self.allows(value) => Some(names[(value - self.min) as usize]),
            _ => None,
        }
    }

    /// The number of `name` in a [`Kind::Enum`].
    pub fn number_of(&self, name: &str) -> Option<f64> {
        match self.kind {
            Kind::Enum(names) => names
                .iter()
                .position(|n| *n == name)
                .map(|i| self.min + i as f64),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tunable_names_its_keys_and_parameters_and_checks_its_range() {
        let k1 = Tunable::float("law.k1", "K1", 1e-6, 100.0, "1/s", "k1").channels();
        assert_eq!(k1.fields()[3], "law.k1[3]");
        assert_eq!(
            k1.params("FADSC"),
            ["FADSC_K1_X", "FADSC_K1_Y", "FADSC_K1_Z", "FADSC_K1_PSI"]
        );
        assert!(k1.allows(100.0) && !k1.allows(0.0) && !k1.allows(f64::NAN));
        let mut p = Problems::new();
        k1.check(&mut p, "law.k1[0]", 101.0);
        assert_eq!(
            p.list[0].message,
            "101 is out of range: allowed [0.000001, 100] 1/s"
        );
        let action = Tunable::choice("failsafe.gcs_action", "FS_GCS_ACTION", &["a", "b"], 1.0, "");
        assert_eq!((action.min, action.max), (1.0, 2.0));
        assert_eq!(
            (action.name_of(2.0), action.number_of("a")),
            (Some("b"), Some(1.0))
        );
        assert!(!action.allows(1.5), "whole numbers only");
        assert!(Tunable::flag("", "FD_RESET", "").params("").len() == 1);
        assert!(
            Tunable::float("x", "", 0.0, 1.0, "", "")
                .params("")
                .is_empty()
        );
    }
}
