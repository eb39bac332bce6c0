//! Sweep points in worker processes, so that a point whose FMU crashes (SIGSEGV,
//! `abort()`) or hangs fails alone while every other point finishes and is kept.
//!
//! The supervisor (`runner run SCRIPT`) starts a pool of workers at a sweep: the
//! `runner` again, `run SCRIPT --results DIR ... --serve-sweep NAME --points-hash H`.
//! A worker runs the same script from the top (`scenario::serve_sweep`), quietly, its
//! files going to a scratch folder. The sweeps before NAME it does not compute: it
//! reads them from their journals, which the supervisor finished. At NAME it checks
//! that it made the same points (scripts must be deterministic) and says `ready`.
//! Then it reads point indices from its standard input, one per line. It answers each
//! on its standard output with `done INDEX OUTCOME`, the point's [`Outcome`] as one
//! line of JSON. The supervisor writes the records: a worker writes nothing into the
//! results folder.
//!
//! At the end of its input a worker stops, without running the rest of the script.
//! After a point in which an FMU returned fmi2Fatal (FMI 2.0 forbids every further
//! call of that FMU), it answers `last INDEX OUTCOME` and stops. The next point then
//! gets a fresh worker and a fresh FMU.
//!
//! Points that take under a millisecond are sent a few at a time, up to
//! [`MAX_WINDOW`] ahead of the answers. Then a worker does not wait for the pipe
//! between them. Slower ones go one at a time, so that no worker holds points another
//! could take. A worker works through its points in order, so the point it is on is
//! always the first unanswered one.
//!
//! A worker may die (a signal) or take longer than `--timeout` for a point (it is then
//! killed, SIGKILL). That point's outcome has `ok = false` and the reason: the signal
//! or the timeout, and the last lines of the worker's standard error (the FMU's log:
//! workers echo it there). A new worker takes its place and the points sent
//! after that one.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use runner::process::{self, Tail};

use crate::call::{fail, RhaiResultOf};
use crate::context::{Context, Runner, Serve};
use crate::records::Outcome;

/// The hidden flags of a worker process.
pub const SERVE_FLAG: &str = "--serve-sweep";
pub const HASH_FLAG: &str = "--points-hash";

/// A worker process and the ends of its pipes.
struct Worker {
    child: Child,
    stdin: ChildStdin,
    answers: Receiver<String>,
    stderr: Tail,
}

/// Why a sweep's worker processes could not run it.
#[derive(Debug, thiserror::Error)]
pub enum WorkerError {
    #[error("cannot start a worker process ({}): {error}", program.display())]
    Spawn {
        program: std::path::PathBuf,
        error: std::io::Error,
    },
    #[error("a worker process has no pipes")]
    NoPipes,
    /// `ended`: how the process ended; `said`: its answer, if any; `log`: the last
    /// lines of its standard error.
    #[error("a worker process ended before it reached the sweep: {ended}{said}{log}")]
    EndedEarly {
        ended: String,
        said: String,
        log: String,
    },
}

