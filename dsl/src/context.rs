//! The state of one script run that the script functions share: its folders, its
//! report, the FMUs it loaded, the thread pool of its sweeps.

use std::collections::{HashMap, HashSet};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use rhai::EvalAltResult;
use runner::Fmu;

use crate::call::{fail, RhaiResultOf};
use crate::limits::MAX_OPERATIONS;
use crate::report::Report;
use crate::sandbox::{Imports, Sandbox};

/// Options of a script run.
#[derive(Debug, Clone)]
pub struct Options {
    /// Sweep threads; `None`: one per core.
    pub threads: Option<usize>,
    /// Rhai operations a script (and each call of a sweep or boundary function) may
    /// take before it is stopped as a runaway.
    pub max_operations: u64,
    /// Draw progress bars (on a terminal only).
    pub progress: bool,
    /// Let the script print (its `print`, tables); `runner test` runs quietly.
    pub echo: bool,
    /// Compute only this shard's points of each sweep ([`crate::shard`]).
    pub shard: Option<crate::shard::Assigned>,
    /// Reuse the point records an earlier run left in the results folder.
    pub resume: bool,
    /// A merge: compute no point; every record comes from the shards.
    pub merge: bool,
    /// In a merge, the sweep at which the shards stopped (from their manifests; none:
    /// they ran the whole script). The merge must find every record of each sweep up
    /// to that one; only a later sweep may have none (the next stage of a script
    /// whose shards run in stages).
    pub shards_stopped_at: Option<String>,
    /// Where sweep points run.
    pub isolation: Isolation,
    /// Print the FMUs' log lines to stderr as they come (in a worker or scenario
    /// process, whose parent keeps the last lines for the message of a crash).
    pub fmu_log: bool,
}

/// Where the points of a sweep run.
#[derive(Debug, Clone, Default)]
pub enum Isolation {
    /// In threads of this process (the library's default; `runner run --in-process`):
    /// a point that crashes ends the run.
    #[default]
    InProcess,
    /// In worker processes (see `worker`), so that a point whose FMU
    /// crashes or hangs fails alone.
    Workers(Runner),
}

/// How to start the `runner` again for a worker process of this run.
#[derive(Debug, Clone)]
pub struct Runner {
    /// The `runner` executable.
    pub program: PathBuf,
    /// The options of this run, as flags (`--max-operations N`); the worker gets
    /// `run SCRIPT --results DIR` before them and its own hidden flags after.
    pub args: Vec<OsString>,
    /// The wall time a point may take before its worker is killed; `None`: no limit.
    pub timeout: Option<Duration>,
}

/// Why a script run stopped before its end, as planned: not an error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Early {
    /// A worker process has served its sweep (the rest of the script is its
    /// supervisor's; `worker`).
    Served,
    /// A shard has computed its part of an incomplete sweep (the rest of the script
    /// runs at `runner merge`; [`crate::shard`]).
    Shard(crate::shard::Stop),
}

/// A worker process's part (`runner run ... --serve-sweep NAME`): it runs the script
/// from the top, reads the records of the sweeps before `sweep` from `results`, and
/// at `sweep` computes the points its supervisor hands it.
#[derive(Debug)]
pub struct Serve {
    pub sweep: String,
    /// The supervisor's [`crate::records::points_hash`] of the sweep's points.
    pub points_hash: String,
    /// The run's results folder, where the records go; every other file the script
    /// writes goes to a scratch folder, its sandbox's.
    pub results: PathBuf,
    /// Where the answers to the supervisor go (the process's standard output, taken
    /// away from everything else: [`runner::process::take_stdout`]).
    pub answers: Mutex<std::fs::File>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            threads: None,
            max_operations: MAX_OPERATIONS,
            progress: false,
            echo: true,
            shard: None,
            resume: false,
            merge: false,
            shards_stopped_at: None,
            isolation: Isolation::InProcess,
            fmu_log: false,
        }
    }
}

