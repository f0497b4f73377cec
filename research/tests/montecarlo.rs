//! The Monte Carlo campaign's guarantees: shards merged are byte-identical to one
//! unsharded run, results do not depend on the thread count, bad shards are refused,
//! cases are deterministic. Short runs (seconds in all).

use std::path::{Path, PathBuf};

use research::montecarlo::{self, Options, cases, merge, output, run, select, shard::Shard};

const DURATION: f64 = 1.5;

fn opts(cases: u64, shard: Shard, threads: usize) -> Options {
    Options {
        cases,
        seed: 42,
        duration: DURATION,
        shard,
        threads,
        schemes: run::schemes(None).unwrap(),
        default: run::daemon_default(),
    }
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("montecarlo-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn files(d: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn shards_merged_are_byte_identical_to_one_run() {
    let inputs = run::Inputs::embedded().unwrap();
    let n = 7;
    let whole = dir("whole");
    montecarlo::run_campaign(&inputs, &opts(n, Shard::WHOLE, 2), &whole).unwrap();
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let d = dir(&format!("shard{k}"));
            let s = Shard { index: k, count: 3 };
            montecarlo::run_campaign(&inputs, &opts(n, s, 1), &d).unwrap();
            d
        })
        .collect();
    let merged = dir("merged");
    // Any order of the inputs.
    let (meta, _) = merge::merge(
        &merged,
        &[shards[2].clone(), shards[0].clone(), shards[1].clone()],
    )
    .unwrap();
    assert_eq!(meta.shard, "1/1");
    let (a, b) = (files(&whole), files(&merged));
    let names: Vec<&str> = a.iter().map(|f| f.0.as_str()).collect();
    for f in [
        "campaign.json",
        "cases.jsonl",
        "runs.jsonl",
        "summary.md",
        "pareto_campaign.svg",
    ] {
        assert!(names.contains(&f), "{f} missing: {names:?}");
    }
    assert_eq!(names, b.iter().map(|f| f.0.as_str()).collect::<Vec<_>>());
    for (x, y) in a.iter().zip(&b) {
        assert!(x.1 == y.1, "{} differs", x.0);
    }
    let c = output::read(&whole).unwrap();
    assert_eq!(c.rows.len() as u64, n * c.meta.schemes.len() as u64);
    assert_eq!(c.cases.len() as u64, n);

    // A shard missing, or one twice, is refused.
    let e = merge::merge(&dir("partial"), &shards[..2])
        .unwrap_err()
        .to_string();
    assert!(e.contains("in no input"), "{e}");
    let twice = [
        shards[0].clone(),
        shards[0].clone(),
        shards[1].clone(),
        shards[2].clone(),
    ];
    let e = merge::merge(&dir("twice"), &twice).unwrap_err().to_string();
    assert!(e.contains("twice"), "{e}");
}

#[test]
fn a_selection_is_byte_identical_to_a_run_of_the_schemes_kept() {
    let inputs = run::Inputs::embedded().unwrap();
    let all = dir("select-all");
    montecarlo::run_campaign(&inputs, &opts(3, Shard::WHOLE, 2), &all).unwrap();
    let drop = ["FADSC+NRESO".to_string(), "PD".to_string()];
    let mut o = opts(3, Shard::WHOLE, 2);
    o.schemes.retain(|s| !drop.contains(&s.name));
    o.default = "ASTSMC".to_string();
    let kept = dir("select-kept");
    montecarlo::run_campaign(&inputs, &o, &kept).unwrap();
    let selected = dir("select-selected");
    select::select(&selected, &all, &drop, "ASTSMC").unwrap();
    let (a, b) = (files(&kept), files(&selected));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!(x.0 == y.0 && x.1 == y.1, "{} differs", x.0);
    }
    // A default left out, or a scheme the campaign does not have, is refused.
    let e = select::select(&dir("select-bad"), &all, &drop, "PD").unwrap_err();
    assert!(e.to_string().contains("not a scheme kept"), "{e}");
    let e = select::select(&dir("select-bad"), &all, &["NOPE".into()], "PD").unwrap_err();
    assert!(e.to_string().contains("NOPE"), "{e}");
    // Over itself: refused, and the campaign is untouched.
    let before = files(&all);
    let e = select::select(&all, &all, &drop, "ASTSMC").unwrap_err();
    assert!(e.to_string().contains("the campaign read"), "{e}");
    assert!(files(&all) == before);
}

#[test]
fn rows_do_not_depend_on_the_thread_count() {
    let inputs = run::Inputs::embedded().unwrap();
    let one = montecarlo::run_shard(&inputs, &opts(4, Shard::WHOLE, 1));
    let three = montecarlo::run_shard(&inputs, &opts(4, Shard::WHOLE, 3));
    assert_eq!(one, three);
    assert!(
        one.1.iter().all(|l| l.contains("\"status\":\"ok\"")),
        "{:#?}",
        one.1
    );
}

