//! The space the optimiser searches: a scheme of the controllers file (the base) and
//! the entries of it that it may scale, read from a space file
//! (`research/candidates/nreso-tune.toml`).
//!
//! Every parameter is a dimensionless factor on one or more of the base's numbers,
//! named by their path in its controllers-file entry (`law.k1.0` is the first
//! element of `law.k1`). A factor of 1 everywhere is the base itself. A candidate is
//! the base's entry with the factors applied, validated by the same code as the
//! controllers file, so it is a scheme any campaign can fly.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::Error;
use control::ControllerSpec;

/// The most parameters a space may have: Nelder-Mead's simplex has one vertex more.
pub const MAX_PARAMETERS: usize = 12;

/// A space file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpaceFile {
    /// The scheme of the controllers file the factors apply to.
    pub base: String,
    /// The name of the candidates (a scheme of its own in `best.toml`).
    pub name: String,
    /// The parameters, in order.
    pub parameter: Vec<ParameterConfig>,
}

/// One parameter.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterConfig {
    /// Short name (the evaluations' column).
    pub name: String,
    /// What it scales, with its unit.
    pub description: String,
    /// The numbers it multiplies, each a path into the base's entry.
    pub paths: Vec<String>,
    /// The factor's range `[lo, hi]`, with `0 < lo < 1 < hi <= 100`.
    pub scale: [f64; 2],
}

/// One validated parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Short name.
    pub name: String,
    /// What it scales.
    pub description: String,
    /// The paths, split at the dots.
    pub paths: Vec<Vec<String>>,
    /// The base's numbers at the paths.
    pub base: Vec<f64>,
    /// The factor's range.
    pub scale: [f64; 2],
}

/// A validated space.
#[derive(Debug, Clone)]
pub struct Space {
    /// The candidates' name.
    pub name: String,
    /// The base scheme's name.
    pub base: String,
    /// The base's entry of the controllers file.
    entry: toml::Table,
    /// The parameters.
    pub parameters: Vec<Parameter>,
    /// The space file.
    pub file: PathBuf,
}

fn bad(file: &Path, message: String) -> Error {
    Error::Variant {
        name: file.display().to_string(),
        message,
    }
}

