//! The runner importing FMI 3.0 Co-Simulation FMUs. Our models are packed as FMI 3.0 in
//! `target/fmu/fmi3/`, the same binaries as the FMI 2.0 ones under FMI 3.0's platform
//! tuples. They run in `runner info`, `simulate` and `system`, in a script, and mixed with
//! the FMI 2.0 Engine in one system. Also what the runner refuses of FMI 3.0, by name. (Float64
//! arrays, which none of our models has, are recorded as FMPy writes them: see the CSV
//! writer's unit test, and the third-party Lag3 fixture's test.)
//!
//! The bounds: both importers make the same calls with the same arguments on the same time
//! grid, and the FMU does all the arithmetic. So the results are bit for bit those of FMPy
//! (FMI 3.0) and those of the runner on the FMI 2.0 packing.
//!
//! Needs the venv's FMPy for the FMPy comparison; fails (never skips) without it.

use std::path::{Path, PathBuf};

use e2e::fixtures::{self, compare, output_text, runner_cmd, Bound, Experiment, Table};
use e2e::fmu3;
use fmi3::md::{Causality, Dimension, ModelDescription, ModelVariable, VarType, Variable};

/// `runner simulate FMU ARGS` into a temporary CSV: its text, and the runner's
/// stdout + stderr. Panics unless it succeeds.
fn simulate_text(fmu: &Path, args: &[&str]) -> (String, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let (status, stdout, stderr) = output_text(&mut fixtures::simulate_cmd(fmu, args, &out));
    assert!(status.status.success(), "{stdout}\n{stderr}");
    (std::fs::read_to_string(&out).unwrap(), stderr)
}

#[test]
fn info_shows_the_fmi3_description() {
    let (status, stdout, stderr) = output_text(runner_cmd().arg("info").arg(fmu3("Engine")));
    assert!(status.status.success(), "{stdout}\n{stderr}");
    for want in [
        "FMI version    3.0",
        "Token          {",
        "Identifier     Engine",
        "binaries/x86_64-linux/Engine.so",
        "variable communication step size  yes",
        "Default experiment  start 0  stop 10  step 0.01",
    ] {
        assert!(stdout.contains(want), "{want:?} missing:\n{stdout}");
    }
    // Types as FMI 3.0 names them, the independent variable listed first.
    let row = |name: &str| {
        stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no row {name}:\n{stdout}"))
            .split_whitespace()
            .take(4)
            .collect::<Vec<_>>()
            .join(" ")
    };
    assert_eq!(row("time"), "time independent continuous Float64");
    assert_eq!(row("throttle"), "throttle input continuous Float64");
    assert_eq!(row("bench"), "bench parameter fixed Boolean");
    assert_eq!(row("torque"), "torque output continuous Float64");
}

#[test]
fn simulate_equals_fmpy_bit_for_bit() {
    let e = Experiment {
        stop_time: 3.0,
        step: Some(0.01),
        start_values: &[("throttle", 0.5), ("e_n", 0.5), ("bench", 1.0)],
        validate: true,
        ..Default::default()
    };
    let (runner, fmpy) = fixtures::simulate_both(&fmu3("Engine"), &e);
    assert_eq!(runner.rows.len(), 301);
    let outputs: Vec<&str> = runner.names[1..].iter().map(String::as_str).collect();
    assert!(
        outputs.contains(&"torque") && outputs.contains(&"n"),
        "{outputs:?}"
    );
    compare("Engine (FMI 3.0)", &runner, &fmpy, &outputs, Bound::Exact);
}

#[test]
fn fmi3_and_fmi2_packings_give_the_same_csv() {
    // The same binary code behind both ABIs: the same bytes in the result file,
    // Booleans and Integers (Crash's mode) included.
    let args = [
        "--stop-time",
        "2",
        "--step-size",
        "0.001",
        "--output-interval",
        "0.1",
        "--start",
        "bench=false",
        "--start",
        "speed=300",
        "--all-variables",
    ];
    let (three, _) = simulate_text(&fmu3("Engine"), &args);
    let (two, _) = simulate_text(&e2e::fmu("Engine"), &args);
    assert_eq!(three, two);
    let (three, _) = simulate_text(&fmu3("Crash"), &["--all-variables"]);
    let (two, _) = simulate_text(&e2e::fmu("Crash"), &["--all-variables"]);
    assert_eq!(three, two);
}

