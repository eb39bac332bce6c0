//! `runner`: inspect and simulate FMI 2.0 and 3.0 Co-Simulation FMUs and connected
//! systems.

mod cache;
mod isolated;
mod merge;
mod shard;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use clap::{Parser, Subcommand};
use runner::model::{VarType, Variable};
use runner::results::CsvWriter;
use runner::sim::{Algorithm, Experiment, Record, Simulation, System};
use runner::system_file::SystemFile;
use runner::value::parse_assignment;
use runner::{xml_name, Fmu, InstanceOptions};

mod scenario;

#[derive(Parser)]
#[command(
    version,
    about = "Runs FMI 2.0 and 3.0 Co-Simulation FMUs and systems of connected FMUs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Shows an FMU's variables, capabilities and default experiment.
    Info { fmu: PathBuf },
    /// Simulates one FMU and writes its results as CSV.
    Simulate {
        fmu: PathBuf,
        /// Default: DefaultExperiment startTime, else 0.
        #[arg(long)]
        start_time: Option<f64>,
        /// Default: DefaultExperiment stopTime, else start + 1.
        #[arg(long)]
        stop_time: Option<f64>,
        /// The communication step.
        ///
        /// Default: the output interval if one is given, at which FMPy steps a
        /// Co-Simulation FMU. Else FMPy's: the DefaultExperiment stepSize, doubled while it
        /// makes more than 1000 steps, else 500 to 1000 steps of a round size.
        #[arg(long)]
        step_size: Option<f64>,
        /// How often a row is recorded. Alone, it is also the communication step (as in
        /// `fmpy simulate --output-interval`); with --step-size, a multiple of it.
        /// Default: the step size.
        #[arg(long)]
        output_interval: Option<f64>,
        /// Input signals: CSV with "time" first and one column per input variable.
        #[arg(long)]
        input: Option<PathBuf>,
        /// A start value or parameter, NAME=VALUE; may be repeated.
        #[arg(long = "start", value_name = "NAME=VALUE")]
        starts: Vec<String>,
        /// The result file. Default: NAME_out.csv for NAME.fmu.
        #[arg(long)]
        output: Option<PathBuf>,
        /// The variables to record, comma separated. Default: the outputs.
        #[arg(long, value_delimiter = ',', conflicts_with = "all_variables")]
        output_variables: Option<Vec<String>>,
        /// Record every variable (except Strings).
        #[arg(long)]
        all_variables: bool,
        /// Instantiate with loggingOn (fmi2Instantiate, fmi3InstantiateCoSimulation).
        #[arg(long)]
        debug_logging: bool,
        /// Stop the simulation after this many seconds of wall-clock time (an FMU that
        /// hangs), keeping the rows before it. Default: no limit.
        #[arg(long, value_name = "SECONDS", value_parser = scenario::seconds)]
        timeout: Option<f64>,
        /// Run the FMU in this process, not in a child process.
        ///
        /// In a child, an FMU that crashes (SIGSEGV, abort) or hangs ends with a message
        /// naming the signal and the last good time. The rows before it are kept.
        #[arg(long, conflicts_with = "timeout")]
        in_process: bool,
        /// The child of an isolated run (in this process, the timeout its parent's).
        #[arg(long, hide = true)]
        child: bool,
    },
    /// Runs a system of connected FMUs described by a JSON file.
    System {
        file: PathBuf,
        /// The result file. Default: "output" of the file, else NAME_out.csv for NAME.json.
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// Runs a scenario script (Rhai) and writes its results.
    ///
    /// Prints the script's checks, figures and verdict, and writes its CSV files,
    /// plots and summary.json into the results folder. Exit code 0 pass, 1 a check
    /// (or sweep point) failed, 2 the script stopped with an error. Sweep points run
    /// in worker processes (see --in-process), each of which runs the script again
    /// from the top up to its sweep: a script must do the same every time it runs
    /// (no clock or unseeded random numbers in its points).
    Run {
        script: PathBuf,
        #[command(flatten)]
        options: scenario::ScriptOptions,
        #[command(flatten)]
        shard: shard::ShardArgs,
        /// The results folder. Default: results/<script name> in the current folder.
        #[arg(long)]
        results: Option<PathBuf>,
        #[command(flatten)]
        hidden: scenario::Hidden,
    },
    /// Runs every scenario under a folder as a regression suite.
    ///
    /// Runs every scenario script under the folder (not those in lib/ folders),
    /// compares each with its baseline, prints a summary table, writes JUnit XML and
    /// exits non-zero on any failure.
    Test {
        dir: PathBuf,
        #[command(flatten)]
        options: scenario::ScriptOptions,
        #[command(flatten)]
        shard: shard::ShardArgs,
        /// The results root: each scenario writes into <root>/<its path>. Default:
        /// results/test in the current folder.
        #[arg(long)]
        results: Option<PathBuf>,
        /// Write the results as JUnit XML to this file.
        #[arg(long)]
        junit: Option<PathBuf>,
        #[command(flatten)]
        baseline: scenario::BaselineArgs,
        /// Write the results as one static HTML page to this file: the table, and
        /// each failed scenario with why and plots of the series that moved.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        /// Scenarios run at once, each in a process of its own (their sweeps share
        /// the cores out). Default: one per core. With --in-process, one at a time.
        #[arg(long, short = 'j', value_parser = clap::value_parser!(u64).range(1..))]
        jobs: Option<u64>,
    },
    /// Combines the results of the shards of one run into one machine's.
    ///
    /// Takes the results folders of the shards of one `runner run --shard` (or
    /// `runner test --shard`) and writes what one machine would have written: the
    /// same summary.json, CSV, plots (JUnit XML and summary table for tests) and exit
    /// code. Every shard 0..N-1 must be given once; no sweep point is recomputed.
    Merge {
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged results folder. Default: results/<script name> (results/test).
        #[arg(long)]
        results: Option<PathBuf>,
        /// Write the merged tests' JUnit XML to this file.
        #[arg(long)]
        junit: Option<PathBuf>,
        /// Write the merged tests as one static HTML page to this file.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
    },
    /// Shows or trims the cache of unpacked FMUs.
    ///
    /// The cache is $FMU_RUNNER_CACHE, else $XDG_CACHE_HOME/fmu-runner, else
    /// ~/.cache/fmu-runner; on macOS ~/Library/Caches/fmu-runner, on Windows
    /// %LOCALAPPDATA%\fmu-runner.
    Cache {
        #[command(subcommand)]
        action: cache::Action,
    },
}

