//! The optimiser of issue 13 (`campaign tune`): the factors of a space
//! ([`space::Space`]) chosen by Nelder-Mead on training cases of the Monte Carlo
//! campaign, against every other scheme of the controllers file, which run once.
//!
//! The objective ([`objective::Training::score`]) is the two counts made
//! smooth. Per training case, with `R` the candidate's RMSET
//! (eq 40) and `B` the lowest of the other schemes', a loss counts
//! `1 / (1 + exp(-ln(R / B) / 0.01))`: 0.5 at a tie, 0.73 lost by 1 %, 0.27 won by
//! 1 %, about 0 or 1 beyond 5 %. The objective is the mean over the cases of that soft
//! loss from t = 0 plus after 10 s (0 to 2). A wide loss or win weighs no more than a
//! narrow one, as in the count. With [`Objective::CountsInt`] a third soft loss per
//! case compares the candidate's INT (eq 39) with the base's, so a candidate pays for
//! the thrust it adds; with [`Objective::Counts`] INT is reported, not optimised.
//! docs/controller-research.md says which was fixed before which run. The search runs
//! in `ln` of the factors, clamped to their ranges, with a penalty outside so
//! Nelder-Mead comes back in.
//!
//! Nelder-Mead is argmin's. It needs no gradient (each evaluation is a campaign) and is
//! deterministic, so a tuning run is reproduced by its command. The held-out seed of
//! the Monte Carlo ([`crate::montecarlo::HELD_OUT_SEED`]) is refused as a training
//! seed.

pub mod objective;
pub mod output;
pub mod space;

use std::collections::HashMap;
use std::sync::Mutex;

use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;

use crate::Error;
use crate::montecarlo::cases::{self, Case};
use crate::montecarlo::run::{self, Inputs, Row};
use control::ControllerSpec;
use objective::{Objective, Score, Training};
use space::Space;

/// The first simplex's step from the base along each factor: a factor of 1.5 (a step
/// of `ln 1.5` in the search's coordinates).
pub const STEP: f64 = 1.5;

/// What to tune.
#[derive(Debug, Clone)]
pub struct Options {
    /// Training cases.
    pub cases: u64,
    /// Training master seed (never the held-out one).
    pub seed: u64,
    /// Simulated seconds per run.
    pub duration: f64,
    /// Nelder-Mead iterations (each one to `n + 1` evaluations).
    pub iterations: u64,
    /// Worker threads.
    pub threads: usize,
    /// What is minimised.
    pub objective: Objective,
}

/// One evaluation of the objective.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Its index, in the order evaluated (0: the base).
    pub index: usize,
    /// The factors.
    pub scales: Vec<f64>,
    /// The figures on the training cases.
    pub score: Score,
}

/// A finished tuning run.
#[derive(Debug, Clone)]
pub struct Tuned {
    /// The schemes compared against (the controllers file but the base).
    pub others: Vec<String>,
    /// Every evaluation, in order.
    pub evaluations: Vec<Evaluation>,
    /// The index of the lowest objective (the first of equals).
    pub best: usize,
    /// Nelder-Mead iterations run.
    pub iterations: u64,
}

struct Problem<'a> {
    space: &'a Space,
    inputs: &'a Inputs,
    training: &'a Training,
    cases: &'a [Case],
    opts: &'a Options,
    done: &'a Done,
}

impl Problem<'_> {
    fn evaluate(&self, scales: &[f64]) -> Result<f64, Error> {
        if let Some(j) = self.done.lock().expect("not poisoned").1.get(&key(scales)) {
            return Ok(*j);
        }
        let rows = fly(self.space, self.inputs, self.cases, self.opts, scales)?;
        let score = self.training.score(&rows);
        Ok(record(self.done, scales, score))
    }
}

fn key(scales: &[f64]) -> Vec<u64> {
    scales.iter().map(|s| s.to_bits()).collect()
}

/// The candidate `scales`'s rows on the training cases.
fn fly(
    space: &Space,
    inputs: &Inputs,
    cases: &[Case],
    opts: &Options,
    scales: &[f64],
) -> Result<Vec<Row>, Error> {
    let spec = space.spec(scales)?;
    Ok(crate::pool::map_with_bar(
        cases,
        opts.threads,
        "tune: a candidate",
        &|c: &Case| run::run_one(inputs, c, &spec, opts.duration),
    ))
}

type Done = Mutex<(Vec<Evaluation>, HashMap<Vec<u64>, f64>)>;

