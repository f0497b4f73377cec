//! By how much the default scheme wins or loses, case by case: its RMSET divided by
//! the lowest RMSET of the other schemes. The count of cases where it is lowest says
//! only who comes first. On the saturated T200 frame every scheme climbs the first 2 m
//! at full vertical thrust, so the leading schemes finish within a few per cent of
//! each other, and the ratio's quantiles show how close the count's verdicts are.

use super::meta::{Meta, Record};
use crate::campaign::quantile;

/// The default's ratios over a group of cases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margin {
    /// p05, median and p95 of its RMSET over the lowest other one, from t = 0.
    pub ratio: [f64; 3],
    /// The median of the same ratio over t >= 10 s.
    pub ratio_10: f64,
    /// Cases where the ratio is at most 1.01 and at most 1.02.
    pub within: [usize; 2],
}

/// Per case, `f` of the default (row `d`) over the lowest `f` of the other rows; a
/// case where both are infinite is left out.
fn ratios(cases: &[&Vec<&Record>], d: usize, f: fn(&Record) -> f64) -> Vec<f64> {
    cases
        .iter()
        .filter_map(|c| {
            let best = c
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != d)
                .map(|(_, r)| f(r))
                .fold(f64::INFINITY, f64::min);
            let r = f(c[d]) / best;
            (!r.is_nan()).then_some(r)
        })
        .collect()
}

/// The default's margin on `cases` (complete cases, rows in scheme order); `None`
/// without cases, or when the default is not one of at least two schemes.
pub fn margin(meta: &Meta, cases: &[&Vec<&Record>]) -> Option<Margin> {
    let d = meta.scheme_index(&meta.default)?;
    if meta.schemes.len() < 2 || cases.is_empty() {
        return None;
    }
    let r = ratios(cases, d, Record::rmset);
    let q = |p| quantile(&r, p).unwrap_or(f64::NAN);
    Some(Margin {
        ratio: [q(0.05), q(0.5), q(0.95)],
        ratio_10: quantile(&ratios(cases, d, Record::rmset_10), 0.5).unwrap_or(f64::NAN),
        within: [1.01, 1.02].map(|l| r.iter().filter(|&&x| x <= l).count()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(case: u64, scheme: &str, rmset: Option<f64>) -> Record {
        Record {
            case,
            scheme: scheme.into(),
            scenario: 1,
            frame: "paper".into(),
            noise: "1e-5".into(),
            status: if rmset.is_some() { "ok" } else { "refused" }.into(),
            rmset,
            rmset_10: rmset.map(|r| r / 10.0),
            int: Some(1.0),
            saturated: Some(0.0),
        }
    }

    #[test]
    fn the_ratio_is_to_the_lowest_of_the_other_schemes() {
        let meta = Meta {
            format: 1,
            seed: 1,
            cases: 3,
            duration: 60.0,
            schemes: vec!["A".into(), "D".into(), "B".into()],
            default: "D".into(),
            shard: "1/1".into(),
        };
        // Case 0: D wins by 2 %; case 1: D 1.5 % above B; case 2: every run refused.
        let rows = [
            [
                row(0, "A", Some(2.0)),
                row(0, "D", Some(0.98)),
                row(0, "B", Some(1.0)),
            ],
            [
                row(1, "A", Some(1.0)),
                row(1, "D", Some(1.015)),
                row(1, "B", Some(3.0)),
            ],
            [row(2, "A", None), row(2, "D", None), row(2, "B", None)],
        ];
        let cases: Vec<Vec<&Record>> = rows.iter().map(|c| c.iter().collect()).collect();
        let refs: Vec<&Vec<&Record>> = cases.iter().collect();
        let m = margin(&meta, &refs).expect("a margin");
        assert!((m.ratio[0] - 0.98).abs() < 1e-12, "{m:?}");
        assert!((m.ratio[2] - 1.015).abs() < 1e-12, "{m:?}");
        assert_eq!(m.within, [1, 2]);
        let alone = Meta {
            schemes: vec!["D".into()],
            ..meta.clone()
        };
        assert!(margin(&alone, &refs[..1]).is_none());
    }
}