fn main() -> ExitCode {
    // Before any child starts: a crashed FMU's process ends without a dialog.
    runner::process::no_crash_dialogs();
    let cli = Cli::parse();
    match cli.command {
        Command::Simulate {
            in_process: false,
            child: false,
            ref fmu,
            ref output,
            timeout,
            ..
        } => {
            let output = output.clone().unwrap_or_else(|| default_output(fmu));
            return isolated::simulate(&output, timeout);
        }
        Command::Run {
            script,
            options,
            shard,
            results,
            hidden,
        } => return scenario::run(&script, results, &options, &shard, &hidden),
        Command::Test {
            dir,
            options,
            shard,
            results,
            junit,
            baseline,
            report,
            jobs,
        } => {
            let jobs = jobs.map_or_else(
                || std::thread::available_parallelism().map_or(1, |n| n.get()),
                |j| j as usize,
            );
            return scenario::test(
                &dir,
                results,
                scenario::Outputs { junit, report },
                &options,
                &shard,
                &baseline,
                jobs,
            );
        }
        Command::Merge {
            dirs,
            results,
            junit,
            report,
        } => return merge::merge(&dirs, results, scenario::Outputs { junit, report }),
        _ => {}
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let echo = InstanceOptions {
        logging_on: false,
        echo: true,
    };
    match cli.command {
        Command::Info { fmu } => info(&Fmu::load(&fmu)?),
        Command::Simulate {
            fmu,
            start_time,
            stop_time,
            step_size,
            output_interval,
            input,
            starts,
            output,
            output_variables,
            all_variables,
            debug_logging,
            ..
        } => {
            let loaded = Arc::new(Fmu::load(&fmu)?);
            let experiment = Experiment::from_options(
                &loaded,
                start_time,
                stop_time,
                step_size,
                output_interval,
            );
            let mut system = System::new();
            system.add(loaded.model_identifier(), loaded.clone());
            for text in &starts {
                let (name, value) = parse_assignment(text)?;
                system.start_value(name, value);
            }
            if let Some(path) = &input {
                system.input_csv(path, runner::input::CsvInput::read(path)?);
            }
            system.record(match (all_variables, output_variables) {
                (true, _) => Record::All,
                (false, Some(names)) => Record::Variables(names),
                (false, None) => Record::Outputs,
            });
            system.options(InstanceOptions {
                logging_on: debug_logging,
                ..echo
            });
            let output = output.unwrap_or_else(|| default_output(&fmu));
            simulate(&output, || {
                system.start(&experiment, Algorithm::GaussSeidel)
            })
        }
        Command::Run { .. } | Command::Test { .. } | Command::Merge { .. } => Ok(()),
        Command::System { file, output } => {
            let mut sys = SystemFile::load(&file)?;
            sys.system.options(echo);
            let output = output
                .or(sys.output)
                .unwrap_or_else(|| default_output(&file));
            simulate(&output, || sys.system.start(&sys.experiment, sys.algorithm))
        }
        Command::Cache { action } => cache::run(action),
    }
}

fn default_output(input: &Path) -> PathBuf {
    let stem = input.file_stem().unwrap_or_default().to_string_lossy();
    PathBuf::from(format!("{stem}_out.csv"))
}

/// Starts the system and runs it to the end, writing rows as they come; a failed run
/// keeps `<out>.partial`, and so does a crash of this process, with every row
/// written before it (see [`CsvWriter::keep_on_crash`]). The result file is created
/// first, so an unwritable output is reported before any FMU is instantiated.
fn simulate(
    output: &Path,
    start: impl FnOnce() -> runner::Result<Simulation>,
) -> anyhow::Result<()> {
    let mut writer = CsvWriter::create(output)?;
    writer.keep_on_crash();
    let mut sim = match start() {
        Ok(sim) => sim,
        Err(e) => {
            writer.discard();
            return Err(e.into());
        }
    };
    for w in sim.warnings() {
        eprintln!("warning: {w}");
    }
    match sim.run(&mut writer) {
        // A discarded step that the FMU did not mark as terminated could not be
        // completed, and a fixed-step master cannot retry it: the experiment did not
        // reach its stop time, so the run fails, keeping its rows as partial.
        Ok(Some(stop)) if !stop.terminated => {
            let partial = writer.abandon();
            Err(anyhow::anyhow!(
                "the run stopped at t={}: {stop}\nthe results up to there are in {}",
                sim.time(),
                partial.display()
            ))
        }
        Ok(stop) => {
            let path = writer.finish()?;
            if let Some(stop) = stop {
                eprintln!("note: the run ended early at t={}: {stop}", sim.time());
            }
            eprintln!("wrote {}", path.display());
            Ok(())
        }
        Err(e) => {
            let partial = writer.abandon();
            Err(anyhow::anyhow!(
                "{e}\nthe results up to t={} are in {}",
                sim.time(),
                partial.display()
            ))
        }
    }
}

fn info(fmu: &Fmu) -> anyhow::Result<()> {
    let md = fmu.model_description();
    let cs = fmu.co_simulation();
    let yes = |b: Option<bool>| if b == Some(true) { "yes" } else { "no" };
    println!("Model          {}", md.model_name);
    if let Some(d) = &md.description {
        println!("Description    {d}");
    }
    println!("FMI version    {}", md.fmi_version);
    match md.version {
        runner::FmiVersion::Fmi2 => println!("GUID           {}", md.guid),
        runner::FmiVersion::Fmi3 => println!("Token          {}", md.guid),
    }
    println!("Identifier     {}", cs.model_identifier);
    if let Some(t) = &md.generation_tool {
        println!("Generated by   {t}");
    }
    if let Some(t) = &md.generation_date_and_time {
        println!("Generated on   {t}");
    }
    println!("Binary         {}", fmu.library().path().display());
    if let Some(p) = runner::python::loaded() {
        println!(
            "Python         {} (Python {}; {} loaded for the binary)",
            p.python.display(),
            p.version,
            p.library.display()
        );
    }
    println!();
    println!("Capabilities (Co-Simulation)");
    println!(
        "  variable communication step size  {}",
        yes(cs.can_handle_variable_communication_step_size)
    );
    println!(
        "  get and set FMU state             {}",
        yes(cs.can_get_and_set_fmu_state)
    );
    println!(
        "  serialize FMU state               {}",
        yes(cs.can_serialize_fmu_state)
    );
    println!(
        "  interpolate inputs                {}",
        yes(cs.can_interpolate_inputs)
    );
    println!(
        "  directional derivatives           {}",
        yes(cs.provides_directional_derivative)
    );
    println!(
        "  only one instance per process     {}",
        yes(cs.can_be_instantiated_only_once_per_process)
    );
    println!(
        "  needs execution tool              {}",
        yes(cs.needs_execution_tool)
    );
    println!();
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| v.to_string());
    let d = md.default_experiment.unwrap_or_default();
    println!(
        "Default experiment  start {}  stop {}  step {}  tolerance {}",
        opt(d.start_time),
        opt(d.stop_time),
        opt(d.step_size),
        opt(d.tolerance)
    );
    println!();
    println!("Variables ({})", md.variables().len());
    let header = [
        "name",
        "causality",
        "variability",
        "type",
        "unit",
        "start",
        "description",
    ];
    let rows: Vec<[String; 7]> = md.variables().iter().map(variable_row).collect();
    let mut widths = header.map(str::len);
    for row in &rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let print = |cells: &[String]| {
        let line: Vec<String> = cells
            .iter()
            .zip(widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect();
        println!("  {}", line.join("  ").trim_end());
    };
    print(&header.map(String::from));
    for row in &rows {
        print(row);
    }
    Ok(())
}

fn variable_row(v: &Variable) -> [String; 7] {
    let dims: Vec<String> = v
        .dimensions
        .iter()
        .map(|d| d.map_or("?".to_string(), |n| n.to_string()))
        .collect();
    [
        v.name.clone(),
        xml_name(v.causality),
        xml_name(v.variability),
        if dims.is_empty() {
            v.type_name.to_string()
        } else {
            format!("{}[{}]", v.type_name, dims.join(","))
        },
        v.unit.clone().unwrap_or_default(),
        start_text(v),
        v.description.clone().unwrap_or_default(),
    ]
}

/// The start value as the result files write numbers.
fn start_text(v: &Variable) -> String {
    let text = v.start.clone().unwrap_or_default();
    if v.var_type != VarType::Float64 {
        return text;
    }
    // Each number (several for an array) as the result files write it.
    let numbers: Option<Vec<String>> = text
        .split_whitespace()
        .map(|t| {
            let x = t.parse::<f64>().ok()?;
            let mut out = Vec::new();
            let _ = runner::results::write_number(&mut out, x);
            Some(String::from_utf8_lossy(&out).into_owned())
        })
        .collect();
    numbers.map_or(text, |n| n.join(" "))
}
