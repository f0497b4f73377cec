//! Progress bars are for terminals (`research::progress`): with stderr on a pipe (a log
//! file, CI) a binary draws no bar and writes no escape code, only its usual summary.

use std::process::Command;

#[test]
fn paper_writes_no_bar_and_no_escape_code_when_stderr_is_a_pipe() {
    let out = std::env::temp_dir().join(format!("paper-progress-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let r = Command::new(env!("CARGO_BIN_EXE_paper"))
        .args(["--duration", "1", "--csv-rate", "0", "--out"])
        .arg(&out)
        // A terminal type that would get a bar: only the pipe may hide it.
        .env("TERM", "xterm-256color")
        .output()
        .expect("run paper");
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    for (name, bytes) in [("stderr", &r.stderr), ("stdout", &r.stdout)] {
        assert!(
            !bytes.contains(&0x1b),
            "escape code on {name}: {:?}",
            String::from_utf8_lossy(bytes)
        );
        assert!(!bytes.contains(&b'\r'), "a redrawn line on {name}");
    }
    // The one-line summary, nothing else.
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("24 simulations of 1 s in "), "{err}");
    assert!(out.join("paper.json").exists());
    let _ = std::fs::remove_dir_all(out);
}
