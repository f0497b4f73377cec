//! The `paper` binary: deterministic, the JSON shape the issue asks for, clear errors.

use std::path::Path;
use std::process::Command;

fn paper(out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_paper"))
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("run paper")
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("paper-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn repeated_runs_are_byte_identical_and_have_the_documented_shape() {
    let (a, b) = (tmpdir("a"), tmpdir("b"));
    let ra = paper(&a, &["--seed", "7", "--plots"]);
    assert!(
        ra.status.success(),
        "{}",
        String::from_utf8_lossy(&ra.stderr)
    );
    let rb = paper(&b, &["--seed", "7", "--threads", "1"]);
    assert!(
        rb.status.success(),
        "{}",
        String::from_utf8_lossy(&rb.stderr)
    );
    let ja = std::fs::read(a.join("paper.json")).unwrap();
    assert_eq!(
        ja,
        std::fs::read(b.join("paper.json")).unwrap(),
        "paper.json differs"
    );
    for entry in std::fs::read_dir(a.join("runs")).unwrap() {
        let p = entry.unwrap().path();
        let other = b.join("runs").join(p.file_name().unwrap());
        assert_eq!(
            std::fs::read(&p).unwrap(),
            std::fs::read(other).unwrap(),
            "{p:?}"
        );
    }

    let v: serde_json::Value = serde_json::from_slice(&ja).unwrap();
    assert_eq!(v["seed"], 7);
    assert_eq!(v["duration_s"], 100.0);
    let obs = v["observers"].as_array().unwrap();
    assert_eq!(obs.len(), 6);
    for scale in [50, 300] {
        for name in ["FxLESO", "FxHESO", "FAESO"] {
            let row = obs
                .iter()
                .find(|r| r["scale"] == scale && r["observer"] == name)
                .unwrap_or_else(|| panic!("{name} at {scale} missing"));
            assert!(row["rmseo"].as_f64().unwrap() > 0.0);
        }
    }
    let ctl = v["controllers"].as_array().unwrap();
    assert_eq!(ctl.len(), 18);
    for n in 1..=3 {
        for name in [
            "FADSC+FAESO",
            "DSC+ESO",
            "STSMC",
            "ASTSMC",
            "PD",
            "FADSC+NRESO",
        ] {
            let row = ctl
                .iter()
                .find(|r| r["scenario"] == n && r["controller"] == name)
                .unwrap_or_else(|| panic!("{name} in {n} missing"));
            assert!(row["rmset"].as_f64().unwrap() > 0.0);
            assert!(row["int"].as_f64().unwrap() > 0.0);
        }
    }
    assert_eq!(v["claims"].as_array().unwrap().len(), 6);
    assert_eq!(std::fs::read_dir(a.join("runs")).unwrap().count(), 24);
    assert!(a.join("figures/fig06_observers_rmseo.svg").exists());
    assert!(a.join("figures/fig18_s3_disturbance.svg").exists());

    // A different seed changes the noise, hence the figures.
    let c = tmpdir("c");
    assert!(
        paper(&c, &["--seed", "8", "--csv-rate", "0"])
            .status
            .success()
    );
    assert_ne!(ja, std::fs::read(c.join("paper.json")).unwrap());
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn bad_arguments_and_config_give_clear_errors() {
    let d = tmpdir("bad");
    let r = paper(&d, &["--duration", "0"]);
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("--duration"));

    // A controllers file with an out-of-range gain names the entry and the field.
    std::fs::create_dir_all(&d).unwrap();
    let bad = d.join("controllers.toml");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/controllers.toml"),
    )
    .unwrap()
    .replacen("bandwidth = 5.0", "bandwidth = -5.0", 1);
    std::fs::write(&bad, text).unwrap();
    let r = paper(&d.join("out"), &["--controllers", bad.to_str().unwrap()]);
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("controller[1].observer.bandwidth"), "{err}");
    assert!(err.contains("controllers.toml"), "{err}");
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn candidates_run_beside_the_paper_and_a_duplicate_name_is_refused() {
    let out = tmpdir("also");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("candidates/rate-observer.toml");
    let r = paper(
        &out,
        &[
            "--also",
            file.to_str().unwrap(),
            "--duration",
            "5",
            "--csv-rate",
            "0",
        ],
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("paper.json")).unwrap()).unwrap();
    let rows = v["controllers"].as_array().unwrap();
    assert_eq!(
        rows.len(),
        3 * 9,
        "the paper's five, FADSC+NRESO and three candidates, S1-S3"
    );
    let tables = std::fs::read_to_string(out.join("tables.md")).unwrap();
    assert!(tables.contains("| FADSC+RLESO25 |"), "{tables}");
    assert!(tables.contains("Below PD: other schemes"));

    let dup = tmpdir("dup");
    let text = "[[controller]]\nname = \"PD\"\nobserver = { kind = \"leso\", bandwidth = 5.0 }\n\
                law = { kind = \"pd\", kp = [1.0, 1.0, 1.0, 1.0], kd = [1.0, 1.0, 1.0, 1.0] }\n";
    std::fs::create_dir_all(&dup).unwrap();
    let path = dup.join("dup.toml");
    std::fs::write(&path, text).unwrap();
    let r = paper(&dup.join("out"), &["--also", path.to_str().unwrap()]);
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("\"PD\" is already in the controllers file"),
        "{err}"
    );
}
