//! The results folder of `runner run`: its default place is not shared by two scripts
//! of the same name.

use e2e::fixtures::runner_cmd;
use e2e::scenario::{output_within, LIMIT};

#[test]
fn two_scripts_of_one_name_do_not_share_the_default_folder() {
    let tmp = tempfile::tempdir().unwrap();
    for dir in ["a", "b"] {
        std::fs::create_dir_all(tmp.path().join(dir)).unwrap();
        std::fs::write(
            tmp.path().join(dir).join("s.rhai"),
            format!("report(\"which\", {});\n", if dir == "a" { 1 } else { 2 }),
        )
        .unwrap();
    }
    let run = |script: &str| {
        let mut cmd = runner_cmd();
        cmd.current_dir(tmp.path()).args(["run", script]);
        output_within(&mut cmd, LIMIT)
    };
    assert_eq!(run("a/s.rhai").status.code(), Some(0));
    let again = run("a/s.rhai");
    assert_eq!(
        again.status.code(),
        Some(0),
        "the same script may run again"
    );
    let other = run("b/s.rhai");
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert_eq!(other.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("results/s holds the results of")
            && stderr.contains("a/s.rhai, another script of the same name")
            && stderr.contains("--results"),
        "{stderr}"
    );
    // a's results are untouched.
    let summary = std::fs::read_to_string(tmp.path().join("results/s/summary.json")).unwrap();
    assert!(summary.contains("\"value\": 1"), "{summary}");
}
