//! Persisted state in the state directory, written atomically (write a temporary file,
//! flush it to disk, rename it over the old one, flush the directory), so that a crash
//! at any instant leaves either the old or the new file, never a torn one.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

use super::mission_state::Stored;

/// The default state directory: `$XDG_DATA_HOME/auv-autopilot`, else
/// `$HOME/.local/share/auv-autopilot`, else `./state`.
pub fn default_state_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("XDG_DATA_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("auv-autopilot");
    }
    if let Some(h) = std::env::var_os("HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(h).join(".local/share/auv-autopilot");
    }
    PathBuf::from("state")
}

/// File of the persisted parameters.
pub fn params_file(dir: &Path) -> PathBuf {
    dir.join("params.json")
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Saves parameter values.
pub fn save_params(dir: &Path, values: &BTreeMap<String, f64>) -> std::io::Result<()> {
    let json = serde_json::to_string_pretty(values).expect("a map of numbers serializes") + "\n";
    write_atomic(&params_file(dir), json.as_bytes())
}

/// Loads parameter values; a missing file is an empty set. A file that does not parse
/// is moved aside (`params.json.corrupt`) and reported, never silently overwritten.
pub fn load_params(dir: &Path) -> Result<BTreeMap<String, f64>, String> {
    Ok(load_json(&params_file(dir))?.unwrap_or_default())
}

/// File of the persisted mission.
pub fn mission_file(dir: &Path) -> PathBuf {
    dir.join("mission.json")
}

/// Saves the mission and its origin.
pub fn save_mission(dir: &Path, stored: &Stored) -> std::io::Result<()> {
    let json = serde_json::to_string_pretty(stored).map_err(std::io::Error::other)? + "\n";
    write_atomic(&mission_file(dir), json.as_bytes())
}

/// Loads the persisted mission (None when there is none); a corrupt file is moved aside.
pub fn load_mission(dir: &Path) -> Result<Option<Stored>, String> {
    load_json(&mission_file(dir))
}

/// Reads a JSON file: None when missing; a file that does not parse is moved aside
/// (`NAME.json.corrupt`) and reported, never silently overwritten.
fn load_json<T: DeserializeOwned>(path: &Path) -> Result<Option<T>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    serde_json::from_str(&text).map(Some).map_err(|e| {
        let aside = path.with_extension("json.corrupt");
        let _ = std::fs::rename(path, &aside);
        format!("{}: {e} (moved to {})", path.display(), aside.display())
    })
}

/// Writes parameter sets in a thread of its own, in order, coalescing a burst into its
/// last set (a ground station writing many parameters does not stall the control loop
/// on each write). Dropping it finishes the pending write.
pub struct ParamWriter {
    tx: Option<std::sync::mpsc::Sender<BTreeMap<String, f64>>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl ParamWriter {
    /// A writer into `dir`.
    pub fn new(dir: PathBuf) -> Self {
        let (tx, rx) = std::sync::mpsc::channel::<BTreeMap<String, f64>>();
        let thread = std::thread::spawn(move || {
            while let Ok(mut values) = rx.recv() {
                while let Ok(newer) = rx.try_recv() {
                    values = newer;
                }
                if let Err(e) = save_params(&dir, &values) {
                    tracing::warn!("parameters not saved in {}: {e}", dir.display());
                }
            }
        });
        ParamWriter {
            tx: Some(tx),
            thread: Some(thread),
        }
    }

    /// Queues a set of values.
    pub fn save(&self, values: BTreeMap<String, f64>) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(values);
        }
    }
}

impl Drop for ParamWriter {
    fn drop(&mut self) {
        self.tx = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_corruption() {
        let dir = std::env::temp_dir().join(format!("persist-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert!(load_params(&dir).unwrap().is_empty());
        let mut m = BTreeMap::new();
        m.insert("FADSC_K1_X".to_string(), 3.5);
        save_params(&dir, &m).unwrap();
        assert_eq!(load_params(&dir).unwrap(), m);
        std::fs::write(params_file(&dir), "{ torn").unwrap();
        let e = load_params(&dir).unwrap_err();
        assert!(e.contains("corrupt"), "{e}");
        assert!(dir.join("params.json.corrupt").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
