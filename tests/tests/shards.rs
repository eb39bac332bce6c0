//! Shards, merge and resume through the `runner` binary. The Fig. 17 sweep run whole, and in
//! 3 shards merged, gives the same bytes in every result file and the same exit code. Each
//! shard's index comes from a different source: the flag, a Slurm job array's environment, a
//! Kubernetes Indexed Job's. A shard killed mid-sweep and resumed ends with the same result.
//! `runner test` shards merge into the same JUnit XML.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use e2e::run_python_file;
use e2e::shards::{assert_same_results, fig17, merge, run, runner, FIG17};

/// The points of sweep fig17_power with a whole record in `dir`.
fn records(dir: &std::path::Path) -> usize {
    e2e::shards::records(dir, "fig17_power").len()
}

#[test]
fn fig17_in_three_shards_merges_to_the_whole_run() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let (code, text) = fig17(&whole, &[]);
    assert_eq!(code, Some(0), "{text}");
    let shards: Vec<PathBuf> = (0..3).map(|k| tmp.path().join(format!("s{k}"))).collect();
    // Shard 0 by the flag, 1 from a Slurm array task (--array=4-6: ids start at 4),
    // 2 from a Kubernetes Indexed Job.
    let mut sources = Vec::new();
    for (k, dir) in shards.iter().enumerate() {
        let mut cmd = runner(&["run", FIG17, "--results"]);
        cmd.arg(dir);
        match k {
            0 => {
                cmd.args(["--shard", "0/3"]);
            }
            1 => {
                cmd.env("SLURM_ARRAY_TASK_ID", "5")
                    .env("SLURM_ARRAY_TASK_MIN", "4")
                    .env("SLURM_ARRAY_TASK_COUNT", "3");
            }
            _ => {
                cmd.env("JOB_COMPLETION_INDEX", "2")
                    .args(["--shard-count", "3"]);
            }
        }
        let (code, text) = run(cmd);
        assert_eq!(code, Some(0), "{text}");
        // 80 points: shards of 27, 27 and 26 (i mod 3).
        let part = [27, 27, 26][k];
        assert!(
            text.contains(&format!(
                "shard {k}/3: sweep fig17_power: {part} of 80 points; the rest of the script runs at `runner merge`"
            )),
            "{text}"
        );
        assert_eq!(records(dir), part);
        assert!(
            !dir.join("summary.json").exists(),
            "a shard writes no summary"
        );
        sources.push(text.lines().next().unwrap_or_default().to_string());
    }
    assert_eq!(sources[0], "shard 0/3 (--shard 0/3)");
    assert_eq!(
        sources[1],
        "shard 1/3 (Slurm job array: SLURM_ARRAY_TASK_ID=5 - SLURM_ARRAY_TASK_MIN=4, SLURM_ARRAY_TASK_COUNT=3)"
    );
    assert_eq!(
        sources[2],
        "shard 2/3 (Kubernetes Indexed Job: JOB_COMPLETION_INDEX=2, --shard-count 3)"
    );
    let merged = tmp.path().join("merged");
    let (merged_code, merged_text) = merge(&shards, &merged);
    assert_eq!(merged_code, code, "{merged_text}");
    assert!(
        merged_text.contains("80 of 80 points from earlier records, 0 computed"),
        "{merged_text}"
    );
    // summary.json, the CSV, the SVG and PNG plots, the results folder's marker and
    // the 80 records.
    let n = assert_same_results(&whole, &merged);
    assert_eq!(n, 5 + 80, "files and records compared");
    // A missing shard, a shard given twice: refused, naming it.
    let (code, text) = merge(&shards[..2], &tmp.path().join("m2"));
    assert_eq!(code, Some(2));
    assert!(text.contains("missing: 2/3"), "{text}");
    let (code, text) = merge(
        &[shards[0].clone(), shards[0].clone(), shards[1].clone()],
        &tmp.path().join("m3"),
    );
    assert_eq!(code, Some(2));
    assert!(text.contains("shard 0/3 is given twice"), "{text}");
}