impl Worker {
    /// Starts a worker for the sweep `name` and waits until it is ready (it has run
    /// the script up to the sweep, so no time limit: the supervisor ran the same).
    fn start(
        ctx: &Context,
        runner: &Runner,
        name: &str,
        hash: &str,
    ) -> Result<Worker, WorkerError> {
        let mut child = Command::new(&runner.program)
            .arg("run")
            .arg(&ctx.script)
            .arg("--results")
            .arg(ctx.results())
            .args(&runner.args)
            .args([SERVE_FLAG, name, HASH_FLAG, hash])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|error| WorkerError::Spawn {
                program: runner.program.clone(),
                error,
            })?;
        let (Some(stdin), Some(stdout), Some(stderr)) =
            (child.stdin.take(), child.stdout.take(), child.stderr.take())
        else {
            return Err(WorkerError::NoPipes);
        };
        let (send, answers) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if send.send(line).is_err() {
                    break;
                }
            }
        });
        let mut worker = Worker {
            child,
            stdin,
            answers,
            stderr: Tail::read(stderr),
        };
        match worker.answers.recv() {
            Ok(line) if line == "ready" => Ok(worker),
            answer => {
                let _ = worker.child.kill();
                let ended = worker
                    .child
                    .wait()
                    .map_or_else(|e| e.to_string(), process::describe);
                let said = match answer {
                    Ok(line) => format!(" (it said \"{line}\")"),
                    Err(_) => String::new(),
                };
                Err(WorkerError::EndedEarly {
                    ended,
                    said,
                    log: process::last_lines(&worker.stderr.since(0)),
                })
            }
        }
    }

    /// Sends the indices `indices` (one write).
    fn send(&mut self, indices: impl Iterator<Item = usize>) {
        let mut lines = String::new();
        for i in indices {
            lines.push_str(&i.to_string());
            lines.push('\n');
        }
        // A worker that is gone shows as the end of its answers.
        let _ = self
            .stdin
            .write_all(lines.as_bytes())
            .and_then(|()| self.stdin.flush());
    }

    /// Waits for the answer about point `index`, the one the worker is on, until
    /// `deadline`: its outcome and whether the worker stops after it, or why there
    /// is none (the worker is then dead or killed).
    fn answer(
        &mut self,
        index: usize,
        deadline: Option<Instant>,
    ) -> Result<(Outcome, bool), NoAnswer> {
        let answer = match deadline {
            Some(at) => self
                .answers
                .recv_timeout(at.saturating_duration_since(Instant::now())),
            None => self
                .answers
                .recv()
                .map_err(|_| RecvTimeoutError::Disconnected),
        };
        let reason = match answer {
            Ok(line) => {
                match parse_answer(&line, index) {
                    Some(answer) => return Ok(answer),
                    None => {
                        let _ = self.child.kill();
                        format!("its worker process answered \"{line}\" instead of \"done {index} ...\"")
                    }
                }
            }
            Err(RecvTimeoutError::Timeout) => {
                let _ = self.child.kill();
                let _ = self.child.wait();
                return Err(NoAnswer::TimedOut);
            }
            Err(RecvTimeoutError::Disconnected) => String::new(),
        };
        let ended = self
            .child
            .wait()
            .map_or_else(|e| e.to_string(), process::describe);
        Err(NoAnswer::Failed(if reason.is_empty() {
            format!("its worker process died: {ended}")
        } else {
            reason
        }))
    }

    /// Ends the worker: the end of its input tells it to stop.
    fn finish(self) {
        let Worker {
            mut child, stdin, ..
        } = self;
        drop(stdin);
        if !matches!(
            process::wait_until(&mut child, Some(Duration::from_secs(10))),
            Ok(Some(_))
        ) {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Why a worker gave no answer about its point.
enum NoAnswer {
    /// It took longer than `--timeout` and was killed.
    TimedOut,
    /// It died, or answered something else (and was killed).
    Failed(String),
}

/// The outcome and the "last" mark of a worker's answer about point `index`
/// (`done INDEX OUTCOME` or `last INDEX OUTCOME`); `None` for anything else.
fn parse_answer(line: &str, index: usize) -> Option<(Outcome, bool)> {
    let (kind, rest) = line.split_once(' ')?;
    let (i, json) = rest.split_once(' ')?;
    let last = match kind {
        "done" => false,
        "last" => true,
        _ => return None,
    };
    if i.parse::<usize>().ok()? != index {
        return None;
    }
    Some((serde_json::from_str(json).ok()?, last))
}

/// The most points a worker is sent ahead of its answers.
pub const MAX_WINDOW: usize = 64;

/// Points that take less than this are sent ahead of the answers.
const FAST: Duration = Duration::from_millis(1);

/// The points of a sweep that a pool of workers computes.
pub struct Job<'a> {
    /// The sweep's name.
    pub name: &'a str,
    /// How many points it has.
    pub points: usize,
    /// Their [`crate::records::points_hash`], which every worker checks.
    pub points_hash: &'a str,
    /// The indices of the points to compute (the sweep's plan: [`crate::plan::plan`]).
    pub indices: &'a [usize],
}

/// Computes the points `job.indices` of a sweep in worker processes, handing each
/// outcome to `finished` (from the pool's threads, as it comes). An error only when
/// no worker could be started (the sweep cannot run). No worker starts when there
/// is no point to compute.
pub fn run_pool(
    ctx: &Context,
    runner: &Runner,
    job: &Job,
    finished: &(dyn Fn(usize, Outcome) + Sync),
) -> Result<(), WorkerError> {
    let workers = ctx
        .options
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, job.indices.len().max(1));
    // The next position in `indices` to hand out.
    let next = AtomicUsize::new(0);
    let take = || {
        job.indices
            .get(next.fetch_add(1, Ordering::SeqCst))
            .copied()
    };
    let stopped: Mutex<Option<WorkerError>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                if let Err(e) = lane(ctx, runner, job, &take, &stopped, finished) {
                    if let Ok(mut s) = stopped.lock() {
                        s.get_or_insert(e);
                    }
                }
            });
        }
    });
    match stopped.into_inner().unwrap_or_else(|e| e.into_inner()) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// One thread of the pool: a worker at a time, fed points from `take` until there