/// One script run's shared state.
pub struct Context {
    /// The script as it was named (for messages).
    pub script: PathBuf,
    pub sandbox: Sandbox,
    pub options: Options,
    pub report: Mutex<Report>,
    fmus: Mutex<HashMap<PathBuf, Arc<Fmu>>>,
    pub pool: rayon::ThreadPool,
    /// Names of sweeps, boundary searches, plots and files already used.
    names: Mutex<HashSet<String>>,
    /// The script's text as it was compiled, for the script hash.
    text: Mutex<String>,
    /// The modules imported so far, and their digests for the script hash.
    pub imports: Arc<Imports>,
    /// Why the script stopped before its end as planned, once it has ([`Context::stop`]).
    early: Mutex<Option<Early>>,
    /// Set in a worker process.
    pub serve: Option<Serve>,
}

impl Context {
    pub fn new(
        script: &Path,
        sandbox: Sandbox,
        options: Options,
    ) -> Result<Context, rayon::ThreadPoolBuildError> {
        let mut pool = rayon::ThreadPoolBuilder::new();
        if let Some(n) = options.threads {
            pool = pool.num_threads(n.max(1));
        }
        let pool = pool.build()?;
        Ok(Context {
            script: script.to_path_buf(),
            sandbox,
            options,
            report: Mutex::new(Report::default()),
            fmus: Mutex::new(HashMap::new()),
            pool,
            names: Mutex::new(HashSet::new()),
            text: Mutex::default(),
            imports: Arc::default(),
            early: Mutex::new(None),
            serve: None,
        })
    }

    /// Forgets what the last run of the script left here: its report, the names it
    /// claimed, its text, the modules and FMUs it loaded, why it stopped early. The
    /// script then runs again as if for the first time. A module or an FMU rebuilt
    /// since is read afresh, and an FMU that returned fmi2Fatal is not called again.
    pub fn reset(&self) {
        *self.report() = Report::default();
        self.fmus.lock().unwrap_or_else(|e| e.into_inner()).clear();
        self.names.lock().unwrap_or_else(|e| e.into_inner()).clear();
        self.imports.clear();
        self.text.lock().unwrap_or_else(|e| e.into_inner()).clear();
        *self.early.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }

    /// The folder of the run's results, where the point records are (in a worker
    /// process not its sandbox's, which is scratch).
    pub fn results(&self) -> &Path {
        match &self.serve {
            Some(serve) => &serve.results,
            None => &self.sandbox.results,
        }
    }

    pub fn report(&self) -> MutexGuard<'_, Report> {
        self.report.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Stops the script run here, as planned, for the reason `why`. It returns the
    /// error that Rhai passes up to the end of the run: `ErrorTerminated`, which no
    /// `try`/`catch` of the script can catch. [`Context::early`] then says why it is
    /// no failure.
    pub fn stop(&self, why: Early) -> Box<EvalAltResult> {
        let message = match &why {
            Early::Served => format!(
                "sweep {} served",
                self.serve.as_ref().map_or("", |s| s.sweep.as_str())
            ),
            Early::Shard(stop) => format!("sweep {} is incomplete", stop.sweep),
        };
        *self.early.lock().unwrap_or_else(|e| e.into_inner()) = Some(why);
        Box::new(EvalAltResult::ErrorTerminated(
            message.into(),
            rhai::Position::NONE,
        ))
    }

