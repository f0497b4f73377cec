//! `campaign select`: a campaign directory with some schemes left out and another
//! default counted, written as the run of only those schemes would write it (rows are
//! deterministic per (case, scheme), and the summary and figures come from the lines
//! alone). It answers "had X been the default, among these schemes" without flying
//! the campaign again.

use std::path::{Path, PathBuf};

use super::meta::{Meta, Record};
use super::output;
use crate::Error;

fn bad(message: String) -> Error {
    Error::Variant {
        name: "select".to_string(),
        message,
    }
}

/// Writes `out` from `input` without the schemes `drop`, counting `default`'s wins;
/// returns the new campaign and the figures written.
pub fn select(
    out: &Path,
    input: &Path,
    drop: &[String],
    default: &str,
) -> Result<(Meta, Vec<PathBuf>), Error> {
    let c = output::read(input)?;
    // Writing over the input would lose the rows of the schemes dropped.
    if out.canonicalize().ok() == input.canonicalize().ok() {
        return Err(bad(format!(
            "{} is the campaign read; write to another directory",
            out.display()
        )));
    }
    if let Some(d) = drop.iter().find(|d| c.meta.scheme_index(d).is_none()) {
        return Err(bad(format!("{d:?} is not a scheme of {}", input.display())));
    }
    let meta = Meta {
        schemes: c
            .meta
            .schemes
            .iter()
            .filter(|s| !drop.contains(s))
            .cloned()
            .collect(),
        default: default.to_string(),
        ..c.meta.clone()
    };
    if meta.scheme_index(default).is_none() {
        return Err(bad(format!("the default {default:?} is not a scheme kept")));
    }
    let mut rows = Vec::with_capacity(c.rows.len());
    for l in c.rows {
        let r = Record::parse(&l).map_err(|e| bad(format!("bad row {l:?}: {e}")))?;
        if !drop.contains(&r.scheme) {
            rows.push(l);
        }
    }
    let figs = output::write(out, &meta, &c.cases, &rows)?;
    Ok((meta, figs))
}
