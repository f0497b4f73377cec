//! `campaign merge`: shard directories (or merged ones, in any grouping) into one
//! directory, byte-identical to the directory of one unsharded run: the lines are
//! copied as written, put back in case then scheme order, and the summary and figures
//! regenerated from them. Refused: directories of different campaigns (seed, case
//! count, duration, schemes, default), a (case, scheme) twice, or one missing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::meta::{Meta, Record};
use super::output;
use crate::Error;

fn bad(what: String) -> Error {
    Error::Variant {
        name: "merge".to_string(),
        message: what,
    }
}

/// Case index of a `cases.jsonl` line.
fn case_index(line: &str) -> Option<u64> {
    serde_json::from_str::<serde_json::Value>(line)
        .ok()?
        .get("index")?
        .as_u64()
}

/// Merges `inputs` into `out`; returns the merged campaign and the figures written.
pub fn merge(out: &Path, inputs: &[PathBuf]) -> Result<(Meta, Vec<PathBuf>), Error> {
    let Some(first) = inputs.first() else {
        return Err(bad("no input directory".to_string()));
    };
    let mut meta = output::read(first)?.meta;
    let mut cases: BTreeMap<u64, String> = BTreeMap::new();
    let mut rows: BTreeMap<(u64, usize), String> = BTreeMap::new();
    for dir in inputs {
        let c = output::read(dir)?;
        let at = |m: String| bad(format!("{}: {m}", dir.display()));
        if !c.meta.same_campaign(&meta) {
            return Err(at(format!(
                "another campaign ({:?}) than {} ({:?})",
                c.meta,
                first.display(),
                meta
            )));
        }
        for l in c.cases {
            let i = case_index(&l).ok_or_else(|| at(format!("bad case line {l:?}")))?;
            if let Some(old) = cases.insert(i, l) {
                if cases[&i] != old {
                    return Err(at(format!("case {i} differs between inputs")));
                }
            }
        }
        for l in c.rows {
            let r = Record::parse(&l).map_err(|e| at(format!("bad row {l:?}: {e}")))?;
            let j = meta
                .scheme_index(&r.scheme)
                .ok_or_else(|| at(format!("unknown scheme {:?}", r.scheme)))?;
            if rows.insert((r.case, j), l).is_some() {
                return Err(at(format!("case {} of {} twice", r.case, r.scheme)));
            }
        }
    }
    let n = meta.cases;
    if let Some(i) = (0..n).find(|i| !cases.contains_key(i)) {
        return Err(bad(format!(
            "case {i} of 0..{n} is in no input (a shard missing?)"
        )));
    }
    if let Some(i) = cases
        .keys()
        .chain(rows.keys().map(|k| &k.0))
        .find(|&&i| i >= n)
    {
        return Err(bad(format!("case {i} is beyond the campaign's {n}")));
    }
    for i in 0..n {
        for (j, s) in meta.schemes.iter().enumerate() {
            if !rows.contains_key(&(i, j)) {
                return Err(bad(format!("no row for case {i} of {s}")));
            }
        }
    }
    meta.shard = super::shard::Shard::WHOLE.to_string();
    let cases: Vec<String> = cases.into_values().collect();
    let rows: Vec<String> = rows.into_values().collect();
    let figs = output::write(out, &meta, &cases, &rows)?;
    Ok((meta, figs))
}