/// Keeps an evaluation, logs it on stderr and returns its objective.
fn record(done: &Done, scales: &[f64], score: Score) -> f64 {
    let mut done = done.lock().expect("not poisoned");
    let index = done.0.len();
    eprintln!(
        "tune: evaluation {index}: objective {:.5}, lowest in {} / {} (after 10 s) of {}, \
         median INT {:.0}, factors {:?}",
        score.objective, score.wins, score.wins_10, score.cases, score.int[0], scales
    );
    done.1.insert(key(scales), score.objective);
    done.0.push(Evaluation {
        index,
        scales: scales.to_vec(),
        score,
    });
    done.0[index].score.objective
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let mut outside = 0.0;
        let scales: Vec<f64> = z
            .iter()
            .zip(&self.space.parameters)
            .map(|(&zi, p)| {
                let (lo, hi) = (p.scale[0].ln(), p.scale[1].ln());
                let c = zi.clamp(lo, hi);
                outside += (zi - c).abs();
                c.exp()
            })
            .collect();
        let j = self.evaluate(&scales).map_err(argmin::core::Error::new)?;
        Ok(j + outside)
    }
}

/// The training cases of `opts`, refusing the held-out seed.
pub fn training_cases(opts: &Options) -> Result<Vec<Case>, Error> {
    if opts.seed == crate::montecarlo::HELD_OUT_SEED {
        return Err(Error::Variant {
            name: "--seed".into(),
            message: format!(
                "{} is the held-out seed the tuned scheme is judged on; train on another",
                opts.seed
            ),
        });
    }
    if opts.cases == 0 || opts.iterations == 0 {
        return Err(Error::Variant {
            name: "--cases / --iterations".into(),
            message: "at least one of each".into(),
        });
    }
    if !(opts.duration.is_finite() && opts.duration > 10.0 && opts.duration <= 1e4) {
        return Err(Error::Variant {
            name: "--duration".into(),
            message: format!(
                "{} s is not in (10, 1e4]: the objective takes RMSET after 10 s",
                opts.duration
            ),
        });
    }
    Ok(cases::all(opts.seed, opts.cases, opts.duration))
}

/// Runs the others on the training cases, then Nelder-Mead from the base.
pub fn tune(
    space: &Space,
    schemes: &[ControllerSpec],
    inputs: &Inputs,
    opts: &Options,
) -> Result<Tuned, Error> {
    let cases = training_cases(opts)?;
    let others: Vec<&ControllerSpec> = schemes.iter().filter(|s| s.name != space.base).collect();
    if others.is_empty() || others.len() == schemes.len() {
        return Err(Error::MissingController(space.base.clone()));
    }
    let jobs: Vec<(&Case, &ControllerSpec)> = cases
        .iter()
        .flat_map(|c| others.iter().map(move |s| (c, *s)))
        .collect();
    let rows = crate::pool::map_with_bar(
        &jobs,
        opts.threads,
        "tune: the other schemes",
        &|(c, s): &(&Case, &ControllerSpec)| run::run_one(inputs, c, s, opts.duration),
    );
    let mut training = Training::new(&cases, &rows, opts.objective);
    // The base first: evaluation 0, and the INT the objective may compare against.
    let ones = vec![1.0; space.parameters.len()];
    let base = fly(space, inputs, &cases, opts, &ones)?;
    training.set_base(&base);
    let done = Mutex::new((Vec::new(), HashMap::new()));
    record(&done, &ones, training.score(&base));
    let problem = Problem {
        space,
        inputs,
        training: &training,
        cases: &cases,
        opts,
        done: &done,
    };
    let n = space.parameters.len();
    let step = STEP.ln();
    let simplex: Vec<Vec<f64>> = (0..=n)
        .map(|k| {
            (0..n)
                .map(|i| if i + 1 == k { step } else { 0.0 })
                .collect()
        })
        .collect();
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-5)
        .map_err(|e| Error::Variant {
            name: "Nelder-Mead".into(),
            message: e.to_string(),
        })?;
    let result = Executor::new(problem, solver)
        .configure(|s| s.max_iters(opts.iterations))
        .run()
        .map_err(|e| Error::Variant {
            name: "Nelder-Mead".into(),
            message: e.to_string(),
        })?;
    let iterations = result.state.iter;
    let evaluations = done.into_inner().expect("not poisoned").0;
    let best = evaluations
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.score.objective.total_cmp(&b.1.score.objective))
        .map_or(0, |(i, _)| i);
    Ok(Tuned {
        others: others.iter().map(|s| s.name.clone()).collect(),
        evaluations,
        best,
        iterations,
    })
}
