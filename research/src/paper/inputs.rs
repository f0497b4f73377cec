//! The configuration the reproduction runs on: copies of `config/` embedded at build
//! time (so `paper` runs from any directory and its results cannot drift with local
//! edits), or a configuration directory given on the command line.

use std::path::{Path, PathBuf};

use model::embedded::{Embedded, ROOT};
use plant_sim::Scenario;

use crate::Error;
use control::{ControllerSpec, ControllersFile};

/// Every file the reproduction reads, relative to `config/`.
const EMBEDDED: Embedded = model::embed_config!(
    "vehicle.toml",
    "frames/paper.toml",
    "controllers.toml",
    "scenarios/paper_observers_s50.toml",
    "scenarios/paper_observers_s300.toml",
    "scenarios/paper_s1.toml",
    "scenarios/paper_s2.toml",
    "scenarios/paper_s3.toml",
);

/// Where configuration comes from.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// `None`: the embedded copy.
    dir: Option<PathBuf>,
    controllers: Vec<ControllerSpec>,
}

impl Inputs {
    /// The configuration embedded in the binary.
    pub fn embedded() -> Result<Inputs, Error> {
        Self::new(None, None)
    }

    /// Files from `dir` (laid out like `config/`); `controllers` overrides
    /// `dir/controllers.toml`.
    pub fn new(dir: Option<PathBuf>, controllers: Option<PathBuf>) -> Result<Inputs, Error> {
        let mut inputs = Inputs {
            dir,
            controllers: Vec::new(),
        };
        let path = controllers.unwrap_or_else(|| inputs.root().join("controllers.toml"));
        let text = inputs.read(&path).map_err(|error| model::Error::Io {
            path: path.clone(),
            error,
        })?;
        let file: ControllersFile = model::config::parse_toml(&text, &path)?;
        inputs.controllers = file.validate().map_err(|e| e.in_file(&path))?;
        Ok(inputs)
    }

    /// Adds the schemes of another controllers file (read from disk), e.g. candidates
    /// run beside the paper's; a name already present is refused.
    pub fn add_controllers(&mut self, path: &Path) -> Result<(), Error> {
        extend_controllers(&mut self.controllers, path)
    }

    fn root(&self) -> PathBuf {
        self.dir.clone().unwrap_or_else(|| PathBuf::from(ROOT))
    }

    fn read(&self, path: &Path) -> std::io::Result<String> {
        if self.dir.is_some() {
            return std::fs::read_to_string(path);
        }
        EMBEDDED
            .read(path)
            .or_else(|e| std::fs::read_to_string(path).map_err(|_| e))
    }

    /// Loads `scenarios/NAME.toml`.
    pub fn scenario(&self, name: &str) -> Result<Scenario, Error> {
        let path = self.root().join("scenarios").join(format!("{name}.toml"));
        Ok(Scenario::load_with(&path, &|p: &Path| self.read(p))?)
    }

    /// Every scheme of the controllers file, in its order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.controllers.iter().map(|c| c.name.as_str())
    }

    /// The controller scheme called `name`.
    pub fn controller(&self, name: &str) -> Result<ControllerSpec, Error> {
        self.controllers
            .iter()
            .find(|c| c.name == name)
            .cloned()
            .ok_or_else(|| Error::MissingController(name.to_string()))
    }
}

/// Appends the schemes of the controllers file at `path` (read from disk) to `list`;
/// a name already in `list` is refused and nothing is added.
pub fn extend_controllers(list: &mut Vec<ControllerSpec>, path: &Path) -> Result<(), Error> {
    let text = std::fs::read_to_string(path).map_err(|error| model::Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let file: ControllersFile = model::config::parse_toml(&text, path)?;
    let specs = file.validate().map_err(|e| e.in_file(path))?;
    if let Some(dup) = specs.iter().find(|s| list.iter().any(|l| l.name == s.name)) {
        return Err(Error::Variant {
            name: path.display().to_string(),
            message: format!("scheme {:?} is already in the controllers file", dup.name),
        });
    }
    list.extend(specs);
    Ok(())
}