/// are none, or until another thread could not start one (`stopped`).
fn lane(
    ctx: &Context,
    runner: &Runner,
    job: &Job,
    take: &dyn Fn() -> Option<usize>,
    stopped: &Mutex<Option<WorkerError>>,
    finished: &(dyn Fn(usize, Outcome) + Sync),
) -> Result<(), WorkerError> {
    let mut worker: Option<Worker> = None;
    // Points taken, in the order sent; the first `sent` were sent to `worker`.
    let mut queue: VecDeque<usize> = VecDeque::new();
    let mut sent = 0;
    let mut window: usize = 1;
    // When the worker began the first point of `queue`, and its log's mark there.
    let mut began = Instant::now();
    let mut mark = 0;
    let result = loop {
        if stopped.lock().map_or(true, |s| s.is_some()) {
            break Ok(());
        }
        if queue.len() < window.div_ceil(2) {
            while queue.len() < window {
                let Some(index) = take() else { break };
                queue.push_back(index);
            }
        }
        let Some(&index) = queue.front() else {
            break Ok(());
        };
        if worker.is_none() {
            match Worker::start(ctx, runner, job.name, job.points_hash) {
                Ok(w) => worker = Some(w),
                Err(e) => break Err(e),
            }
            sent = 0;
        }
        let Some(w) = worker.as_mut() else {
            break Ok(());
        };
        if sent < queue.len() {
            if sent == 0 {
                began = Instant::now();
                mark = w.stderr.mark();
            }
            w.send(queue.range(sent..).copied());
            sent = queue.len();
        }
        let deadline = runner.timeout.map(|t| began + t);
        let answer = w.answer(index, deadline);
        queue.pop_front();
        sent -= 1;
        let now = Instant::now();
        let took = now - began;
        match answer {
            Ok((outcome, last)) => {
                finished(index, outcome);
                window = if took < FAST {
                    (window * 2).min(MAX_WINDOW)
                } else {
                    1
                };
                if last {
                    if let Some(w) = worker.take() {
                        w.finish();
                    }
                    sent = 0;
                }
            }
            Err(no) => {
                let reason = match no {
                    NoAnswer::TimedOut => format!(
                        "timed out after {} s (--timeout); its worker process was killed",
                        runner.timeout.map_or(0.0, |t| t.as_secs_f64())
                    ),
                    NoAnswer::Failed(reason) => reason,
                };
                let log = process::last_lines(&w.stderr.since(mark));
                finished(
                    index,
                    Outcome::new(Err(format!("{reason}{log}")), took.as_secs_f64()),
                );
                worker = None;
                sent = 0;
                window = 1;
            }
        }
        began = now;
        if let Some(w) = &worker {
            mark = w.stderr.mark();
        }
    };
    if let Some(w) = worker {
        w.finish();
    }
    result
}

/// In a worker process, at its sweep: checks the points' hash `points_hash` (of
/// `count` points) against the supervisor's. Then it computes the points whose indices
/// come on standard input, answering each with its outcome, until the input ends. The caller then ends the script ([`Context::stop`] with
/// [`crate::context::Early::Served`]).
pub fn serve(
    ctx: &Context,
    serve: &Serve,
    points_hash: &str,
    count: usize,
    mut compute: impl FnMut(usize) -> Outcome,
) -> RhaiResultOf<()> {
    if points_hash != serve.points_hash {
        return Err(fail(format!(
            "sweep {}: the worker process made other points than the supervisor (hash {points_hash}, not {}): a script must make the same points every time it runs (no clock, no random numbers in them)",
            serve.sweep, serve.points_hash
        )));
    }
    // One write per answer: the supervisor reads whole lines.
    let answer = |line: String| -> RhaiResultOf<()> {
        let mut out = serve.answers.lock().unwrap_or_else(|e| e.into_inner());
        out.write_all(line.as_bytes())
            .and_then(|()| out.flush())
            .map_err(|e| fail(format!("cannot answer the supervisor: {e}")))
    };
    answer("ready\n".to_string())?;
    for line in std::io::stdin().lock().lines() {
        let line = line.map_err(|e| fail(format!("cannot read from the supervisor: {e}")))?;
        let index = line
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|&i| i < count)
            .ok_or_else(|| fail(format!("the supervisor asked for point \"{line}\"")))?;
        let outcome = compute(index);
        let json = serde_json::to_string(&outcome)
            .map_err(|e| fail(format!("point {index}: cannot encode its outcome: {e}")))?;
        let last = ctx.fmu_fatal();
        answer(format!(
            "{} {index} {json}\n",
            if last { "last" } else { "done" }
        ))?;
        if last {
            break;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sandbox::Sandbox;

    /// A worker that made other points than its supervisor (a script that is not
    /// deterministic) refuses to compute any, before it says it is ready.
    #[test]
    fn other_points_are_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let sandbox = Sandbox {
            script_dir: tmp.path().to_path_buf(),
            lib_dir: None,
            results: tmp.path().to_path_buf(),
        };
        let ctx =
            Context::new(std::path::Path::new("s.rhai"), sandbox, Default::default()).unwrap();
        let answers = tmp.path().join("answers");
        let points = [serde_json::json!({"n": 1}), serde_json::json!({"n": 2})];
        let hash = |n: usize| crate::records::points_hash(&points[..n]);
        let serve = Serve {
            sweep: "s".into(),
            points_hash: hash(1),
            results: tmp.path().to_path_buf(),
            answers: Mutex::new(std::fs::File::create(&answers).unwrap()),
        };
        let e = super::serve(&ctx, &serve, &hash(2), 2, |_| panic!("computed a point"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sweep s: the worker process made other points than the supervisor")
                && e.contains("a script must make the same points every time it runs"),
            "{e}"
        );
        assert_eq!(std::fs::read_to_string(&answers).unwrap(), "");
        assert_eq!(
            ctx.early(),
            None,
            "a refusal is an error, not the end of its work"
        );
    }
}
