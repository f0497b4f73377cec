//! An output directory: `campaign.json`, `cases.jsonl` (one case a line),
//! `runs.jsonl` (one (case, scheme) a line, by case then the schemes' order),
//! `summary.md` and the Pareto figures, all from the lines alone, so that a run and a
//! merge of its shards write the same bytes.

use std::path::{Path, PathBuf};

use super::meta::{Meta, Record};
use super::{plot, summary};
use crate::Error;

/// The file names.
pub const META: &str = "campaign.json";
/// Cases file.
pub const CASES: &str = "cases.jsonl";
/// Rows file.
pub const RUNS: &str = "runs.jsonl";
/// Summary file.
pub const SUMMARY: &str = "summary.md";

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

fn bad(path: &Path, message: String) -> Error {
    Error::Variant {
        name: path.display().to_string(),
        message,
    }
}

fn lines_text(lines: &[String]) -> String {
    let mut s = String::with_capacity(lines.iter().map(|l| l.len() + 1).sum());
    for l in lines {
        s.push_str(l);
        s.push('\n');
    }
    s
}

/// Writes `dir` from its campaign, case lines and row lines (both already in order);
/// returns the figures written.
pub fn write(
    dir: &Path,
    meta: &Meta,
    cases: &[String],
    rows: &[String],
) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let put = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(io(&p))
    };
    put(META, &meta.text())?;
    put(CASES, &lines_text(cases))?;
    put(RUNS, &lines_text(rows))?;
    let records = rows
        .iter()
        .map(|l| Record::parse(l).map_err(|e| bad(&dir.join(RUNS), e.to_string())))
        .collect::<Result<Vec<_>, _>>()?;
    put(SUMMARY, &summary::markdown(meta, &records))?;
    plot::write_all(dir, &summary::groups(meta, &records))
}

/// What a directory holds: its campaign, case lines and row lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Contents {
    /// `campaign.json`.
    pub meta: Meta,
    /// `cases.jsonl`.
    pub cases: Vec<String>,
    /// `runs.jsonl`.
    pub rows: Vec<String>,
}

/// Reads an output directory.
pub fn read(dir: &Path) -> Result<Contents, Error> {
    let get = |name: &str| {
        let p = dir.join(name);
        std::fs::read_to_string(&p).map_err(io(&p))
    };
    let mp = dir.join(META);
    let meta: Meta = serde_json::from_str(&get(META)?).map_err(|e| bad(&mp, e.to_string()))?;
    if meta.format != super::meta::FORMAT {
        return Err(bad(
            &mp,
            format!("format {} (expected {})", meta.format, super::meta::FORMAT),
        ));
    }
    let lines = |t: String| t.lines().map(str::to_string).collect::<Vec<_>>();
    Ok(Contents {
        meta,
        cases: lines(get(CASES)?),
        rows: lines(get(RUNS)?),
    })
}