/// A sweep whose points last: the whole Fig. 17 shard finishes within the journal's
/// first write, before it could be killed in its middle.
const ENGINE_SWEEP: &str = r#"
let sys = system();
sys.add("e", "Engine");
sys.stop_time = 20.0;
let pts = sample(#{ P_emax: uniform(40e3, 80e3), e_n: uniform(0.1, 0.75) }, 3000, 7);
let rows = sweep("engine", pts, |p| #{ n: sys.run(#{ P_emax: p.P_emax, e_n: p.e_n }).final("n") });
report("mean_n", column(rows, "n").reduce(|s, x| s + x, 0.0) / rows.len());
"#;

/// Shard 1/3 killed (SIGKILL to its process group) while its sweep runs, then started
/// again with --resume: it computes only the points without a record, and the merge
/// equals the whole run.
#[test]
fn a_killed_shard_resumes_to_the_same_result() {
    let tmp = tempfile::tempdir().unwrap();
    let script = tmp.path().join("engine.rhai");
    std::fs::write(&script, ENGINE_SWEEP).unwrap();
    let script = script.to_str().unwrap();
    let sweep = |results: &std::path::Path, args: &[&str]| {
        let mut cmd = runner(&["run", script, "--results"]);
        cmd.arg(results).args(args);
        run(cmd)
    };
    let records = |dir: &std::path::Path| e2e::shards::records(dir, "engine").len();
    let whole = tmp.path().join("whole");
    let (code, text) = sweep(&whole, &[]);
    assert_eq!(code, Some(0), "{text}");
    let shards: Vec<PathBuf> = (0..3).map(|k| tmp.path().join(format!("s{k}"))).collect();
    for k in [0, 2] {
        let (code, text) = sweep(&shards[k], &["--shard", &format!("{k}/3")]);
        assert_eq!(code, Some(0), "{text}");
    }
    // One thread, so that the shard's 1000 points take long enough to stop it in the middle.
    let mut cmd = runner(&[
        "run",
        script,
        "--shard",
        "1/3",
        "--threads",
        "1",
        "--results",
    ]);
    cmd.arg(&shards[1]);
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    let mut child = cmd
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while records(&shards[1]) < 5 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the shard ended before it was killed"
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no records appear"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    let killed = Command::new("kill")
        .args(["-KILL", "--", &format!("-{}", child.id())])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&status),
        Some(9)
    );
    let kept = records(&shards[1]);
    assert!((5..1000).contains(&kept), "{kept} records when killed");
    let (code, text) = sweep(&shards[1], &["--shard", "1/3", "--resume"]);
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains(&format!(
            "sweep engine: {kept} of 3000 points from earlier records, {} computed",
            1000 - kept
        )),
        "{text}"
    );
    let merged = tmp.path().join("merged");
    let (code, text) = merge(&shards, &merged);
    assert_eq!(code, Some(0), "{text}");
    assert_same_results(&whole, &merged);
}

/// `runner test DIR --results <tmp>/<results> --junit <tmp>/<results>.xml` with
/// `extra`: its exit code and output.
fn suite_test(
    dir: &std::path::Path,
    tmp: &std::path::Path,
    results: &str,
    extra: &[&str],
) -> (Option<i32>, String) {
    let mut cmd = runner(&["test"]);
    cmd.arg(dir)
        .arg("--results")
        .arg(tmp.join(results))
        .arg("--junit")
        .arg(tmp.join(format!("{results}.xml")))
        .args(extra);
    run(cmd)
}