#[test]
fn a_step_that_asks_to_terminate_ends_the_run_as_in_fmi2() {
    // Crash's record ends at 0.16 s: its FMI 3.0 fmi3DoStep answers fmi3OK with
    // terminateSimulation, where FMI 2.0 answers fmi2Discard and fmi2Terminated;
    // either way the run ends there, cleanly, with the rows before it.
    let args = ["--stop-time", "1", "--step-size", "0.008"];
    let (three, log3) = simulate_text(&fmu3("Crash"), &args);
    let (two, log2) = simulate_text(&e2e::fmu("Crash"), &args);
    assert_eq!(three, two);
    let last = three.lines().last().unwrap();
    assert!(last.starts_with("0.16,"), "{last}");
    for log in [&log3, &log2] {
        assert!(
            log.contains("the run ended early at t=0.16") && log.contains("asked to terminate"),
            "{log}"
        );
    }
    assert!(log2.contains("discarded the step from t=0.16"), "{log2}");
    assert!(log3.contains("completed the step from t=0.16"), "{log3}");
    assert!(
        log3.contains("[fmi3OK]") && log3.contains("fmi3DoStep"),
        "{log3}"
    );
}

/// `scenarios/two_engines.json` with the driven engine from `flexible` (a path).
fn two_engines(dir: &Path, bench: &Path, flexible: &Path) -> Table {
    let text = std::fs::read_to_string(e2e::workspace_root().join("scenarios/two_engines.json"))
        .unwrap()
        .replacen(
            "\"../target/fmu/Engine.fmu\"",
            &format!("{:?}", bench.to_str().unwrap()),
            1,
        )
        .replacen(
            "\"../target/fmu/Engine.fmu\"",
            &format!("{:?}", flexible.to_str().unwrap()),
            1,
        );
    let file = dir.join(format!("two_engines_{}.json", std::process::id()));
    std::fs::write(&file, text).unwrap();
    fixtures::runner_system(&file, &dir.join("out.csv")).0
}

#[test]
fn a_system_mixes_fmi2_and_fmi3_engines() {
    let dir = tempfile::tempdir().unwrap();
    let (two, three) = (e2e::fmu("Engine"), fmu3("Engine"));
    let mixed = two_engines(dir.path(), &two, &three);
    let reversed = two_engines(dir.path(), &three, &two);
    let all_fmi2 = two_engines(dir.path(), &two, &two);
    assert_eq!(mixed.rows.len(), 1201);
    // Under Gauss–Seidel the driven engine sees the bench's speed of the same step.
    assert_eq!(
        mixed.column("bench.crank_speed"),
        mixed.column("flexible.crank_speed")
    );
    assert_eq!(mixed, all_fmi2);
    assert_eq!(reversed, all_fmi2);
}

