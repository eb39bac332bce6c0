//! The runner's fixtures checked against FMPy, the reference importer: the C FMU and
//! the PythonFMU FMU are valid and simulate, their results are what their equations
//! say, and each broken FMU is broken for the reason it claims.
//!
//! These tests need the venv's Python with FMPy and fail (never skip) without it.

use std::path::Path;

use e2e::fixtures::{self, lag, BadFmu, Experiment, Table};

#[test]
fn lag_fmu_is_valid_for_fmpy() {
    let problems = fixtures::fmpy_validate(&fixtures::lag_fmu());
    assert!(
        problems.is_empty(),
        "fmpy.validate_fmu(Lag.fmu): {problems:#?}"
    );
}

#[test]
fn lag_fmu_in_fmpy_matches_its_closed_form_and_its_recursion() {
    let (k, t_const, y0, u) = (2.0, 0.5, 0.25, 1.0);
    let r = fixtures::fmpy_simulate(
        &fixtures::lag_fmu(),
        &Experiment {
            start_time: 0.0,
            stop_time: 5.0,
            step: Some(0.1),
            start_values: &[("k", k), ("T", t_const), ("y0", y0), ("u", u)],
            validate: true,
            ..Default::default()
        },
    );
    let time = r.column("time");
    let y = r.column("y");
    assert_eq!(time.len(), 51, "0..5 s in steps of 0.1 s: 51 rows");
    assert_eq!(y[0], y0);

    // 1. The continuous solution. The exact discretisation is exact in real arithmetic
    // for a constant input, so only rounding separates the two: each step adds a few
    // ulps (~1e-16 for |y| ≤ 2) and the contraction a = exp(-h/T) < 1 damps old
    // errors, so 50 steps stay below ~1e-14. 1e-12 absolute leaves a 100× margin and
    // would still catch an explicit-Euler slip (error ~1e-2).
    for (i, (&ti, &yi)) in time.iter().zip(&y).enumerate() {
        let exact = lag::closed_form(ti, u, k, t_const, y0);
        assert!(
            (yi - exact).abs() <= 1e-12,
            "row {i}: t={ti} y={yi} closed form {exact}"
        );
    }

    // 2. The discrete recursion with FMPy's own step sizes: bit for bit (same IEEE
    // operations in the same order, same libm exp).
    let mut expected = y0;
    for (i, h) in fixtures::steps(&time).into_iter().enumerate() {
        expected = lag::step(expected, u, k, t_const, h);
        assert_eq!(y[i + 1], expected, "row {}: y", i + 1);
    }

    // The Integer and Boolean outputs.
    let n = r.column("n");
    let high = r.column("high");
    for i in 0..time.len() {
        assert_eq!(n[i], i as f64, "n counts the steps");
        assert_eq!(
            high[i],
            f64::from(u8::from(y[i] > lag::THRESHOLD)),
            "row {i}: high"
        );
    }
}

#[test]
fn lag_fmu_refuses_a_variable_step_size_in_fmpy() {
    // FMPy shortens the last step to hit a stop time that is not on the grid only when
    // canHandleVariableCommunicationStepSize is set; Lag does not declare it, so FMPy
    // stops at the last full step instead of calling fmi2DoStep with another size.
    let r = fixtures::fmpy_simulate(
        &fixtures::lag_fmu(),
        &Experiment {
            start_time: 0.0,
            stop_time: 1.05,
            step: Some(0.1),
            validate: true,
            ..Default::default()
        },
    );
    let time = r.column("time");
    assert!(
        (time.last().unwrap() - 1.0).abs() < 1e-12,
        "last time {:?}",
        time.last()
    );
}

#[test]
fn lag_quirky_fmu_runs_in_fmpy_without_validation() {
    let fmu = fixtures::lag_quirky_fmu();
    let problems = fixtures::fmpy_validate(&fmu);
    assert!(
        !problems.is_empty(),
        "the quirky description should not be schema-valid"
    );
    let r = fixtures::fmpy_simulate(
        &fmu,
        &Experiment {
            start_time: 0.0,
            stop_time: 1.0,
            step: Some(0.1),
            start_values: &[("u", 1.0)],
            validate: false,
            ..Default::default()
        },
    );
    let y = r.column("y");
    // Default parameters T = k = 1, y0 = 0; tolerance as in the test above.
    assert!(
        (y[10] - lag::closed_form(1.0, 1.0, 1.0, 1.0, 0.0)).abs() <= 1e-12,
        "y(1) = {}",
        y[10]
    );
}