#[test]
fn bad_shards_are_refused() {
    for (text, why) in [
        ("0/3", "K is 0"),
        ("4/3", "K is larger than N"),
        ("1/0", "N is 0"),
        ("x", "no '/'"),
        ("a/3", "K is not a number"),
    ] {
        let e = text.parse::<Shard>().unwrap_err().to_string();
        assert!(e.contains(why) && e.contains(text), "{text}: {e}");
    }
    assert_eq!(
        "2/5".parse::<Shard>().unwrap(),
        Shard { index: 2, count: 5 }
    );
    // And by the binary, before running anything.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_campaign"))
        .args(["run", "--cases", "3", "--out"])
        .arg(dir("refused"))
        .args(["--shard", "4/3"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("K is larger than N"), "{err}");
}

#[test]
fn cases_are_deterministic_and_independent_of_the_count() {
    let a = cases::all(9, 50, 60.0);
    assert_eq!(a, cases::all(9, 50, 60.0));
    assert_eq!(a[..10], cases::all(9, 10, 60.0)[..]);
    assert_eq!(a[37], cases::generate(9, 37, 60.0));
    assert_ne!(a, cases::all(10, 50, 60.0));
    let seeds: std::collections::BTreeSet<u64> = a.iter().map(|c| c.seed).collect();
    assert_eq!(seeds.len(), a.len());
    // A case survives its JSON line (serde_json parses floats to within an ulp; a
    // shard regenerates its cases from the seed, never from the line).
    let line = serde_json::to_string(&a[3]).unwrap();
    let b: cases::Case = serde_json::from_str(&line).unwrap();
    assert_eq!(
        (b.index, b.seed, b.scenario, b.frame),
        (a[3].index, a[3].seed, a[3].scenario, a[3].frame)
    );
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * x.abs().max(1.0);
    assert!(close(b.scale, a[3].scale) && close(b.sigma_position, a[3].sigma_position));
}

#[test]
fn a_default_not_in_the_file_is_refused() {
    let mut o = opts(1, Shard::WHOLE, 1);
    o.default = "NOPE".to_string();
    let e = o.check().unwrap_err().to_string();
    assert!(e.contains("NOPE"), "{e}");
}

#[test]
fn candidates_run_beside_the_baselines_and_a_duplicate_name_is_refused() {
    let candidates = Path::new(env!("CARGO_MANIFEST_DIR")).join("candidates/rate-observer.toml");
    let out = dir("also");
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_campaign"))
        .args([
            "run",
            "--cases",
            "2",
            "--duration",
            "2",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&out)
        .arg("--also")
        .arg(&candidates)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for name in ["| FADSC+FAESO |", "| FADSC+RFAESO |", "| FADSC+RLESO25 |"] {
        assert!(summary.contains(name), "{name}: {summary}");
    }
    // The same file twice: every name of the second is already there.
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_campaign"))
        .args(["run", "--cases", "2", "--out"])
        .arg(dir("also-twice"))
        .arg("--also")
        .arg(&candidates)
        .arg("--also")
        .arg(&candidates)
        .output()
        .unwrap();
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("is already in the controllers file"), "{err}");
}

/// Held-out case 684 (seed 1): T200 frame, thruster 2 loses 99 % at 6.4 s with the
/// thrusters saturated most of the time. The detector first reports "2 or 4"; a loss of
/// thruster 1 fitted just above the threshold a second later is the detector's fault,
/// as after a declared loss (`fdi::guard`): switched off, it left two horizontal
/// thrusters out and the run at RMSET 28.6.
#[test]
fn after_an_ambiguous_loss_another_thruster_is_not_switched_off() {
    let inputs = run::Inputs::embedded().expect("embedded inputs");
    let c = cases::generate(1, 684, 60.0);
    assert_eq!(c.fault.map(|f| f.thruster), Some(1), "{c:?}");
    let spec = run::schemes(None)
        .expect("the embedded schemes")
        .into_iter()
        .find(|s| s.name == "FADSC+NRESO")
        .expect("the default");
    let r = run::fly(&inputs.scenario(&c), &inputs, &c, &spec, 60.0, 0).expect("run");
    let d = &r.fdi.expect("the detector ran").diagnoses;
    let losses: Vec<_> = d
        .iter()
        .filter(|d| matches!(d.kind, control::fdi::Kind::Dead | control::fdi::Kind::Fault))
        .collect();
    assert!(!losses.is_empty(), "{d:?}");
    assert!(losses.iter().all(|d| d.thrusters == 1 << 1), "{d:?}");
}
