//! `runner test DIR`: every scenario script under a folder, run as a regression
//! suite. Scripts in `lib/` folders are modules, not scenarios. They run on all cores
//! (`--jobs`), each into its own results folder. The suite gives a summary table,
//! JUnit XML and one verdict, each scenario compared with its reference results
//! ([`crate::baseline`]).
//!
//! With [`Isolation::Workers`] (`runner test`'s default) each scenario runs in a
//! process of its own (`runner run FILE --results DIR --quiet`). One whose FMU
//! crashes, or that hangs past `--timeout`, fails alone with its reason. The suite's
//! table and JUnit XML are built from each scenario's `summary.json`. One that left
//! none (it crashed, hung or never started) gets its reason written as its
//! `summary.json`, which is what a merge of test shards reads.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use runner::process::{self, Tail};

use crate::baseline::{self, BaselineUse, BlessError, Compared, Status, BASELINE_DIR};
use crate::context::{Isolation, Options, Runner};
use crate::errors::FileError;
use crate::manifest::{result_options, Manifest};
use crate::report::{write_atomic, Report, Verdict};
use crate::scenario::{prepare_results, prepare_results_keeping, run_script, Outcome, RunError};

/// The hidden flag of `runner run` for a scenario of `runner test`: no output but
/// its results folder.
pub const QUIET_FLAG: &str = "--quiet";

/// The scenarios of a suite run.
#[derive(Debug, Clone)]
pub struct Suite {
    pub dir: PathBuf,
    /// Each scenario's name (its path under `dir`, without `.rhai`) and outcome.
    pub scenarios: Vec<(String, Outcome)>,
    /// The scenarios against their references, where they were compared or blessed.
    pub baseline: Option<Baselines>,
}

/// The scenarios of a suite against the references under `dir`, in the order of
/// [`Suite::scenarios`].
#[derive(Debug, Clone)]
pub struct Baselines {
    pub dir: PathBuf,
    pub compared: Vec<Compared>,
}

/// The summary's columns, in the table and on the report page.
pub(crate) const COLUMNS: [&str; 7] = [
    "scenario", "verdict", "checks", "failed", "figures", "baseline", "time [s]",
];

/// One scenario's line of the summary ([`Suite::line`]).
pub(crate) struct Line<'a> {
    pub name: &'a str,
    pub verdict: Verdict,
    pub checks: usize,
    pub failed: usize,
    pub figures: usize,
    pub baseline: &'static str,
    pub seconds: f64,
}