/// `runner test` in 3 shards (file i in shard i mod 3) merges into the summary table,
/// JUnit XML and exit code of the suite run on one machine.
#[test]
fn test_shards_merge_to_the_whole_suite() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("suite");
    let scripts = [
        ("a.rhai", "check(\"one\", 1 + 1 == 2); report(\"x\", 1.5, \"m\");"),
        ("b/c.rhai", "check(\"two <&>\", 1 + 1 == 3);"),
        ("b/d.rhai", "let rows = sweep(\"s\", grid(#{ k: [1, 2, 3] }), |p| #{ y: p.k * 2 }); check(\"doubled\", column(rows, \"y\") == [2, 4, 6]);"),
        ("e.rhai", "report(\"none\", ());"),
        // A name whose order as a file differs from its order as a name: "a-b.rhai"
        // before "a.rhai" ('-' < '.'), "a" before "a-b".
        ("a-b.rhai", "check(\"fine\", true);"),
    ];
    for (name, text) in scripts {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let test = |results: &str, extra: &[&str]| suite_test(&dir, tmp.path(), results, extra);
    let (whole_code, whole_text) = test("whole", &[]);
    assert_eq!(whole_code, Some(1), "{whole_text}");
    let mut shards = Vec::new();
    for k in 0..3 {
        let (_, text) = test(&format!("s{k}"), &["--shard", &format!("{k}/3")]);
        // Files sorted: a-b, a, b/c, b/d, e; shard k has files k and k + 3.
        let n = [2, 2, 1][k];
        assert!(text.contains(&format!("{n} scenarios")), "{text}");
        shards.push(tmp.path().join(format!("s{k}")));
    }
    let mut cmd = runner(&["merge"]);
    cmd.args(&shards)
        .arg("--results")
        .arg(tmp.path().join("merged"))
        .arg("--junit")
        .arg(tmp.path().join("merged.xml"));
    let (code, text) = run(cmd);
    assert_eq!(code, whole_code, "{text}");
    let xml = |f: &str| std::fs::read_to_string(tmp.path().join(f)).unwrap();
    assert_eq!(xml("whole.xml"), xml("merged.xml"));
    // The table is the same but for the time column.
    let table = |t: &str| -> Vec<String> {
        t.lines()
            .take_while(|l| !l.starts_with("JUnit"))
            .map(|l| {
                let mut words: Vec<&str> = l.split_whitespace().collect();
                if words.len() == 7 && words[6].parse::<f64>().is_ok() {
                    words.pop();
                }
                words.join(" ")
            })
            .filter(|l| !l.starts_with("results in") && !l.starts_with('/'))
            .collect()
    };
    assert_eq!(table(&whole_text), table(&text), "{whole_text}\n{text}");
    assert!(
        text.contains("5 scenarios, 3 passed, 2 failed: FAIL"),
        "{text}"
    );
    let checked = run_python_file(
        "junit_check.py",
        &[tmp.path().join("merged.xml").to_str().unwrap()],
    );
    assert!(checked.contains("suites=5 "), "{checked}");
    // A scenario beside a folder of its name would share its results folder.
    std::fs::write(dir.join("b.rhai"), "check(\"b\", true);").unwrap();
    let (code, text) = test("clash", &[]);
    assert_eq!(code, Some(2), "{text}");
    assert!(
        text.contains(
            "b.rhai: its results folder would be that of the scenarios in the folder b/ beside it"
        ),
        "{text}"
    );
    std::fs::remove_file(dir.join("b.rhai")).unwrap();
    // A scenario added after the shards ran is in none of them: the merge says so.
    std::fs::write(dir.join("g.rhai"), "check(\"late\", true);").unwrap();
    let (code, text) = merge(&shards, &tmp.path().join("merged2"));
    assert_eq!(code, Some(2), "{text}");
    assert!(
        text.contains("in no shard: [\"g\"]") && text.contains("run the shards again"),
        "{text}"
    );
}

/// A script of two sweeps in 2 shards. The shards stop at the first; the merge completes it
/// and stops at the second (exit 0, saying what to do). Shards of the merged folder with
/// --resume compute only their part of the second; their merge equals the whole run. A
/// shard's folder that lost a record is refused by the merge. Test shards compare with the
/// references as the whole run does, and their merge does as they did. That is compared
/// (the same baseline column and JUnit XML as the whole run), or not compared where they ran
/// with --no-baseline. Shards that did differently are refused.
#[test]
fn test_shards_merge_to_the_whole_comparison() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("suite");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, x) in [("a.rhai", 1.5), ("b.rhai", 2.5)] {
        let text = format!("check(\"fine\", true); report(\"x\", {x});");
        std::fs::write(dir.join(name), text).unwrap();
    }
    let test = |results: &str, extra: &[&str]| suite_test(&dir, tmp.path(), results, extra);
    let (code, text) = test("blessed", &["--bless"]);
    assert_eq!(code, Some(0), "{text}");
    let (code, whole) = test("whole", &[]);
    assert_eq!(code, Some(0), "{whole}");
    assert!(
        whole.contains("baseline: compared with the references in"),
        "{whole}"
    );
    let shards = |prefix: &str, extra: &[&str]| -> Vec<PathBuf> {
        (0..2)
            .map(|k| {
                let name = format!("{prefix}{k}");
                let shard = format!("{k}/2");
                let args: Vec<&str> = ["--shard", shard.as_str()]
                    .into_iter()
                    .chain(extra.iter().copied())
                    .collect();
                let (code, text) = test(&name, &args);
                assert_eq!(code, Some(0), "{text}");
                tmp.path().join(name)
            })
            .collect()
    };
    let merged = |dirs: &[PathBuf], name: &str| {
        let mut cmd = runner(&["merge"]);
        cmd.args(dirs)
            .arg("--results")
            .arg(tmp.path().join(name))
            .arg("--junit")
            .arg(tmp.path().join(format!("{name}.xml")));
        run(cmd)
    };
    let compared = shards("c", &[]);
    let (code, text) = merged(&compared, "merged");
    assert_eq!(code, Some(0), "{text}");
    let xml = |f: &str| std::fs::read_to_string(tmp.path().join(f)).unwrap();
    assert_eq!(xml("whole.xml"), xml("merged.xml"));
    assert!(xml("merged.xml").contains("name=\"baseline\""));
    let plain = shards("p", &["--no-baseline"]);
    let (code, text) = merged(&plain, "merged-plain");
    assert_eq!(code, Some(0), "{text}");
    assert!(
        !xml("merged-plain.xml").contains("name=\"baseline\""),
        "{text}"
    );
    let (code, text) = merged(&[compared[0].clone(), plain[1].clone()], "mixed");
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("baselines"), "{text}");
}