#[test]
fn a_script_mixes_fmi2_and_fmi3_engines() {
    // The script loads the FMI 3.0 Engine by path (from its own folder) and the
    // FMI 2.0 one by name, and connects them. It checks the driven engine's torque
    // against the same system of two FMI 2.0 Engines.
    let script = r#"
fn two(flexible) {
    let sys = system();
    sys.add("bench", "Engine");
    sys.add("flexible", flexible);
    sys.set("flexible.bench", false);
    sys.set("flexible.e_n", 0.3);
    sys.set("flexible.throttle", 0.6);
    sys.connect("bench.crank_speed", "flexible.speed");
    sys.stop_time = 3.0;
    sys.step_size = 0.01;
    sys.run()
}
let mixed = two("fmi3/Engine.fmu");
let same = two("Engine");
let a = mixed.series("flexible.torque");
let b = same.series("flexible.torque");
let differing = 0;
for i in 0..a.len() { if a[i] != b[i] { differing += 1; } }
check("the FMI 3.0 Engine drives as the FMI 2.0 one does", differing == 0 && a.len() == 301,
      #{ rows: a.len(), differing: differing });
"#;
    let engine = std::fs::read(fmu3("Engine")).unwrap();
    let ran = e2e::scenario::run_files(
        &[
            ("mixed.rhai", script.as_bytes()),
            ("fmi3/Engine.fmu", &engine),
        ],
        &[],
    );
    ran.assert_passed();
}

/// The FMI 3.0 Engine unpacked into `dir`, its description read into `fmi3::md`'s
/// structs, changed by `edit` and written back. The binary never hears of a variable
/// added: the runner refuses such variables before the first call.
fn engine_edited(dir: &Path, edit: impl FnOnce(&mut ModelDescription)) -> PathBuf {
    let bytes = std::fs::read(fmu3("Engine")).unwrap();
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let out = dir.join("Engine");
    archive.extract(&out).unwrap();
    let path = out.join("modelDescription.xml");
    let mut md = ModelDescription::from_xml(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut md);
    std::fs::write(&path, md.to_xml().unwrap()).unwrap();
    out
}

/// An output variable of type `ty` named `name`, with the array dimensions `dims`.
fn output(ty: VarType, name: &str, value_reference: u32, dims: &[Dimension]) -> ModelVariable {
    ModelVariable::new(
        ty,
        Variable {
            name: name.into(),
            value_reference,
            causality: Some(Causality::Output),
            dimensions: dims.to_vec(),
            ..Default::default()
        },
    )
}

/// A `<Dimension>` of fixed size `n`.
fn fixed(n: u64) -> Dimension {
    Dimension {
        start: Some(n),
        ..Default::default()
    }
}

#[test]
fn a_float64_array_is_recorded_as_fmpy_writes_it() {
    // The Engine's outputs torque and power declared as arrays of one element: the
    // binary answers fmi3GetFloat64 for them as before (one value reference, one
    // value), and the runner reads them through its array path. Their CSV column is
    // FMPy's, the array's name with its elements space-separated (here one), and the
    // numbers are those of the scalar run.
    let dir = tempfile::tempdir().unwrap();
    let fmu = engine_edited(dir.path(), |md| {
        let mut edited = 0;
        for v in &mut md.model_variables.variables {
            if ["torque", "power"].contains(&v.name()) {
                assert_eq!(v.var_type(), VarType::Float64);
                v.variable_mut().dimensions.push(fixed(1));
                edited += 1;
            }
        }
        assert_eq!(edited, 2, "torque and power");
    });
    let args = ["--stop-time", "1", "--output-variables", "n,torque,power"];
    let (arrays, _) = simulate_text(&fmu, &args);
    let (scalars, _) = simulate_text(&fmu3("Engine"), &args);
    assert!(
        arrays.starts_with("\"time\",\"n\",\"torque\",\"power\"\n"),
        "{arrays}"
    );
    assert_eq!(arrays, scalars);
    // runner info gives the dimensions.
    let (status, stdout, stderr) = output_text(runner_cmd().arg("info").arg(&fmu));
    assert!(status.status.success(), "{stderr}");
    assert!(stdout.contains("Float64[1]"), "{stdout}");
}

#[test]
fn other_arrays_and_types_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let sized_by_9003 = Dimension {
        value_reference: Some(9003),
        ..Default::default()
    };
    let fmu = engine_edited(dir.path(), |md| {
        md.model_variables.variables.extend([
            output(VarType::Int32, "counts", 9000, &[fixed(3)]),
            output(VarType::Float32, "gain32", 9001, &[]),
            output(VarType::Float64, "sized", 9002, &[sized_by_9003]),
        ]);
    });
    let out = dir.path().join("out.csv");
    let refused = |args: &[&str]| {
        let (status, stdout, stderr) = output_text(&mut fixtures::simulate_cmd(&fmu, args, &out));
        assert!(!status.status.success(), "{stdout}\n{stderr}");
        stderr
    };
    // The default recording (every output, as FMPy's) leaves them out with a note:
    // the runner records Float64 arrays of fixed size and scalars of its types.
    let (status, stdout, stderr) =
        output_text(&mut fixtures::simulate_cmd(&fmu, &[] as &[&str], &out));
    assert!(status.status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("not recorded: counts, gain32, sized"),
        "{stderr}"
    );
    let header = std::fs::read_to_string(&out).unwrap();
    let header = header.lines().next().unwrap();
    assert!(
        header.contains("\"torque\"") && !header.contains("counts") && !header.contains("gain32"),
        "{header}"
    );
    // Asked for by name, each is refused, with why.
    let e = refused(&["--output-variables", "counts"]);
    assert!(
        e.contains("\"counts\"") && e.contains("array variable (Int32 [3])"),
        "{e}"
    );
    let e = refused(&["--output-variables", "gain32"]);
    assert!(
        e.contains("\"gain32\"") && e.contains("of type Float32"),
        "{e}"
    );
    // A Float64 array sized by a structural parameter.
    let e = refused(&["--output-variables", "sized"]);
    assert!(
        e.contains("\"sized\"") && e.contains("(Float64 [?])"),
        "{e}"
    );
    // An array cannot be connected, set or tested.
    let e = refused(&["--output-variables", "torque", "--start", "counts=1"]);
    assert!(
        e.contains("\"counts\"") && e.contains("scalar variables only"),
        "{e}"
    );
    // `runner info` lists them; the scalar outputs still run.
    let (status, stdout, _) = output_text(runner_cmd().arg("info").arg(&fmu));
    assert!(status.status.success());
    assert!(
        stdout.contains("Int32[3]") && stdout.contains("Float32") && stdout.contains("Float64[?]"),
        "{stdout}"
    );
    let (text, _) = simulate_text(
        &fmu,
        &["--output-variables", "torque,n", "--stop-time", "1"],
    );
    assert!(text.starts_with("\"time\",\"torque\",\"n\"\n"), "{text}");
}
