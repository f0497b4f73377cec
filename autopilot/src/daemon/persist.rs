//! Persisted state in the state directory, written atomically (write a temporary file,
//! flush it to disk, rename it over the old one, flush the directory), so that a crash
//! at any instant leaves either the old or the new file, never a torn one.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use tokio::sync::mpsc::UnboundedSender;

use super::mission_state::Stored;
use super::param_store::ParamSnapshot;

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

/// Readies the state directory at start: creates it, removes the temporary files a
/// killed write left (`NAME.tmpPID`, never renamed, so never the state), and proves it
/// can be written (a probe file written as the state is, then removed). Returns the
/// temporary files removed. An error here stops the daemon: a directory that cannot
/// be written would confirm values it cannot keep.
pub fn prepare_state_dir(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut swept = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if is_temporary(&path) {
            std::fs::remove_file(&path)?;
            swept.push(path);
        }
    }
    let probe = dir.join(".write-probe");
    write_atomic(&probe, b"probe\n")?;
    std::fs::remove_file(&probe)?;
    Ok(swept)
}

/// Whether `path` is a temporary file of [`write_atomic`]: `NAME.tmp` and digits.
fn is_temporary(path: &Path) -> bool {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return false;
    };
    name.rsplit_once(".tmp").is_some_and(|(stem, pid)| {
        !stem.is_empty() && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())
    })
}

/// File of the persisted parameters.
pub fn params_file(dir: &Path) -> PathBuf {
    dir.join("params.json")
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_mode(path, bytes, 0o644)
}

/// Writes `bytes` to `path` atomically, readable by its owner only (mode 0600 from
/// creation: the temporary file is never readable by others either).
pub fn write_atomic_private(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_mode(path, bytes, 0o600)
}

fn write_atomic_mode(path: &Path, bytes: &[u8], mode: u32) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    {
        let mut open = std::fs::OpenOptions::new();
        open.write(true).create(true).truncate(true);
        #[cfg(unix)]
        std::os::unix::fs::OpenOptionsExt::mode(&mut open, mode);
        #[cfg(not(unix))]
        let _ = mode;
        let mut f = open.open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    sync_dir(dir)
}

/// Flushes a directory's entries (a rename or a removal in it) to disk, where the
/// platform and file system can (some refuse to open or flush a directory: the rename
/// itself is atomic there all the same).
pub fn sync_dir(dir: &Path) -> std::io::Result<()> {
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
pub fn load_json<T: DeserializeOwned>(path: &Path) -> Result<Option<T>, String> {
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

/// Writes parameter snapshots in a thread of its own, in order, and reports each
/// outcome (its generation, and the error if any) on `done`: the control loop never
/// waits on the disk, and the core confirms a set only once its write is reported.
/// Dropping it finishes the pending write.
pub struct ParamWriter {
    tx: Option<std::sync::mpsc::Sender<ParamSnapshot>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl ParamWriter {
    /// A writer into `dir`, reporting on `done`.
    pub fn new(dir: PathBuf, done: UnboundedSender<(u64, Result<(), String>)>) -> Self {
        let (tx, rx) = std::sync::mpsc::channel::<ParamSnapshot>();
        let thread = std::thread::spawn(move || {
            while let Ok(snapshot) = rx.recv() {
                let result = save_params(&dir, &snapshot.values).map_err(|e| e.to_string());
                if let Err(e) = &result {
                    tracing::warn!("parameters not saved in {}: {e}", dir.display());
                }
                let _ = done.send((snapshot.generation, result));
            }
        });
        ParamWriter {
            tx: Some(tx),
            thread: Some(thread),
        }
    }

    /// Queues a snapshot.
    pub fn save(&self, snapshot: ParamSnapshot) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(snapshot);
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
    fn start_sweeps_temporary_files_and_proves_the_directory_writable() {
        let dir = std::env::temp_dir().join(format!("persist-sweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in [
            "params.json.tmp123",
            "mission.json.tmp9",
            "params.json",
            "x.tmpfile",
            ".tmp1",
        ] {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        let mut swept = prepare_state_dir(&dir).unwrap();
        swept.sort();
        assert_eq!(
            swept,
            [
                dir.join("mission.json.tmp9"),
                dir.join("params.json.tmp123")
            ]
        );
        let mut left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(left, [".tmp1", "params.json", "x.tmpfile"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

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