#[test]
fn two_stage_scripts_merge_stage_by_stage() {
    let tmp = tempfile::tempdir().unwrap();
    let script = tmp.path().join("two.rhai");
    std::fs::write(
        &script,
        "let a = sweep(\"a\", grid(#{ k: [1, 2, 3, 4, 5] }), |p| #{ y: p.k * p.k });\n\
         let top = column(a, \"y\").reduce(|m, y| if m == () || y > m { y } else { m });\n\
         let b = sweep(\"b\", grid(#{ j: [1, 2, 3] }), |p| #{ z: p.j + top });\n\
         report(\"sum_b\", column(b, \"z\").reduce(|s, z| if s == () { z } else { s + z }), \"1\");\n\
         check(\"b after a\", column(b, \"z\") == [26, 27, 28]);\n",
    )
    .unwrap();
    let s = script.to_str().unwrap();
    let go = |args: &[&str]| run(runner(&[&["run", s][..], args].concat()));
    let path = |n: &str| tmp.path().join(n);
    let p = |n: &str| path(n).to_str().unwrap().to_string();
    let (whole_code, text) = go(&["--results", &p("whole")]);
    assert_eq!(whole_code, Some(0), "{text}");
    for k in 0..2 {
        let (code, text) = go(&[
            "--shard",
            &format!("{k}/2"),
            "--results",
            &p(&format!("s{k}")),
        ]);
        assert_eq!(code, Some(0), "{text}");
        assert!(
            text.contains(&format!("shard {k}/2: sweep a: {} of 5 points", [3, 2][k])),
            "{text}"
        );
    }
    // A shard resumed with another count (a Slurm task resubmitted on its own is
    // shard 0/1) is refused: it would compute the whole sweep into shard 0/2's folder.
    assert!(Command::new("cp")
        .args(["-a", &p("s0"), &p("s0-again")])
        .status()
        .unwrap()
        .success());
    let (code, text) = go(&["--shard", "0/1", "--resume", "--results", &p("s0-again")]);
    assert_eq!(code, Some(2), "{text}");
    assert!(
        text.contains("holds the results of shard 0/2, and this run is shard 0/1 (--shard 0/1)"),
        "{text}"
    );
    let (code, text) = merge(&[path("s0"), path("s1")], &path("m1"));
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains("merge: sweep b: 0 of 3 points; no shard has computed it yet"),
        "{text}"
    );
    for k in 0..2 {
        let stage2 = p(&format!("t{k}"));
        assert!(Command::new("cp")
            .args(["-a", &p("m1"), &stage2])
            .status()
            .unwrap()
            .success());
        let (code, text) = go(&[
            "--shard",
            &format!("{k}/2"),
            "--resume",
            "--results",
            &stage2,
        ]);
        assert_eq!(code, Some(0), "{text}");
        assert!(
            text.contains("sweep a: 5 of 5 points from earlier records, 0 computed"),
            "{text}"
        );
        assert!(
            text.contains(&format!("shard {k}/2: sweep b: {} of 3 points", [2, 1][k])),
            "{text}"
        );
    }
    let (code, text) = merge(&[path("t0"), path("t1")], &path("m2"));
    assert_eq!(code, whole_code, "{text}");
    assert_same_results(&path("whole"), &path("m2"));
    // The merged folder may not hold a shard: preparing it would empty the shard.
    let (code, text) = merge(&[path("t0"), path("t1")], tmp.path());
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("is, or holds, one of the shards'"), "{text}");
    // The script edited after the shards ran (a comment is enough): no record is
    // this script's, at either stage, and the merge says so instead of passing.
    let text_now = std::fs::read_to_string(&script).unwrap();
    std::fs::write(&script, format!("{text_now}// edited\n")).unwrap();
    for (a, b) in [("s0", "s1"), ("t0", "t1")] {
        let (code, text) = merge(&[path(a), path(b)], &path("m-edited"));
        assert_eq!(code, Some(2), "{text}");
        assert!(
            text.contains("merge: sweep a: none of the shards' records of its 5 points was made by this script as it is now")
                && text.contains("has changed since the shards ran"),
            "{text}"
        );
    }
    std::fs::write(&script, text_now).unwrap();
    // A record lost from a shard: the merge names the point and stops with an error.
    let journals = dsl::journal::journals(&path("t1").join("sweeps/b")).unwrap();
    for journal in journals {
        let text = std::fs::read_to_string(&journal).unwrap();
        let kept: String = text
            .split_inclusive('\n')
            .filter(|l| !l.starts_with("{\"index\":1,"))
            .collect();
        std::fs::write(&journal, kept).unwrap();
    }
    let (code, text) = merge(&[path("t0"), path("t1")], &path("m3"));
    assert_eq!(code, Some(2), "{text}");
    assert!(
        text.contains("merge: sweep b: the shards' results have records of 2 of 3 points; missing (or made by another script): point 1"),
        "{text}"
    );
}