/// The Oscillator's update, written like `Oscillator.do_step` (same operations, same
/// order, so bit-identical in IEEE doubles).
fn oscillator(time: &[f64], force: impl Fn(usize) -> f64) -> (Vec<f64>, Vec<f64>) {
    let (m, c, d) = (1.0_f64, 4.0_f64, 0.4_f64);
    let (mut x, mut v) = (1.0_f64, 0.0_f64);
    let (mut xs, mut vs) = (vec![x], vec![v]);
    for (i, h) in fixtures::steps(time).into_iter().enumerate() {
        v += h * (force(i) - c * x - d * v) / m;
        x += h * v;
        xs.push(x);
        vs.push(v);
    }
    (xs, vs)
}

#[test]
fn python_fmu_simulates_in_fmpy() {
    let fmu = fixtures::python_fmu();
    let r = fixtures::fmpy_simulate(
        &fmu,
        &Experiment {
            start_time: 0.0,
            stop_time: 2.0,
            step: Some(0.01),
            validate: true,
            ..Default::default()
        },
    );
    let time = r.column("time");
    assert_eq!(time.len(), 201);
    let (xs, vs) = oscillator(&time, |_| 0.0);
    // Exact: the FMU runs the same double-precision operations in Python.
    assert_eq!(r.column("x"), xs);
    assert_eq!(r.column("v"), vs);
    assert_eq!(
        r.column("steps"),
        (0..201).map(f64::from).collect::<Vec<_>>()
    );
    // And it oscillates: period 2π/√(c/m − (d/2m)²) ≈ 3.15 s, so x changes sign once
    // in 2 s (near a quarter period, 0.79 s).
    let x = r.column("x");
    assert!(
        x[70] > 0.0 && x[90] < 0.0,
        "x(0.7) = {}, x(0.9) = {}",
        x[70],
        x[90]
    );
}

#[test]
fn each_broken_fmu_is_broken_for_its_stated_reason_in_fmpy_too() {
    // Only where FMPy's behaviour tells the reasons apart: FMPy runs FMI 1.0 and 3.0
    // FMUs and sanitises zip-slip names itself, so those are checked by their
    // content below instead.
    let cases: [(BadFmu, &[&str]); 6] = [
        (BadFmu::NotAZip, &["zip"]),
        (BadFmu::NoModelDescription, &["modelDescription.xml"]),
        (BadFmu::ModelExchangeOnly, &["CoSimulation"]),
        (BadFmu::MissingSymbol, &[lag::OMITTED_FUNCTION]),
        (BadFmu::GuidMismatch, &["GUID mismatch", lag::WRONG_GUID]),
        (
            BadFmu::MissingResource,
            &["cannot read the resource file", "lag.txt"],
        ),
    ];
    for (kind, words) in cases {
        let err = fixtures::fmpy_error(&fixtures::bad_fmu(kind));
        for w in words {
            assert!(
                err.contains(w),
                "{kind:?}: FMPy's error lacks {w:?}:\n{err}"
            );
        }
    }
}

fn entry_names(fmu: &Path) -> Vec<String> {
    let f = std::fs::File::open(fmu).unwrap();
    let zip = zip::ZipArchive::new(f).unwrap();
    zip.file_names().map(|n| n.unwrap().into_owned()).collect()
}

#[test]
fn broken_fmus_contain_what_they_claim() {
    // Each zip-slip FMU: a complete Lag FMU plus its one kind of malicious entry.
    let escaping = |n: &str| n.starts_with('/') || n.split('/').any(|p| p == "..");
    for kind in BadFmu::ZIP_SLIP {
        let names = entry_names(&fixtures::bad_fmu(kind));
        let entry = kind.malicious_entry().unwrap();
        for want in [
            "modelDescription.xml",
            "binaries/linux64/Lag.so",
            "resources/lag.txt",
            entry,
        ] {
            assert!(
                names.iter().any(|n| n == want),
                "{kind:?} lacks {want:?}: {names:?}"
            );
        }
        let bad: Vec<_> = names.iter().filter(|n| escaping(n)).collect();
        match kind {
            BadFmu::ZipSlipSymlink => assert!(bad.is_empty(), "{names:?}"),
            _ => assert_eq!(bad, [entry], "{kind:?}: one escaping entry only"),
        }
    }
    let f = std::fs::File::open(fixtures::bad_fmu(BadFmu::ZipSlipSymlink)).unwrap();
    let mut zip = zip::ZipArchive::new(f).unwrap();
    let mut links = Vec::new();
    for i in 0..zip.len() {
        let entry = zip.by_index(i).unwrap();
        if entry.is_symlink() {
            links.push(entry.name().unwrap().into_owned());
        }
    }
    assert_eq!(links, [fixtures::ZIP_SLIP_SYMLINK]);

    let names = entry_names(&fixtures::bad_fmu(BadFmu::MissingBinary));
    assert!(names.iter().all(|n| !n.ends_with(".so")), "{names:?}");

    let md = |kind| {
        let f = std::fs::File::open(fixtures::bad_fmu(kind)).unwrap();
        let mut zip = zip::ZipArchive::new(f).unwrap();
        std::io::read_to_string(zip.by_name("modelDescription.xml").unwrap()).unwrap()
    };
    assert!(md(BadFmu::Fmi1).contains("fmiVersion=\"1.0\""));
    assert!(md(BadFmu::Fmi3).contains("fmiVersion=\"3.0\""));
    assert!(!md(BadFmu::ModelExchangeOnly).contains("<CoSimulation"));

    // All exist, with distinct names.
    let mut seen = std::collections::HashSet::new();
    for kind in BadFmu::ALL {
        let p = fixtures::bad_fmu(kind);
        assert!(p.is_file(), "{}", p.display());
        assert!(seen.insert(p.file_name().unwrap().to_owned()));
    }
}

