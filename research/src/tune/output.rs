//! A tuning run's directory: `evaluations.jsonl` (one evaluation a line, in order),
//! `best.toml` (a controllers file of the best candidate, for `campaign run --also`)
//! and `summary.md` (the seeds, the others, the base against the best).

use std::fmt::Write as _;
use std::path::Path;

use super::space::Space;
use super::{Evaluation, Options, Tuned};
use crate::Error;

/// Evaluations file.
pub const EVALUATIONS: &str = "evaluations.jsonl";
/// The best candidate.
pub const BEST: &str = "best.toml";
/// Summary file.
pub const SUMMARY: &str = "summary.md";

/// One evaluation as a JSON line.
pub fn line(space: &Space, e: &Evaluation) -> String {
    let s = &e.score;
    let factors: serde_json::Map<String, serde_json::Value> = space
        .parameters
        .iter()
        .zip(&e.scales)
        .map(|(p, x)| (p.name.clone(), serde_json::json!(x)))
        .collect();
    serde_json::json!({
        "index": e.index,
        "factors": factors,
        "objective": s.objective,
        "wins": s.wins,
        "wins_10": s.wins_10,
        "cases": s.cases,
        "failed": s.failed,
        "rmset": s.rmset,
        "rmset_10": s.rmset_10,
        "int": s.int,
    })
    .to_string()
}

fn figures(md: &mut String, label: &str, e: &Evaluation) {
    let s = &e.score;
    let _ = writeln!(
        md,
        "| {label} (evaluation {}) | {:.5} | {} | {} | {} | {:.3} / {:.3} | {:.3} / {:.3} | {:.0} / {:.0} |",
        e.index,
        s.objective,
        s.wins,
        s.wins_10,
        s.failed,
        s.rmset[0],
        s.rmset[1],
        s.rmset_10[0],
        s.rmset_10[1],
        s.int[0],
        s.int[1]
    );
}

/// The summary's text.
pub fn summary(space: &Space, opts: &Options, t: &Tuned) -> String {
    let base = &t.evaluations[0];
    let best = &t.evaluations[t.best];
    let mut md = String::new();
    let _ = writeln!(md, "# Tuning {} from {}\n", space.name, space.base);
    let _ = writeln!(
        md,
        "Training: master seed {}, cases 0..{} of {} s (held out: seed {}). \
         {} Nelder-Mead iterations, {} evaluations. Compared against: {}.\n",
        opts.seed,
        opts.cases,
        opts.duration,
        crate::montecarlo::HELD_OUT_SEED,
        t.iterations,
        t.evaluations.len(),
        t.others.join(", ")
    );
    let int = match opts.objective {
        super::objective::Objective::Counts => "INT is reported, not optimised",
        super::objective::Objective::CountsInt => {
            "plus the soft loss of INT against the base's (`--objective counts-int`)"
        }
    };
    let _ = writeln!(
        md,
        "Objective: mean over the cases of the soft loss 1 / (1 + exp(-ln(R / B) / 0.01)) \
         from t = 0 plus after 10 s, R the candidate's RMSET, B the lowest of the others' \
         (a failed run loses both); {int}.\n"
    );
    let _ = writeln!(
        md,
        "| candidate | objective | lowest from t = 0 | after 10 s | failed | median / p95 RMSET | \
         after 10 s | median / p95 INT |\n|---|---|---|---|---|---|---|---|"
    );
    figures(&mut md, "base", base);
    figures(&mut md, "best", best);
    let _ = writeln!(
        md,
        "\n| parameter | what it scales | range | best factor | best values |\n|---|---|---|---|---|"
    );
    for (p, s) in space.parameters.iter().zip(&best.scales) {
        let values: Vec<String> = p.base.iter().map(|b| format!("{:.4}", b * s)).collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} .. {} | {s:.4} | {} |",
            p.name,
            p.description,
            p.scale[0],
            p.scale[1],
            values.join(", ")
        );
    }
    md
}

/// Writes `dir`.
pub fn write(dir: &Path, space: &Space, opts: &Options, t: &Tuned) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let put = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|source| Error::Io {
            path: p.display().to_string(),
            source,
        })
    };
    let mut lines = String::new();
    for e in &t.evaluations {
        lines.push_str(&line(space, e));
        lines.push('\n');
    }
    put(EVALUATIONS, lines)?;
    let head = format!(
        "# {} tuned from {} by `campaign tune` (space {}, training seed {}, {} cases):\n\
         # evaluation {} of {}, objective {:.5}.\n",
        space.name,
        space.base,
        space.file.display(),
        opts.seed,
        opts.cases,
        t.best,
        t.evaluations.len(),
        t.evaluations[t.best].score.objective
    );
    put(BEST, head + &space.file_text(&t.evaluations[t.best].scales))?;
    put(SUMMARY, summary(space, opts, t))
}
