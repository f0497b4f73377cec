//! `summary.md`: per scheme, how often it has the lowest RMSET, and the median and p95
//! of RMSET (eq 40) and INT (eq 39), over the campaign and per scenario, frame and
//! noise decade. Quantiles are nearest-rank over every case of the group; a refused
//! run counts as +inf, a diverged one with its figures.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::cases::NOISE_BUCKETS;
use super::margin::{Margin, margin};
use super::meta::{Meta, Record};
use crate::campaign::quantile;

/// One scheme's figures over a group of cases.
#[derive(Debug, Clone, PartialEq)]
pub struct SchemeStats {
    /// Scheme.
    pub scheme: String,
    /// Cases where it has the lowest RMSET (ties count for each).
    pub wins: usize,
    /// The same on RMSET over t >= 10 s.
    pub wins_10: usize,
    /// Median and p95 RMSET.
    pub rmset: [f64; 2],
    /// Median and p95 RMSET over t >= 10 s.
    pub rmset_10: [f64; 2],
    /// Median and p95 INT.
    pub int: [f64; 2],
    /// Diverged runs.
    pub diverged: usize,
    /// Refused runs.
    pub refused: usize,
    /// Every run's (INT, RMSET), finite ones only.
    pub points: Vec<(f64, f64)>,
}

/// A group of cases and every scheme's figures on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Label, e.g. `scenario 2`.
    pub label: String,
    /// Cases in the group.
    pub cases: usize,
    /// Per scheme, in the campaign's order.
    pub schemes: Vec<SchemeStats>,
    /// The default's RMSET against the lowest of the others'.
    pub margin: Option<Margin>,
}

/// The complete cases of `records` (every scheme present), each as its rows in
/// scheme order.
pub fn by_case<'a>(meta: &Meta, records: &'a [Record]) -> Vec<Vec<&'a Record>> {
    let mut map: BTreeMap<u64, Vec<&Record>> = BTreeMap::new();
    for r in records {
        map.entry(r.case).or_default().push(r);
    }
    map.into_values()
        .filter_map(|mut v| {
            v.sort_by_key(|r| meta.scheme_index(&r.scheme));
            (v.len() == meta.schemes.len()).then_some(v)
        })
        .collect()
}

fn wins_of(case: &[&Record], f: fn(&Record) -> f64) -> Vec<bool> {
    let best = case.iter().map(|r| f(r)).fold(f64::INFINITY, f64::min);
    case.iter()
        .map(|r| best.is_finite() && f(r) <= best)
        .collect()
}

/// The median and p95 (nearest rank) of `v`, NaN when empty.
pub(crate) fn median_p95(v: &[f64]) -> [f64; 2] {
    [0.5, 0.95].map(|q| quantile(v, q).unwrap_or(f64::NAN))
}

/// The figures of the cases `cases` (complete cases, rows in scheme order).
pub fn group(meta: &Meta, label: &str, cases: &[&Vec<&Record>]) -> Group {
    let schemes = meta
        .schemes
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let rows: Vec<&Record> = cases.iter().map(|c| c[j]).collect();
            let col = |f: fn(&Record) -> f64| rows.iter().map(|r| f(r)).collect::<Vec<_>>();
            SchemeStats {
                scheme: name.clone(),
                wins: cases
                    .iter()
                    .filter(|c| wins_of(c, Record::rmset)[j])
                    .count(),
                wins_10: cases
                    .iter()
                    .filter(|c| wins_of(c, Record::rmset_10)[j])
                    .count(),
                rmset: median_p95(&col(Record::rmset)),
                rmset_10: median_p95(&col(Record::rmset_10)),
                int: median_p95(&col(Record::int)),
                diverged: rows.iter().filter(|r| r.status == "diverged").count(),
                refused: rows.iter().filter(|r| r.status == "refused").count(),
                points: rows
                    .iter()
                    .filter_map(|r| Some((r.int?, r.rmset?)))
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .collect(),
            }
        })
        .collect();
    Group {
        label: label.to_string(),
        cases: cases.len(),
        schemes,
        margin: margin(meta, cases),
    }
}

/// The campaign, then each scenario, frame and noise decade that has cases.
pub fn groups(meta: &Meta, records: &[Record]) -> Vec<Group> {
    let cases = by_case(meta, records);
    let pick = |f: &dyn Fn(&Record) -> bool| cases.iter().filter(|c| f(c[0])).collect::<Vec<_>>();
    let mut out = vec![group(meta, "campaign", &pick(&|_| true))];
    for s in 1..=3u8 {
        out.push(group(
            meta,
            &format!("scenario {s}"),
            &pick(&|r| r.scenario == s),
        ));
    }
    for f in ["paper", "vectored6"] {
        out.push(group(meta, &format!("frame {f}"), &pick(&|r| r.frame == f)));
    }
    for n in NOISE_BUCKETS {
        out.push(group(meta, &format!("noise {n}"), &pick(&|r| r.noise == n)));
    }
    out.retain(|g| g.cases > 0 || g.label == "campaign");
    out
}