#[test]
fn fixtures_are_cached() {
    let a = fixtures::lag_fmu();
    let t = std::fs::metadata(&a).unwrap().modified().unwrap();
    let b = fixtures::lag_fmu();
    assert_eq!(a, b);
    assert_eq!(std::fs::metadata(&b).unwrap().modified().unwrap(), t);
    let table = Table {
        names: vec!["time".into()],
        rows: vec![vec![0.0]],
    };
    assert_eq!(table.column("time"), vec![0.0]);
}

/// Instantiates the Lag binary directly (through the runner's raw FMI layer) with a
/// given resource location; returns whether it succeeded and what it logged.
fn instantiate_lag(resource_location: &str) -> (bool, String) {
    use std::ffi::CString;
    let fmu = runner::Fmu::load(fixtures::lag_fmu()).expect("load Lag.fmu");
    let lib = fmu.library();
    let callbacks = runner::fmi::Callbacks::new();
    let name = CString::new("uri-test").unwrap();
    let guid = CString::new(lag::GUID).unwrap();
    let location = CString::new(resource_location).unwrap();
    // SAFETY: FMI 2.0 calling sequence with valid NUL-terminated strings and callbacks
    // that outlive the instance.
    let c = unsafe {
        (lib.instantiate)(
            name.as_ptr(),
            fmi2::abi::CO_SIMULATION,
            guid.as_ptr(),
            location.as_ptr(),
            callbacks.as_ptr(),
            fmi2::abi::FALSE,
            fmi2::abi::FALSE,
        )
    };
    let ok = !c.is_null();
    if ok {
        // SAFETY: c came from fmi2Instantiate of this library.
        unsafe { (lib.free_instance)(c) };
    }
    let log = callbacks
        .lines()
        .iter()
        .map(|l| l.to_string())
        .collect::<Vec<_>>()
        .join("\n");
    (ok, log)
}

#[test]
fn lag_accepts_every_form_of_file_uri_and_refuses_the_rest() {
    let fmu = runner::Fmu::load(fixtures::lag_fmu()).expect("load Lag.fmu");
    let res = fmu.dir().join("resources");
    let res = res.to_str().unwrap();
    assert!(res.starts_with('/'));
    let escaped = res.replacen("resources", "re%73ources", 1);
    for uri in [
        format!("file:{res}"),
        format!("file:{res}/"),
        format!("file://{res}"),
        format!("file://localhost{res}"),
        format!("file://{escaped}"),
    ] {
        let (ok, log) = instantiate_lag(&uri);
        assert!(ok, "{uri} refused:\n{log}");
        assert!(
            log.contains(&format!("read resource {res}/lag.txt")),
            "{uri}:\n{log}"
        );
    }
    for (uri, why) in [
        (
            "http://example.com/resources".to_string(),
            "not a file: URI",
        ),
        (format!("file://otherhost{res}"), "remote host"),
        ("file:relative/resources".to_string(), "not absolute"),
        (format!("file://{res}%2"), "malformed %-escape"),
        (
            "file:///no/such/folder".to_string(),
            "cannot read the resource file /no/such/folder/lag.txt",
        ),
    ] {
        let (ok, log) = instantiate_lag(&uri);
        assert!(!ok, "{uri} accepted");
        assert!(log.contains(why), "{uri}: expected {why:?} in:\n{log}");
    }
}
