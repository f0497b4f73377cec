//! Copies of `config/` built into a binary, so that it runs from any directory and its
//! defaults cannot drift with local edits: [`embed_config!`](crate::embed_config) makes
//! the table, [`Embedded`] serves the paths a loader asks for.

use std::path::Path;

/// The virtual directory the embedded files are read from, as error messages name it.
pub const ROOT: &str = "config";

/// An [`Embedded`] table of files of the workspace's `config/`, by their paths relative
/// to it: `embed_config!("vehicle.toml", "frames/paper.toml")`. The files are read at
/// build time from `config/` next to the calling crate.
#[macro_export]
macro_rules! embed_config {
    ($($rel:literal),* $(,)?) => {
        $crate::embedded::Embedded(&[$((
            $rel,
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/", $rel)),
        )),*])
    };
}

/// Embedded files, each `(path relative to config/, text)`.
#[derive(Debug, Clone, Copy)]
pub struct Embedded(pub &'static [(&'static str, &'static str)]);

impl Embedded {
    /// The file at `path` (`config/frames/paper.toml`, or relative to `config/`), when
    /// it is embedded.
    pub fn get(&self, path: &Path) -> Option<&'static str> {
        let rel = path.strip_prefix(ROOT).unwrap_or(path);
        self.0
            .iter()
            .find(|(name, _)| Path::new(name) == rel)
            .map(|(_, text)| *text)
    }

    /// The same as a read: `NotFound` when the file is not embedded.
    pub fn read(&self, path: &Path) -> std::io::Result<String> {
        self.get(path).map(str::to_string).ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::NotFound, "not an embedded file")
        })
    }
}