fn pct(n: usize, d: usize) -> String {
    if d == 0 {
        "-".to_string()
    } else {
        format!("{n} ({:.1} %)", 100.0 * n as f64 / d as f64)
    }
}

fn fig(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else if v.is_nan() {
        "-".to_string()
    } else {
        "inf".to_string()
    }
}

/// The markdown of `summary.md`.
pub fn markdown(meta: &Meta, records: &[Record]) -> String {
    let gs = groups(meta, records);
    let all = &gs[0];
    let mut md = String::new();
    let _ = writeln!(md, "# Monte Carlo campaign\n");
    let _ = writeln!(
        md,
        "Seed {}, {} cases of {} in this directory (shard {}), {} s per run, {} schemes: \
         {}. Default: {}. Rows: `runs.jsonl`; cases: `cases.jsonl`; docs/campaign.md.\n",
        meta.seed,
        all.cases,
        meta.cases,
        meta.shard,
        meta.duration,
        meta.schemes.len(),
        meta.schemes.join(", "),
        meta.default
    );
    if let Some(d) = meta.scheme_index(&meta.default).map(|j| &all.schemes[j]) {
        let _ = writeln!(
            md,
            "**{} has the lowest RMSET (eq 40, from t = 0) in {} of {} cases** (target: \
             at least 95 %); over t >= 10 s: {}.\n",
            d.scheme,
            pct(d.wins, all.cases),
            all.cases,
            pct(d.wins_10, all.cases)
        );
    }
    let _ = writeln!(
        md,
        "Lowest RMSET: cases where the scheme's RMSET is the smallest of all schemes (ties \
         count for each). RMSET in m s^1/2, INT in N s; median and p95 are nearest-rank \
         over the cases, a refused run counting as inf.\n"
    );
    let _ = writeln!(
        md,
        "| scheme | lowest RMSET | lowest RMSET t>=10 s | median RMSET | p95 RMSET | \
         median RMSET t>=10 s | p95 RMSET t>=10 s | median INT | p95 INT | diverged | refused |"
    );
    let _ = writeln!(
        md,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for s in &all.schemes {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.scheme,
            pct(s.wins, all.cases),
            pct(s.wins_10, all.cases),
            fig(s.rmset[0], 3),
            fig(s.rmset[1], 3),
            fig(s.rmset_10[0], 3),
            fig(s.rmset_10[1], 3),
            fig(s.int[0], 0),
            fig(s.int[1], 0),
            s.diverged,
            s.refused
        );
    }
    margin_table(&mut md, meta, &gs);
    let _ = writeln!(md, "\n## By scenario, frame and noise decade\n");
    let _ = writeln!(
        md,
        "Scenario 1: eq (32), nominal parameters; 2: plus parameter uncertainty; 3: plus a \
         thruster loss, detector and reallocation on. Noise: decade of the position \
         sigma (m).\n"
    );
    let _ = writeln!(
        md,
        "| group | cases | scheme | lowest RMSET | median RMSET | p95 RMSET | median INT | \
         p95 INT | diverged or refused |"
    );
    let _ = writeln!(md, "|---|---:|---|---:|---:|---:|---:|---:|---:|");
    for g in &gs[1..] {
        for s in &g.schemes {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                g.label,
                g.cases,
                s.scheme,
                pct(s.wins, g.cases),
                fig(s.rmset[0], 3),
                fig(s.rmset[1], 3),
                fig(s.int[0], 0),
                fig(s.int[1], 0),
                s.diverged + s.refused
            );
        }
    }
    md
}

/// The table of the default's margins, one row per group that has one.
fn margin_table(md: &mut String, meta: &Meta, gs: &[Group]) {
    if gs.iter().all(|g| g.margin.is_none()) {
        return;
    }
    let _ = writeln!(
        md,
        "\n## {}'s margin\n\nPer case, its RMSET divided by the lowest RMSET of the other \
         schemes (below 1: it is lowest, by that factor; nearest-rank quantiles).\n\n| group | \
         cases | p05 | median | p95 | at most 1 % above the lowest | at most 2 % above | \
         median over t >= 10 s |\n|---|---:|---:|---:|---:|---:|---:|---:|",
        meta.default
    );
    for g in gs {
        if let Some(m) = &g.margin {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                g.label,
                g.cases,
                fig(m.ratio[0], 3),
                fig(m.ratio[1], 3),
                fig(m.ratio[2], 3),
                pct(m.within[0], g.cases),
                pct(m.within[1], g.cases),
                fig(m.ratio_10, 3)
            );
        }
    }
}