/// The `.rhai` files under `dir`, sorted, leaving out `lib/` and `baseline/` folders. A folder
/// reached twice (through a symbolic link back up, or two links to one folder) is
/// searched once.
pub fn discover(dir: &Path) -> Result<Vec<PathBuf>, FileError> {
    fn walk(
        dir: &Path,
        seen: &mut HashSet<PathBuf>,
        out: &mut Vec<PathBuf>,
    ) -> Result<(), FileError> {
        let real = dir
            .canonicalize()
            .map_err(FileError::io("find the folder", dir))?;
        if !seen.insert(real) {
            return Ok(());
        }
        let entries = std::fs::read_dir(dir).map_err(FileError::io("read the folder", dir))?;
        for entry in entries {
            let path = entry.map_err(FileError::io("read the folder", dir))?.path();
            if path.is_dir() {
                if path
                    .file_name()
                    .is_some_and(|n| n != "lib" && n != BASELINE_DIR)
                {
                    walk(&path, seen, out)?;
                }
            } else if path.extension().is_some_and(|e| e == "rhai") {
                out.push(path);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, &mut HashSet::new(), &mut out)?;
    out.sort();
    Ok(out)
}

/// Runs the scenario `script` into `results` in a process of its own; its report is
/// its `summary.json`, or says how the process ended without one.
fn run_isolated(runner: &Runner, options: &Options, script: &Path, results: &Path) -> Outcome {
    let mut outcome = Outcome {
        script: script.to_path_buf(),
        results: results.to_path_buf(),
        report: Report::default(),
        stopped: None,
    };
    let failed = |mut outcome: Outcome, e: String| {
        outcome.report.error = Some(e);
        outcome
    };
    let mut cmd = Command::new(&runner.program);
    cmd.arg("run")
        .arg(script)
        .arg("--results")
        .arg(results)
        .arg(QUIET_FLAG)
        .args(&runner.args);
    if let Some(n) = options.threads {
        cmd.arg("--threads").arg(n.to_string());
    }
    if options.resume {
        cmd.arg("--resume");
    }
    let started = std::time::Instant::now();
    let mut child = match cmd
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
    {
        Ok(child) => child,
        Err(e) => {
            let e = format!("cannot start {}: {e}", runner.program.display());
            return failed(outcome, e);
        }
    };
    let mut stderr = child.stderr.take().map(Tail::read);
    let mut log = || process::last_lines(&stderr.as_mut().map_or_else(Vec::new, |t| t.since(0)));
    let status = match process::wait_until(&mut child, runner.timeout) {
        Ok(Some(status)) => status,
        Ok(None) => {
            let _ = child.kill();
            let _ = child.wait();
            let e = format!(
                "timed out after {} s (--timeout); its process was killed{}",
                runner.timeout.map_or(0.0, |t| t.as_secs_f64()),
                log()
            );
            outcome.report.seconds = started.elapsed().as_secs_f64();
            return failed(outcome, e);
        }
        Err(e) => {
            // Not left running: it would write into its folder while the next runs.
            let _ = child.kill();
            let _ = child.wait();
            return failed(
                outcome,
                format!("cannot wait for the scenario's process: {e}"),
            );
        }
    };
    outcome.report.seconds = started.elapsed().as_secs_f64();
    if let Some(signal) = process::killed_by(status) {
        let e = format!("the scenario's process died: {signal}{}", log());
        return failed(outcome, e);
    }
    let summary = Report::read_unnamed(&results.join("summary.json"));
    match summary {
        Ok(report) => {
            // The wall time is not in summary.json (it is the same on every run).
            outcome.report = Report {
                seconds: outcome.report.seconds,
                ..report
            };
            outcome
        }
        Err(e) => {
            let e = format!(
                "the scenario's process ended ({}) without a readable summary.json ({e}){}",
                process::describe(status),
                log()
            );
            failed(outcome, e)
        }
    }
}

/// Writes a failed scenario's reason as its `summary.json` where its folder holds no
/// readable one: its process crashed, hung, or never started, or an in-process run
/// failed before writing it. A merge of test shards reads each scenario's folder, and
/// so gives the reason as the whole run does.
fn keep_reason(outcome: &mut Outcome) {
    let summary = outcome.results.join("summary.json");
    if outcome.report.error.is_none() || Report::read_unnamed(&summary).is_ok() {
        return;
    }
    let report = Report {
        files: vec!["summary.json".into()],
        ..outcome.report.clone()
    };
    let made = if outcome.results.exists() {
        Ok(())
    } else {
        prepare_results(&outcome.results, Some(&outcome.script))
    };
    let written = made.and_then(|()| {
        let text = serde_json::to_vec_pretty(&report.summary(&outcome.script))
            .map_err(FileError::unwritable(&summary))?;
        write_atomic(&summary, &text).map_err(FileError::io("write", &summary))?;
        Ok(())
    });
    match written {
        Ok(()) => outcome.report = report,
        // `w` names the path that failed.
        Err(w) => {
            if let Some(e) = &mut outcome.report.error {
                e.push_str(&format!(
                    "\n(and its summary.json could not be written: {w})"
                ));
            }
        }
    }
}

/// A scenario's name in a suite: its path under `dir`, without `.rhai`, with `/`
/// (the path of its results folder under the suite's).
pub fn scenario_name(dir: &Path, script: &Path) -> String {
    script
        .strip_prefix(dir)
        .unwrap_or(script)
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

/// Why a suite could not run, or its shards not be merged (`runner merge`, after
/// their manifests agree).
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Bless(#[from] BlessError),
    #[error("{}: no scenario scripts (.rhai) found", .0.display())]
    NoScenarios(PathBuf),
    /// A scenario x.rhai beside a folder x/ of scenarios.
    #[error("{}: its results folder would be that of the scenarios in the folder {folder} beside it; rename one of them", script.display())]
    SharedFolder { script: PathBuf, folder: String },
    #[error("the scenario {name} is in two shards' results: the shards ran different versions of {}", suite.display())]
    ScenarioTwice { name: String, suite: PathBuf },
    /// A file added to or removed from the suite's folder since the shards ran.
    #[error("the shards' scenarios are not those of {} now (in no shard: {missing:?}; not in the folder: {extra:?}); run the shards again", suite.display())]
    ScenariosChanged {
        suite: PathBuf,
        missing: Vec<String>,
        extra: Vec<String>,
    },
}

/// Runs every scenario under `dir`, `jobs` at a time (in worker processes; with
/// [`Isolation::InProcess`] one after the other), each into `results/<name>`, and
/// compares (or blesses) them as `baseline` says. The results folder is emptied first (as `runner run` empties
/// its own), so no folder of a scenario that is gone stays behind. The outcomes are
/// in the scenarios' order, whatever order they finished in.
pub fn run_suite(
    dir: &Path,
    results: &Path,
    options: &Options,
    jobs: usize,
    baseline: &BaselineUse,
) -> Result<Suite, SuiteError> {
    let scripts = discover(dir)?;
    if scripts.is_empty() {
        return Err(SuiteError::NoScenarios(dir.to_path_buf()));
    }
    // Scenario x writes into results/x: a scenario x.rhai beside a folder x/ of
    // scenarios would write into theirs.
    let names: Vec<String> = scripts.iter().map(|s| scenario_name(dir, s)).collect();
    for (script, name) in scripts.iter().zip(&names) {
        let folder = format!("{name}/");
        if names.iter().any(|other| other.starts_with(&folder)) {
            return Err(SuiteError::SharedFolder {
                script: script.clone(),
                folder,
            });
        }
    }
    // With --resume the scenarios' folders stay (each scenario's run keeps its point
    // records); the rest goes.
    let kept: Vec<&str> = if options.resume {
        names.iter().filter_map(|n| n.split('/').next()).collect()
    } else {
        Vec::new()
    };
    prepare_results_keeping(results, None, &kept)?;
    // With --shard: this shard's files, each run whole.
    let (scripts, mut each) = files_of(scripts, options);
    let jobs = match each.isolation {
        Isolation::Workers(_) => jobs.clamp(1, scripts.len().max(1)),
        Isolation::InProcess => 1,
    };
    // The cores shared out: each scenario's sweeps get their part of them, rather
    // than every scenario one thread per core.
    if jobs > 1 && each.threads.is_none() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        each.threads = Some((cores / jobs).max(1));
    }
    let run_one = |script: &PathBuf| {
        let name = scenario_name(dir, script);
        // The path itself, not the name (a file name need not be UTF-8).
        let rel = script.strip_prefix(dir).unwrap_or(script);
        let results = results.join(rel.with_extension(""));
        let mut outcome = match &each.isolation {
            Isolation::Workers(runner) => run_isolated(runner, &each, script, &results),
            Isolation::InProcess => run_script(script, &results, &each),
        };
        keep_reason(&mut outcome);
        (name, outcome)
    };
    let scenarios = if jobs == 1 {
        scripts.iter().map(run_one).collect()
    } else {
        in_parallel(&scripts, jobs, run_one)
    };
    let mut suite = Suite {
        dir: dir.to_path_buf(),
        scenarios,
        baseline: None,
    };
    suite.apply_baseline(baseline)?;
    test_manifest(&suite, results, options, baseline)?;
    Ok(suite)
}

/// `f` of every item, `jobs` items at a time, in the items' order.
fn in_parallel<T: Sync, R: Send>(items: &[T], jobs: usize, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done = std::sync::Mutex::new(Vec::with_capacity(items.len()));
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let r = f(item);
                done.lock().unwrap_or_else(|e| e.into_inner()).push((i, r));
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_else(|e| e.into_inner());
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}

/// The scenario files of a `runner test` shard (file i of the sorted list is shard
/// i mod N's), and the options each runs with: whole, not sharded again.
pub fn files_of(scripts: Vec<PathBuf>, options: &Options) -> (Vec<PathBuf>, Options) {
    let mut each = options.clone();
    each.shard = None;
    let scripts = match &options.shard {
        None => scripts,
        Some(a) => scripts
            .into_iter()
            .enumerate()
            .filter(|(i, _)| a.shard.owns(*i))
            .map(|(_, p)| p)
            .collect(),
    };
    (scripts, each)
}

/// Writes the manifest of a `runner test` results root.
pub fn test_manifest(
    suite: &Suite,
    results: &Path,
    options: &Options,
    baseline: &BaselineUse,
) -> Result<(), FileError> {
    std::fs::create_dir_all(results)
        .map_err(FileError::io("create the results folder", results))?;
    Manifest {
        kind: "test".into(),
        script: suite.dir.clone(),
        script_hash: String::new(),
        shard: options.shard.as_ref().map(|a| a.shard.clone()),
        shard_source: options.shard.as_ref().map(|a| a.source.clone()),
        options: result_options(options),
        stopped: None,
        scenarios: suite.scenarios.iter().map(|(n, _)| n.clone()).collect(),
        baseline: Some(baseline.clone()),
    }
    .write(results)
}

/// Text that XML 1.0 can hold: escaped, without the control characters it forbids.
fn xml(text: &str) -> String {
    let clean: String = text
        .chars()
        .filter(|&c| c == '\t' || c == '\n' || c == '\r' || c >= ' ')
        .collect();
    quick_xml::escape::escape(clean.as_str()).into_owned()
}

impl Suite {
    /// Compares every scenario with its reference, or blesses it, as `how` says.
    pub fn apply_baseline(&mut self, how: &BaselineUse) -> Result<(), BlessError> {
        let (dir, bless) = match how {
            BaselineUse::Compare(d) => (d, false),
            BaselineUse::Bless(d) => (d, true),
            BaselineUse::Off => return Ok(()),
        };
        let mut compared = Vec::with_capacity(self.scenarios.len());
        for (name, o) in &self.scenarios {
            let reference = baseline::reference(dir, name);
            compared.push(if !bless {
                baseline::compare(&o.results, &o.report, &reference)
            } else if o.report.verdict() == Verdict::Pass {
                baseline::bless(&o.results, &o.report, &reference)?;
                Compared::of(Status::Blessed)
            } else {
                Compared::of(Status::NotBlessed)
            });
        }
        self.baseline = Some(Baselines {
            dir: dir.clone(),
            compared,
        });
        Ok(())
    }

    pub(crate) fn compared(&self, i: usize) -> Option<&Compared> {
        self.baseline.as_ref().and_then(|b| b.compared.get(i))
    }

    /// A scenario that checks nothing and has nothing compared: its pass would say
    /// nothing.
    fn nothing_checked(&self, i: usize) -> bool {
        let r = &self.scenarios[i].1.report;
        let compared = self.compared(i).map_or(0, |c| c.numbers);
        r.error.is_none() && r.checks.is_empty() && compared == 0
    }

    /// A scenario's verdict: its own, failed as well by a changed or missing
    /// reference and by checking nothing.
    pub fn verdict_of(&self, i: usize) -> Verdict {
        let own = self.scenarios[i].1.report.verdict();
        let baseline_fails = self.compared(i).is_some_and(|c| c.status.fails());
        if own == Verdict::Pass && (baseline_fails || self.nothing_checked(i)) {
            Verdict::Fail
        } else {
            own
        }
    }

    /// Why the suite failed a scenario besides its own report.
    pub(crate) fn suite_reasons(&self, i: usize) -> String {
        let mut out = String::new();
        if self.nothing_checked(i) {
            out.push_str("  nothing checked: the scenario has no check and no result compared with a reference\n");
        }
        if let Some(c) = self.compared(i) {
            match c.status {
                Status::New => out.push_str(&format!(
                    "  baseline: no reference in {}: accept this run's with `runner test {} --bless --baseline {}`\n",
                    baseline::reference(&self.baseline_dir(), &self.scenarios[i].0).display(),
                    self.dir.display(),
                    self.baseline_dir().display()
                )),
                Status::Missing => out.push_str(
                    "  baseline: the scenario stopped before writing what its reference holds\n",
                ),
                Status::NotBlessed => out.push_str(
                    "  baseline: kept as it was (a scenario that failed or stopped has no results to accept)\n",
                ),
                _ => out.push_str(&c.text()),
            }
        }
        out
    }

    fn baseline_dir(&self) -> PathBuf {
        self.baseline
            .as_ref()
            .map(|b| b.dir.clone())
            .unwrap_or_default()
    }

    pub fn verdict(&self) -> Verdict {
        (0..self.scenarios.len())
            .map(|i| self.verdict_of(i))
            .max_by_key(|v| match v {
                Verdict::Pass => 0,
                Verdict::Fail => 1,
                Verdict::Error => 2,
            })
            .unwrap_or(Verdict::Pass)
    }

    /// Scenario `i`'s line of the summary, as the table and the report page show it.
    pub(crate) fn line(&self, i: usize) -> Line<'_> {
        let (name, o) = &self.scenarios[i];
        let r = &o.report;
        Line {
            name,
            verdict: self.verdict_of(i),
            checks: r.checks.len(),
            failed: r.failed_checks() + r.failed_points(),
            figures: r.figures.len(),
            baseline: self.compared(i).map_or("-", |c| c.status.word()),
            seconds: r.seconds,
        }
    }

    /// How many scenarios did not pass.
    pub(crate) fn failing(&self) -> usize {
        (0..self.scenarios.len())
            .filter(|&i| self.verdict_of(i) != Verdict::Pass)
            .count()
    }

    /// The summary table: one line per scenario, then the failures in detail.
    pub fn table(&self) -> String {
        let width = self
            .scenarios
            .iter()
            .map(|(n, _)| n.chars().count())
            .max()
            .unwrap_or(8)
            .max(8);
        let [n, v, c, f, g, b, t] = COLUMNS;
        let mut out = format!("{n:<width$}  {v:<7}  {c:>6}  {f:>6}  {g:>7}  {b:<8}  {t:>8}\n");
        for i in 0..self.scenarios.len() {
            let l = self.line(i);
            out.push_str(&format!(
                "{:<width$}  {:<7}  {:>6}  {:>6}  {:>7}  {:<8}  {:>8.2}\n",
                l.name,
                l.verdict.word(),
                l.checks,
                l.failed,
                l.figures,
                l.baseline,
                l.seconds
            ));
        }
        for (i, (name, o)) in self.scenarios.iter().enumerate() {
            if self.verdict_of(i) != Verdict::Pass {
                out.push_str(&format!("\n--- {name} ({})\n", o.script.display()));
                out.push_str(&o.report.text(&o.results));
                out.push_str(&self.suite_reasons(i));
            }
        }
        let failing = self.failing();
        if let Some(b) = &self.baseline {
            let blessed = b
                .compared
                .iter()
                .filter(|c| c.status == Status::Blessed)
                .count();
            let what = if blessed > 0 || b.compared.iter().any(|c| c.status == Status::NotBlessed) {
                format!("{blessed} references written to")
            } else {
                "compared with the references in".to_string()
            };
            out.push_str(&format!("\nbaseline: {what} {}\n", b.dir.display()));
        }
        out.push_str(&format!(
            "\n{} scenarios, {} passed, {failing} failed: {}\n",
            self.scenarios.len(),
            self.scenarios.len() - failing,
            self.verdict().word()
        ));
        out
    }

    /// JUnit XML: a test suite per scenario. It has a test case per check, per figure
    /// and per sweep (failing with its failed points), and one for the script itself
    /// (an error when it stopped early). Without wall times or the results root (which are in
    /// each scenario's timing.json): the same bytes from one machine and from merged
    /// shards.
    pub fn junit(&self) -> String {
        let mut suites = String::new();
        let (mut all_tests, mut all_failures, mut all_errors) = (0, 0, 0);
        for (i, (name, o)) in self.scenarios.iter().enumerate() {
            let r = &o.report;
            let class = name.replace('/', ".");
            let mut cases = String::new();
            let (mut tests, mut failures, mut errors) = (0, 0, 0);
            let mut case = |title: &str, body: Option<(&str, String, String)>| {
                tests += 1;
                cases.push_str(&format!(
                    "    <testcase classname=\"{}\" name=\"{}\"",
                    xml(&class),
                    xml(title)
                ));
                match body {
                    None => cases.push_str("/>\n"),
                    Some((kind, message, detail)) => {
                        if kind == "error" {
                            errors += 1;
                        } else {
                            failures += 1;
                        }
                        cases.push_str(&format!(
                            ">\n      <{kind} message=\"{}\">{}</{kind}>\n    </testcase>\n",
                            xml(&message),
                            xml(&detail)
                        ));
                    }
                }
            };
            case(
                "script",
                r.error.as_ref().map(|e| {
                    (
                        "error",
                        e.lines().next().unwrap_or("").to_string(),
                        e.clone(),
                    )
                }),
            );
            for c in &r.checks {
                let values = serde_json::to_string(&c.values).unwrap_or_default();
                case(
                    &format!("check {}", c.name),
                    (!c.passed)
                        .then(|| ("failure", format!("check failed: {values}"), values.clone())),
                );
            }
            for f in &r.figures {
                case(
                    &format!("figure {}", f.name),
                    f.value.is_null().then(|| {
                        (
                            "failure",
                            "the script had no value to report".to_string(),
                            String::new(),
                        )
                    }),
                );
            }
            for s in &r.sweeps {
                let detail: Vec<String> = s
                    .failed
                    .iter()
                    .map(|p| format!("point {} {}: {}", p.index, p.point, p.error))
                    .collect();
                case(
                    &format!("sweep {}", s.name),
                    (!s.failed.is_empty()).then(|| {
                        (
                            "failure",
                            format!("{} of {} points failed", s.failed.len(), s.points),
                            detail.join("\n"),
                        )
                    }),
                );
            }
            if self.nothing_checked(i) {
                case(
                    "nothing checked",
                    Some((
                        "failure",
                        "the scenario has no check and no result compared with a reference".into(),
                        String::new(),
                    )),
                );
            }
            if let Some(c) = self.compared(i) {
                let message = match c.status {
                    Status::Changed => format!(
                        "changed: {} problems, {} of {} numbers outside their tolerance",
                        c.problems.len(),
                        c.outside,
                        c.numbers
                    ),
                    s => s.word().to_string(),
                };
                case(
                    "baseline",
                    c.status
                        .fails()
                        .then(|| ("failure", message, self.suite_reasons(i))),
                );
            }
            all_tests += tests;
            all_failures += failures;
            all_errors += errors;
            suites.push_str(&format!(
                "  <testsuite name=\"{}\" tests=\"{tests}\" failures=\"{failures}\" errors=\"{errors}\">\n{cases}    <system-out>{}</system-out>\n  </testsuite>\n",
                xml(name),
                xml(&r.untimed_text(Path::new(name)))
            ));
        }
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"{}\" tests=\"{all_tests}\" failures=\"{all_failures}\" errors=\"{all_errors}\">\n{suites}</testsuites>\n",
            xml(&format!("runner test {}", self.dir.display()))
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A failed scenario's reason becomes its summary.json where there is none or an
    /// unreadable one: the same bytes wherever the results root is. A readable one is
    /// left as it is.
    #[test]
    fn a_reason_is_kept_where_no_summary_is() {
        let tmp = tempfile::tempdir().unwrap();
        let failed = |root: &str| Outcome {
            script: PathBuf::from("suite/x.rhai"),
            results: tmp.path().join(root).join("x"),
            report: Report {
                error: Some("the scenario's process died: SIGSEGV (signal 11)".into()),
                ..Report::default()
            },
            stopped: None,
        };
        let (mut a, mut b) = (failed("one"), failed("two"));
        keep_reason(&mut a);
        // An unreadable summary is replaced.
        std::fs::create_dir_all(&b.results).unwrap();
        std::fs::write(b.results.join("summary.json"), "{ half").unwrap();
        keep_reason(&mut b);
        let text = |o: &Outcome| std::fs::read(o.results.join("summary.json")).unwrap();
        assert_eq!(text(&a), text(&b));
        let kept = Report::read(&a.results.join("summary.json")).unwrap();
        assert_eq!(kept.error, a.report.error);
        assert_eq!(kept.verdict(), Verdict::Error);
        assert_eq!(a.report.files, ["summary.json"]);
        // The folder made here is a results folder of the runner's.
        assert!(a.results.join(crate::scenario::MARKER).is_file());
        // A readable summary is the scenario's own: not replaced.
        let mut c = failed("three");
        std::fs::create_dir_all(&c.results).unwrap();
        let own = Report::default().summary(&c.script).to_string();
        std::fs::write(c.results.join("summary.json"), &own).unwrap();
        keep_reason(&mut c);
        assert_eq!(
            std::fs::read_to_string(c.results.join("summary.json")).unwrap(),
            own
        );
        // No error, nothing written.
        let mut d = failed("four");
        d.report.error = None;
        keep_reason(&mut d);
        assert!(!d.results.exists());
    }

    #[test]
    fn xml_text_is_escaped_and_clean() {
        assert_eq!(
            xml("a<b & \"c\"\u{1b}[31m"),
            "a&lt;b &amp; &quot;c&quot;[31m"
        );
    }

    #[test]
    fn lib_folders_are_not_scenarios() {
        let tmp = tempfile::tempdir().unwrap();
        for f in [
            "b.rhai",
            "a/c.rhai",
            "lib/m.rhai",
            "a/lib/n.rhai",
            "a/notes.txt",
        ] {
            let p = tmp.path().join(f);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, "").unwrap();
        }
        let found: Vec<PathBuf> = discover(tmp.path())
            .unwrap()
            .into_iter()
            .map(|p| p.strip_prefix(tmp.path()).unwrap().to_path_buf())
            .collect();
        assert_eq!(found, [PathBuf::from("a/c.rhai"), PathBuf::from("b.rhai")]);
    }

    #[test]
    fn a_symlink_loop_is_searched_once() {
        let tmp = tempfile::tempdir().unwrap();
        let a = tmp.path().join("a");
        std::fs::create_dir_all(&a).unwrap();
        std::fs::write(a.join("x.rhai"), "").unwrap();
        std::os::unix::fs::symlink(tmp.path(), a.join("up")).unwrap();
        let found = discover(tmp.path()).unwrap();
        assert_eq!(found, [a.join("x.rhai")]);
    }
}