    /// Why the run stopped early as planned ([`Context::stop`]), if it did.
    pub fn early(&self) -> Option<Early> {
        self.early.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Keeps the text of the script being run, for [`Context::script_hash`].
    pub fn compiling(&self, text: &str) {
        *self.text.lock().unwrap_or_else(|e| e.into_inner()) = text.to_string();
    }

    /// The hash of the script as it was compiled (not as the file may be by now) and
    /// of the modules it imported so far ([`crate::hash::script_hash`]).
    pub fn script_hash(&self) -> String {
        let text = self.text.lock().unwrap_or_else(|e| e.into_inner());
        crate::hash::script_hash(text.as_bytes(), &self.imports.loaded())
    }

    /// Claims `name` for an output of kind `what` (a sweep, a file): each may be made
    /// once per run, so that no result overwrites another.
    pub fn claim(&self, what: &str, name: &str) -> RhaiResultOf<()> {
        let key = format!("{what}:{name}");
        let mut names = self.names.lock().unwrap_or_else(|e| e.into_inner());
        if !names.insert(key) {
            return Err(fail(format!(
                "a {what} named \"{name}\" was already made in this run; give each {what} its own name"
            )));
        }
        Ok(())
    }

    /// Whether an output of kind `what` named `name` was made in this run so far.
    pub fn claimed(&self, what: &str, name: &str) -> bool {
        let names = self.names.lock().unwrap_or_else(|e| e.into_inner());
        names.contains(&format!("{what}:{name}"))
    }

    /// Whether an FMU this run loaded returned fmi2Fatal: none of its functions may be
    /// called again (FMI 2.0), so a worker process stops after the point.
    pub fn fmu_fatal(&self) -> bool {
        let fmus = self.fmus.lock().unwrap_or_else(|e| e.into_inner());
        fmus.values().any(|f| f.library().is_fatal())
    }

    /// The FMU named `spec`: a path (ending in `.fmu`, or with a `/`) in the script's
    /// folder, or the model identifier of one we ship ([`shipped_dirs`]). Each file is
    /// loaded (unpacked into the runner's cache) once per run.
    pub fn fmu(&self, spec: &str) -> RhaiResultOf<Arc<Fmu>> {
        let path = if spec.ends_with(".fmu") || spec.contains('/') {
            self.sandbox.readable(spec).map_err(fail)?
        } else {
            shipped(spec).map_err(fail)?
        };
        let mut fmus = self.fmus.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(f) = fmus.get(&path) {
            return Ok(f.clone());
        }
        let fmu = Arc::new(Fmu::load(&path).map_err(|e| fail(e.to_string()))?);
        fmus.insert(path, fmu.clone());
        Ok(fmu)
    }
}

/// The environment variable listing the folders of shipped FMUs (separated as `PATH`
/// is: `:`, or `;` on Windows).
pub const FMU_PATH_ENV: &str = "RUNNER_FMU_PATH";

/// Where shipped FMUs are: the folders of `$RUNNER_FMU_PATH`, else `target/fmu` of the
/// build the runner belongs to (`<target>/<profile>/runner` → `<target>/fmu`, where
/// `cargo xtask pack` writes them).
pub fn shipped_dirs() -> Vec<PathBuf> {
    if let Some(list) = std::env::var_os(FMU_PATH_ENV) {
        return std::env::split_paths(&list).collect();
    }
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            // target/<profile>/runner, or target/<profile>/deps/<test> in tests.
            exe.ancestors()
                .skip(1)
                .take(3)
                .map(|a| a.join("fmu"))
                .find(|d| d.is_dir())
        })
        .into_iter()
        .collect()
}

/// The shipped FMU `<dir>/<name>.fmu`.
fn shipped(name: &str) -> Result<PathBuf, String> {
    let dirs = shipped_dirs();
    for dir in &dirs {
        let p = dir.join(format!("{name}.fmu"));
        if p.is_file() {
            return p
                .canonicalize()
                .map_err(|e| format!("{}: {e}", p.display()));
        }
    }
    let known: Vec<String> = dirs
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.strip_suffix(".fmu").map(str::to_string)
        })
        .collect();
    let suggestion = runner::suggest::nearest(name, known.iter().map(String::as_str))
        .map(|s| format!("; did you mean \"{s}\"?"))
        .unwrap_or_default();
    let looked = if dirs.is_empty() {
        format!("no FMU folder found (set {FMU_PATH_ENV}, or run `cargo xtask pack`)")
    } else {
        format!(
            "looked in {}",
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    Err(format!(
        "no FMU named \"{name}\" is shipped ({looked}; there are: {}){suggestion}",
        if known.is_empty() {
            "none".to_string()
        } else {
            known.join(", ")
        }
    ))
}
