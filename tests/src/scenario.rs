//! Running scenario scripts through the `runner` binary: a script (a file, or text
//! written into a fresh folder), its exit status and output, and its `summary.json`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

use crate::fixtures::runner_cmd;
use crate::workspace_root;

/// A finished `runner run`.
pub struct Ran {
    pub output: Output,
    /// stdout then stderr.
    pub text: String,
    pub results: PathBuf,
    pub summary: Value,
    /// Holds the folder of a script written by [`run_text`].
    pub dir: Option<tempfile::TempDir>,
}

impl Ran {
    pub fn code(&self) -> Option<i32> {
        self.output.status.code()
    }

    /// A reported figure's value; panics (with the output) if it is missing.
    pub fn figure(&self, name: &str) -> f64 {
        self.summary["figures"]
            .as_array()
            .and_then(|fs| fs.iter().find(|f| f["name"] == name))
            .and_then(|f| f["value"].as_f64())
            .unwrap_or_else(|| panic!("no figure {name}:\n{}", self.text))
    }

    /// The script's error message (from summary.json), or "".
    pub fn error(&self) -> String {
        self.summary["error"]
            .as_str()
            .unwrap_or_default()
            .to_string()
    }

    pub fn verdict(&self) -> String {
        self.summary["verdict"]
            .as_str()
            .unwrap_or_default()
            .to_string()
    }
}

/// Runs `cmd`, killing it (and failing the test) if it has not ended after `limit`:
/// a script that hangs must not hang the test suite. Its output is read as it
/// comes, so a command that prints more than a pipe holds does not stall.
pub fn output_within(cmd: &mut Command, limit: Duration) -> Output {
    use std::io::Read;
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    let drain = |pipe: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_end(&mut bytes);
            }
            bytes
        })
    };
    let stdout = drain(
        child
            .stdout
            .take()
            .map(|p| Box::new(p) as Box<dyn Read + Send>),
    );
    let stderr = drain(
        child
            .stderr
            .take()
            .map(|p| Box::new(p) as Box<dyn Read + Send>),
    );
    let start = Instant::now();
    let (status, killed) = loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            break (status, false);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            break (child.wait().expect("wait"), true);
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = Output {
        status,
        stdout: stdout.join().unwrap_or_default(),
        stderr: stderr.join().unwrap_or_default(),
    };
    assert!(
        !killed,
        "{cmd:?} did not end within {limit:?}; killed. Output:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// How long any scenario of ours may take before the test calls it hung (they take
/// well under a second; the limit is for slow CI machines).
pub const LIMIT: Duration = Duration::from_secs(120);

/// `runner run <script> --results <results> <args>`.
pub fn run_script(script: &Path, results: &Path, args: &[&str]) -> Ran {
    let mut cmd = runner_cmd();
    cmd.arg("run")
        .arg(script)
        .arg("--results")
        .arg(results)
        .args(args);
    let output = output_within(&mut cmd, LIMIT);
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    let summary = std::fs::read_to_string(results.join("summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
        .unwrap_or(Value::Null);
    Ran {
        output,
        text,
        results: results.to_path_buf(),
        summary,
        dir: None,
    }
}

/// Writes `files` (name, content) into a fresh folder and runs the first one.
pub fn run_files(files: &[(&str, &[u8])], args: &[&str]) -> Ran {
    let dir = tempfile::tempdir().expect("tempdir");
    for (name, content) in files {
        let path = dir.path().join(name);
        std::fs::create_dir_all(path.parent().expect("a folder")).expect("mkdir");
        std::fs::write(&path, content).expect("write");
    }
    let mut ran = run_script(
        &dir.path().join(files[0].0),
        &dir.path().join("results"),
        args,
    );
    ran.dir = Some(dir);
    ran
}

/// Runs a script given as text.
pub fn run_text(text: &str) -> Ran {
    run_files(&[("script.rhai", text.as_bytes())], &[])
}

/// A scenario of ours, `scenarios/<name>.rhai`, into a fresh results folder.
pub fn run_scenario(name: &str) -> (Ran, tempfile::TempDir) {
    let results = tempfile::tempdir().expect("tempdir");
    let script = workspace_root()
        .join("scenarios")
        .join(format!("{name}.rhai"));
    let ran = run_script(&script, &results.path().join("out"), &[]);
    (ran, results)
}

impl Ran {
    /// Asserts that the run passed: exit code 0, verdict pass, every check passed.
    pub fn assert_passed(&self) {
        assert_eq!(self.code(), Some(0), "{}", self.text);
        assert_eq!(self.verdict(), "pass", "{}", self.text);
        let checks = self.summary["checks"].as_array().expect("checks");
        assert!(!checks.is_empty(), "no checks:\n{}", self.text);
        let failed: Vec<&Value> = checks.iter().filter(|c| c["passed"] != true).collect();
        assert!(failed.is_empty(), "failed checks {failed:?}");
    }

    /// Asserts that the run wrote the plot `name`: an SVG and a PNG in the results
    /// folder, both listed in summary.json.
    pub fn assert_plot(&self, name: &str) {
        let files = self.summary["files"].as_array().expect("files");
        for ext in ["svg", "png"] {
            let file = format!("{name}.{ext}");
            assert!(
                files.iter().any(|f| f == file.as_str()),
                "{file} not in {files:?}"
            );
            let bytes =
                std::fs::read(self.results.join(&file)).unwrap_or_else(|e| panic!("{file}: {e}"));
            match ext {
                "png" => assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{file}"),
                _ => assert!(String::from_utf8_lossy(&bytes).contains("<svg"), "{file}"),
            }
        }
    }
}