/// A script of two sweeps that do not depend on each other, in 2 shards (the reported "merge
/// keeps only the first sweep"). Each shard stops after its part of the first sweep: a shard
/// cannot know whether the rest of the script needs that sweep's rows. The merge completes
/// the first sweep and stops at the second, saying so with exit 0 and no summary. The second
/// stage (shards of the merged folder with --resume, merged) equals the whole run, byte for
/// byte. `--shard 2/2` is refused: K counts from 0.
#[test]
fn two_independent_sweeps_merge_in_two_stages() {
    let tmp = tempfile::tempdir().unwrap();
    let script = tmp.path().join("two.rhai");
    std::fs::write(
        &script,
        "let a = sweep(\"a\", grid(#{ k: [1, 2, 3, 4, 5] }), |p| #{ y: p.k * p.k });\n\
         let b = sweep(\"b\", grid(#{ j: [1, 2, 3] }), |p| #{ z: p.j + 10 });\n\
         report(\"sum_a\", column(a, \"y\").reduce(|s, y| s + y, 0), \"1\");\n\
         report(\"sum_b\", column(b, \"z\").reduce(|s, z| s + z, 0), \"1\");\n\
         check(\"both sweeps\", a.len() == 5 && b.len() == 3);\n",
    )
    .unwrap();
    let s = script.to_str().unwrap();
    let go = |args: &[&str]| run(runner(&[&["run", s][..], args].concat()));
    let path = |n: &str| tmp.path().join(n);
    let p = |n: &str| path(n).to_str().unwrap().to_string();
    let (code, text) = go(&["--results", &p("whole")]);
    assert_eq!(code, Some(0), "{text}");
    let (code, text) = go(&["--shard", "2/2", "--results", &p("s2")]);
    assert_eq!(code, Some(2), "{text}");
    assert!(
        text.contains("the shard index 2 is not below the count 2"),
        "{text}"
    );
    for k in 0..2 {
        let (code, text) = go(&[
            "--shard",
            &format!("{k}/2"),
            "--results",
            &p(&format!("s{k}")),
        ]);
        assert_eq!(code, Some(0), "{text}");
        assert!(
            text.contains(&format!("shard {k}/2: sweep a: {} of 5 points", [3, 2][k])),
            "{text}"
        );
    }
    let (code, text) = merge(&[path("s0"), path("s1")], &path("m1"));
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains("merge: sweep b: 0 of 3 points; no shard has computed it yet"),
        "{text}"
    );
    assert!(!path("m1").join("summary.json").exists());
    assert_eq!(e2e::shards::records(&path("m1"), "a").len(), 5);
    for k in 0..2 {
        let stage2 = p(&format!("t{k}"));
        assert!(Command::new("cp")
            .args(["-a", &p("m1"), &stage2])
            .status()
            .unwrap()
            .success());
        let (code, text) = go(&[
            "--shard",
            &format!("{k}/2"),
            "--resume",
            "--results",
            &stage2,
        ]);
        assert_eq!(code, Some(0), "{text}");
        assert!(
            text.contains(&format!("shard {k}/2: sweep b: {} of 3 points", [2, 1][k])),
            "{text}"
        );
    }
    let (code, text) = merge(&[path("t0"), path("t1")], &path("m2"));
    assert_eq!(code, Some(0), "{text}");
    // summary.json, a.csv, b.csv, the marker, and the 5 + 3 records.
    assert_eq!(assert_same_results(&path("whole"), &path("m2")), 4 + 8);
}
