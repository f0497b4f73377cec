//! The optimiser (`campaign tune`) through its command line: it refuses the held-out
//! seed, its base is the scheme it names, and the candidate it writes flies in
//! `campaign run` with the figures it was scored on. Short runs (seconds).

use std::path::{Path, PathBuf};
use std::process::Command;

use research::tune::objective::soft_loss;

const SPACE: &str = "candidates/nreso-tune.toml";

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("tune-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn campaign(args: &[&str], out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_campaign"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn json_lines(p: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn the_held_out_seed_is_refused_as_a_training_seed() {
    let space = Path::new(env!("CARGO_MANIFEST_DIR")).join(SPACE);
    let out = dir("held-out");
    let r = campaign(
        &["tune", "--space", space.to_str().unwrap(), "--seed", "1"],
        &out,
    );
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("held-out seed"), "{err}");
    assert!(!out.exists(), "nothing written");
}

#[test]
fn the_best_candidate_flies_in_a_campaign_as_it_was_scored() {
    let space = Path::new(env!("CARGO_MANIFEST_DIR")).join(SPACE);
    let out = dir("run");
    let common = [
        "--cases",
        "2",
        "--seed",
        "1001",
        "--duration",
        "11",
        "--threads",
        "2",
    ];
    let mut args = vec![
        "tune",
        "--space",
        space.to_str().unwrap(),
        "--iterations",
        "2",
    ];
    args.extend(common);
    let r = campaign(&args, &out);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let evals = json_lines(&out.join("evaluations.jsonl"));
    // The first simplex: the base, then one step along each of the six parameters.
    assert!(evals.len() >= 7, "{}", evals.len());
    let factors = |e: &serde_json::Value| -> Vec<f64> {
        let m = e["factors"].as_object().unwrap();
        m.values().map(|v| v.as_f64().unwrap()).collect()
    };
    assert!(factors(&evals[0]).iter().all(|&f| f == 1.0));
    let objective = |e: &serde_json::Value| e["objective"].as_f64().unwrap();
    let best = evals
        .iter()
        .min_by(|a, b| objective(a).total_cmp(&objective(b)))
        .unwrap();

    // The best candidate beside every scheme, on the same cases.
    let flown = dir("flown");
    let best_file = out.join("best.toml");
    let mut args = vec!["run", "--also", best_file.to_str().unwrap()];
    args.extend(common);
    let r = campaign(&args, &flown);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let rows = json_lines(&flown.join("runs.jsonl"));
    let of = |scheme: &str| -> Vec<[f64; 2]> {
        let v: Vec<[f64; 2]> = rows
            .iter()
            .filter(|r| r["scheme"] == scheme)
            .map(|r| {
                [
                    r["rmset"].as_f64().unwrap(),
                    r["rmset_10"].as_f64().unwrap(),
                ]
            })
            .collect();
        assert_eq!(v.len(), 2, "{scheme}");
        v
    };
    let (tuned, base) = (of("FADSC+NRESO-tuned"), of("FADSC+NRESO"));
    // The schemes the candidate was scored against: every other of the campaign.
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(flown.join("campaign.json")).unwrap())
            .unwrap();
    let others: Vec<Vec<[f64; 2]>> = meta["schemes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .filter(|s| !s.starts_with("FADSC+NRESO"))
        .map(of)
        .collect();
    assert_eq!(others.len(), 7);
    let score = |mine: &[[f64; 2]]| -> f64 {
        let mut sum = 0.0;
        for (i, m) in mine.iter().enumerate() {
            for k in 0..2 {
                let low = others.iter().map(|o| o[i][k]).fold(f64::INFINITY, f64::min);
                sum += soft_loss(m[k], low);
            }
        }
        sum / mine.len() as f64
    };
    // Rows are written to 1e-6, which the soft count (slope up to 25 in ln R) turns into
    // up to about 1e-2 over these short runs.
    for (label, e, mine) in [("base", &evals[0], &base), ("best", best, &tuned)] {
        let (got, want) = (score(mine), objective(e));
        assert!(
            (got - want).abs() < 1e-2,
            "{label}: {got} flown, {want} scored"
        );
        let median = e["rmset"][0].as_f64().unwrap();
        let low = mine[0][0].min(mine[1][0]);
        assert!((median - low).abs() < 2e-6, "{label}: {median} {low}");
    }
}
