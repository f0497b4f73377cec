//! The optimiser's objective on the training cases (see [`super`]): the other
//! schemes' lowest RMSET per case, computed once, and a candidate's score against it.

use crate::montecarlo::cases::Case;
use crate::montecarlo::run::{Row, Status};
use crate::montecarlo::summary::median_p95;

/// The width of the soft count (a relative RMSET difference): a case lost by 1 %
/// counts 0.73, won by 1 % 0.27, tied 0.5.
pub const WIDTH: f64 = 0.01;

/// A loss counted softly: the logistic function of `ln(r / b) / WIDTH`.
pub fn soft_loss(r: f64, b: f64) -> f64 {
    1.0 / (1.0 + (-(r / b).ln() / WIDTH).exp())
}

/// What `campaign tune` minimises, per training case averaged over the cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Objective {
    /// The soft losses of RMSET from t = 0 and after 10 s against the lowest of the
    /// other schemes' (0 to 2).
    Counts,
    /// Those, plus the soft loss of INT against the base's (0 to 3): a case where the
    /// candidate spends 1 % more thrust than the base counts as a case lost by 1 %.
    CountsInt,
}

/// The lowest RMSET of the other schemes, per training case.
#[derive(Debug, Clone, PartialEq)]
pub struct Training {
    /// Per case, in order: the lowest RMSET from t = 0 and after 10 s of the others'
    /// finished runs (None when none finished).
    lowest: Vec<Option<[f64; 2]>>,
    /// What is minimised.
    objective: Objective,
    /// Per case, the base's INT (N s) when the objective compares against it and the
    /// base finished.
    base_int: Vec<Option<f64>>,
}

/// A candidate's figures on the training cases.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// The objective: the soft count of losses from t = 0 plus after 10 s (plus INT's
    /// against the base's), over the cases (lower is better; a failed run counts 1
    /// for each).
    pub objective: f64,
    /// Cases in which its RMSET from t = 0 is below every other's.
    pub wins: usize,
    /// The same after 10 s.
    pub wins_10: usize,
    /// Cases counted (some other scheme finished).
    pub cases: usize,
    /// Its runs that diverged or were refused.
    pub failed: usize,
    /// Median and p95 RMSET from t = 0 (m s^1/2).
    pub rmset: [f64; 2],
    /// Median and p95 RMSET after 10 s.
    pub rmset_10: [f64; 2],
    /// Median and p95 INT (eq 39, N s).
    pub int: [f64; 2],
}

fn ok(r: &Row) -> Option<[f64; 2]> {
    (r.status == Status::Ok && r.rmset.is_finite() && r.rmset_10.is_finite())
        .then_some([r.rmset, r.rmset_10])
}

impl Training {
    /// From the others' rows of `cases` (any order; matched by case index).
    pub fn new(cases: &[Case], rows: &[Row], objective: Objective) -> Training {
        let lowest = cases
            .iter()
            .map(|c| {
                rows.iter()
                    .filter(|r| r.case == c.index)
                    .filter_map(ok)
                    .reduce(|a, b| [a[0].min(b[0]), a[1].min(b[1])])
            })
            .collect();
        Training {
            lowest,
            objective,
            base_int: Vec::new(),
        }
    }

    /// The base's rows, one per case in order (used by [`Objective::CountsInt`]).
    pub fn set_base(&mut self, rows: &[Row]) {
        if self.objective == Objective::CountsInt {
            let int = |r: &Row| (ok(r).is_some() && r.int > 0.0).then_some(r.int);
            self.base_int = rows.iter().map(int).collect();
        }
    }

    /// The score of a candidate's rows, one per training case, in the cases' order.
    pub fn score(&self, rows: &[Row]) -> Score {
        let mut sum = 0.0;
        let (mut wins, mut wins_10, mut cases, mut failed) = (0, 0, 0, 0);
        for (i, (low, row)) in self.lowest.iter().zip(rows).enumerate() {
            let mine = ok(row);
            if let Some(Some(base)) = self.base_int.get(i) {
                sum += match mine {
                    Some(_) if row.int.is_finite() => soft_loss(row.int, *base),
                    _ => 1.0,
                };
            }
            failed += usize::from(mine.is_none());
            let Some(b) = low else { continue };
            cases += 1;
            match mine {
                Some(r) => {
                    sum += soft_loss(r[0], b[0]) + soft_loss(r[1], b[1]);
                    wins += usize::from(r[0] < b[0]);
                    wins_10 += usize::from(r[1] < b[1]);
                }
                None => sum += 2.0,
            }
        }
        let q = |f: fn(&Row) -> f64| {
            let v: Vec<f64> = rows.iter().map(f).filter(|x| x.is_finite()).collect();
            median_p95(&v)
        };
        Score {
            objective: if cases == 0 {
                f64::INFINITY
            } else {
                sum / cases as f64
            },
            wins,
            wins_10,
            cases,
            failed,
            rmset: q(|r| r.rmset),
            rmset_10: q(|r| r.rmset_10),
            int: q(|r| r.int),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::montecarlo::cases::{FrameKind, generate};

    fn row(case: u64, rmset: f64, rmset_10: f64, status: Status) -> Row {
        Row {
            case,
            scheme: "s".into(),
            scenario: 1,
            frame: FrameKind::Paper,
            noise: "1e-5",
            status,
            rmset,
            rmset_10,
            int: 1.0,
            saturated: 0.0,
        }
    }

    #[test]
    fn the_objective_is_the_soft_count_of_losses_to_the_lowest_other_and_a_failure_loses_both() {
        let cases = [generate(7, 0, 60.0), generate(7, 1, 60.0)];
        let others = [
            row(0, 2.0, 0.2, Status::Ok),
            row(0, 1.0, 0.4, Status::Ok),
            row(0, 0.5, 0.1, Status::Diverged),
            row(1, 3.0, 0.3, Status::Ok),
        ];
        let mut t = Training::new(&cases, &others, Objective::Counts);
        let s = t.score(&[
            row(0, 0.9, 0.2, Status::Ok),
            row(1, f64::NAN, f64::NAN, Status::Refused),
        ]);
        let want = (soft_loss(0.9, 1.0) + 0.5 + 2.0) / 2.0;
        assert!(soft_loss(0.9, 1.0) < 1e-4 && (soft_loss(1.01, 1.0) - 0.73).abs() < 0.01);
        assert!((s.objective - want).abs() < 1e-12, "{} {want}", s.objective);
        assert_eq!((s.wins, s.wins_10, s.cases, s.failed), (1, 0, 2, 1));
        // Against the base's INT: 1.0 and 2.0 N s, the candidate's 1.0 and failed.
        t.objective = Objective::CountsInt;
        let mut base = [row(0, 1.0, 1.0, Status::Ok), row(1, 1.0, 1.0, Status::Ok)];
        base[1].int = 2.0;
        t.set_base(&base);
        let with_int = t.score(&[
            row(0, 0.9, 0.2, Status::Ok),
            row(1, f64::NAN, f64::NAN, Status::Refused),
        ]);
        assert!((with_int.objective - (want + (0.5 + 1.0) / 2.0)).abs() < 1e-12);
    }
}