fn at<'a>(mut v: &'a mut toml::Value, path: &[String]) -> Option<&'a mut toml::Value> {
    for key in path {
        v = match v {
            toml::Value::Table(t) => t.get_mut(key)?,
            toml::Value::Array(a) => a.get_mut(key.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(v)
}

impl Space {
    /// Reads the space file `file` against the controllers file's text.
    pub fn load(file: &Path, controllers: (&Path, &str)) -> Result<Space, Error> {
        let space: SpaceFile = model::config::load_toml(file)?;
        let doc: toml::Table = model::config::parse_toml(controllers.1, controllers.0)?;
        Space::new(space, &doc, file)
    }

    /// Checks `space` against the controllers document `doc`.
    pub fn new(space: SpaceFile, doc: &toml::Table, file: &Path) -> Result<Space, Error> {
        let entry = doc
            .get("controller")
            .and_then(toml::Value::as_array)
            .and_then(|list| {
                list.iter()
                    .filter_map(toml::Value::as_table)
                    .find(|t| t.get("name").and_then(toml::Value::as_str) == Some(&space.base))
            })
            .cloned()
            .ok_or_else(|| Error::MissingController(space.base.clone()))?;
        if space.parameter.is_empty() || space.parameter.len() > MAX_PARAMETERS {
            return Err(bad(
                file,
                format!(
                    "{} parameters (1 to {MAX_PARAMETERS})",
                    space.parameter.len()
                ),
            ));
        }
        if space.name == space.base {
            return Err(bad(file, "the candidates need a name of their own".into()));
        }
        let mut value = toml::Value::Table(entry.clone());
        let mut parameters: Vec<Parameter> = Vec::new();
        for p in space.parameter {
            let [lo, hi] = p.scale;
            if !(lo.is_finite()
                && hi.is_finite()
                && 0.0 < lo
                && lo < 1.0
                && 1.0 < hi
                && hi <= 100.0)
            {
                return Err(bad(
                    file,
                    format!(
                        "{}: scale [{lo}, {hi}] is not 0 < lo < 1 < hi <= 100",
                        p.name
                    ),
                ));
            }
            if parameters.iter().any(|q| q.name == p.name) || p.paths.is_empty() {
                return Err(bad(file, format!("{}: a name twice, or no path", p.name)));
            }
            let mut paths = Vec::new();
            let mut base = Vec::new();
            for path in &p.paths {
                let split: Vec<String> = path.split('.').map(String::from).collect();
                let x = at(&mut value, &split)
                    .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
                    .filter(|x| x.is_finite() && *x > 0.0)
                    .ok_or_else(|| {
                        bad(
                            file,
                            format!(
                                "{}: {path} is not a positive number of {}",
                                p.name, space.base
                            ),
                        )
                    })?;
                paths.push(split);
                base.push(x);
            }
            parameters.push(Parameter {
                name: p.name,
                description: p.description,
                paths,
                base,
                scale: p.scale,
            });
        }
        Ok(Space {
            name: space.name,
            base: space.base,
            entry,
            parameters,
            file: file.to_path_buf(),
        })
    }

    /// The controllers-file entry with the factors `scales` (one per parameter).
    pub fn entry(&self, scales: &[f64]) -> toml::Table {
        let mut value = toml::Value::Table(self.entry.clone());
        for (p, s) in self.parameters.iter().zip(scales) {
            for (path, b) in p.paths.iter().zip(&p.base) {
                *at(&mut value, path).expect("checked in new") = toml::Value::Float(b * s);
            }
        }
        let toml::Value::Table(mut t) = value else {
            unreachable!("a table")
        };
        t.insert("name".into(), toml::Value::String(self.name.clone()));
        t
    }

    /// A controllers file of the one candidate `scales`.
    pub fn file_text(&self, scales: &[f64]) -> String {
        let mut doc = toml::Table::new();
        doc.insert(
            "controller".into(),
            toml::Value::Array(vec![toml::Value::Table(self.entry(scales))]),
        );
        toml::to_string(&doc).expect("plain data")
    }

    /// The candidate `scales` as a scheme, validated as the controllers file is.
    pub fn spec(&self, scales: &[f64]) -> Result<ControllerSpec, Error> {
        let text = self.file_text(scales);
        let f: control::ControllersFile = model::config::parse_toml(&text, &self.file)?;
        let mut specs = f.validate().map_err(|e| e.in_file(&self.file))?;
        Ok(specs.remove(0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = r#"
[[controller]]
name = "A"
observer = { kind = "leso", bandwidth = 10.0 }
law = { kind = "pd", kp = [1.0, 2.0, 3.0, 4.0], kd = [1.0, 1.0, 1.0, 1.0] }
"#;

    fn space(paths: &[&str], scale: [f64; 2]) -> Result<Space, Error> {
        let file = SpaceFile {
            base: "A".into(),
            name: "A-tuned".into(),
            parameter: vec![ParameterConfig {
                name: "p".into(),
                description: "d".into(),
                paths: paths.iter().map(|s| s.to_string()).collect(),
                scale,
            }],
        };
        Space::new(file, &toml::from_str(DOC).unwrap(), Path::new("s.toml"))
    }

    #[test]
    fn a_factor_multiplies_every_number_it_names_and_nothing_else() {
        let s = space(&["law.kp.0", "law.kp.2"], [0.5, 2.0]).unwrap();
        let e = s.entry(&[1.5]);
        let kp = e["law"]["kp"].as_array().unwrap();
        let kp: Vec<f64> = kp.iter().map(|v| v.as_float().unwrap()).collect();
        assert_eq!(kp, vec![1.5, 2.0, 4.5, 4.0]);
        assert_eq!(e["name"].as_str(), Some("A-tuned"));
        assert_eq!(e["observer"]["bandwidth"].as_float(), Some(10.0));
    }

    #[test]
    fn a_path_that_names_no_positive_number_and_a_range_without_one_are_refused() {
        let msg = |r: Result<Space, Error>| r.unwrap_err().to_string();
        assert!(msg(space(&["law.kp.9"], [0.5, 2.0])).contains("law.kp.9"));
        assert!(msg(space(&["law.kind"], [0.5, 2.0])).contains("law.kind"));
        assert!(msg(space(&["law.kp.0"], [1.2, 2.0])).contains("0 < lo < 1 < hi"));
        assert!(msg(space(&["law.kp.0"], [0.5, f64::NAN])).contains("0 < lo < 1 < hi"));
    }
}
