//! The runner's fixtures checked against FMPy, the reference importer: the C FMU and
//! the PythonFMU FMU are valid and simulate, their results are what their equations
//! say, and each broken FMU is broken for the reason it claims.
//!
//! These tests need the venv's Python with FMPy and fail (never skip) without it.

use std::path::Path;

use e2e::fixtures::{self, lag, BadFmu, Experiment};

#[test]
fn lag_fmu_is_valid_for_fmpy() {
    let problems = fixtures::fmpy_validate(&fixtures::lag_fmu());
    assert!(
        problems.is_empty(),
        "fmpy.validate_fmu(Lag.fmu): {problems:#?}"
    );
}

/// The fixtures whose descriptions are derived from Lag's through `fmi2::md` are as
/// schema-valid as Lag's own.
#[test]
fn gain_and_misbehave_are_valid_for_fmpy() {
    for fmu in [fixtures::gain_fmu(), fixtures::misbehave_fmu()] {
        let problems = fixtures::fmpy_validate(&fmu);
        assert!(
            problems.is_empty(),
            "fmpy.validate_fmu({}): {problems:#?}",
            fmu.display()
        );
    }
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

    // 1. The continuous solution. The exact discretisation is exact in real arithmetic for
    //    a constant input, so only rounding separates the two. Each step adds a few ulps
    //    (~1e-16 for |y| ≤ 2), and the contraction a = exp(-h/T) < 1 damps old errors, so
    //    50 steps stay below ~1e-14. 1e-12 absolute leaves a 100× margin and would still
    //    catch an explicit-Euler slip (error ~1e-2).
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
fn fmpy_does_not_shorten_lags_last_step() {
    // FMPy shortens the last step to hit a stop time that is not on the grid only when
    // canHandleVariableCommunicationStepSize is set. Lag does not declare it, so FMPy stops at
    // the last full step instead of calling fmi2DoStep with another size. That gives 11 rows,
    // exactly its grid n·0.1, the last at 1.0 (10·0.1 rounds to 1 exactly).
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
    let grid: Vec<f64> = (0..11).map(|n| f64::from(n) * 0.1).collect();
    assert_eq!(time, grid);
    assert_eq!(time.last(), Some(&1.0));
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

/// The Oscillator's position with no force: m x'' + d x' + c x = 0 (m = 1, c = 4, d = 0.4),
/// x(0) = 1, v(0) = 0, underdamped. So x = e^{−0.2 t}(cos ω_d t + 0.2/ω_d sin ω_d t) with
/// ω_d = √(c/m − (d/2m)²) = √3.96.
fn oscillator_closed_form(t: f64) -> f64 {
    let w_d = 3.96_f64.sqrt();
    (-0.2 * t).exp() * ((w_d * t).cos() + 0.2 / w_d * (w_d * t).sin())
}

/// FMPy's run of the Oscillator for 2 s with communication step `h`: its times and
/// positions, after checking that `steps` counts the doStep calls.
fn oscillator_in_fmpy(h: f64) -> (Vec<f64>, Vec<f64>) {
    let r = fixtures::fmpy_simulate(
        &fixtures::python_fmu(),
        &Experiment {
            start_time: 0.0,
            stop_time: 2.0,
            step: Some(h),
            validate: true,
            ..Default::default()
        },
    );
    let time = r.column("time");
    let n = (2.0 / h).round() as usize;
    assert_eq!(time.len(), n + 1, "h = {h}");
    assert_eq!(
        r.column("steps"),
        (0..=n).map(|i| i as f64).collect::<Vec<_>>(),
        "h = {h}"
    );
    (time, r.column("x"))
}

#[test]
fn python_fmu_simulates_in_fmpy() {
    // Against the closed form. The FMU integrates with one semi-implicit Euler step per doStep,
    // a first-order method: its error is C·h over these 2 s. 0.02 at h = 0.01 is about twice
    // that error. That the error is the method's and not a wrong model shows in its order:
    // halving h halves it. The O(h²) rest moves the ratio from 0.5 by some 1e-3, and
    // 0.45 … 0.55 allows far more. A model error that does not shrink with h would give a ratio
    // near 1.
    let max_error = |time: &[f64], x: &[f64]| {
        time.iter()
            .zip(x)
            .map(|(&t, &x)| (x - oscillator_closed_form(t)).abs())
            .fold(0.0, f64::max)
    };
    let (time, x) = oscillator_in_fmpy(0.01);
    let coarse = max_error(&time, &x);
    assert!(coarse <= 0.02, "h = 0.01: max |x − closed form| = {coarse}");
    let (fine_time, fine_x) = oscillator_in_fmpy(0.005);
    let fine = max_error(&fine_time, &fine_x);
    let ratio = fine / coarse;
    assert!(
        (0.45..=0.55).contains(&ratio),
        "not first order: error {coarse} at h = 0.01, {fine} at h = 0.005"
    );
    // It oscillates: x changes sign first within a step of the closed form's first zero,
    // ω_d t = π − atan(ω_d / 0.2), t = 0.8397 s. The error of 0.01 at a speed of 1.8 m/s there
    // shifts it by about 0.006 s.
    let w_d = 3.96_f64.sqrt();
    let zero = (std::f64::consts::PI - (w_d / 0.2).atan()) / w_d;
    let i = x.iter().position(|&x| x <= 0.0).expect("x changes sign");
    assert!(
        time[i - 1] < zero + 0.01 && time[i] > zero - 0.01,
        "first sign change between t = {} and {}, closed form {zero}",
        time[i - 1],
        time[i]
    );
}

#[test]
fn each_broken_fmu_is_broken_for_its_stated_reason_in_fmpy_too() {
    // Only where FMPy's behaviour tells the reasons apart: FMPy runs FMI 1.0 and 3.0
    // FMUs and sanitises zip-slip names itself, so those are checked by their
    // content below instead.
    // FMPy's own exception lines (a bare "zip" would match zipfile.py in any
    // traceback, "modelDescription.xml" any error about the description).
    let undefined = format!("undefined symbol: {}", lag::UNDEFINED_FUNCTION);
    let cases: [(BadFmu, &[&str]); 7] = [
        (
            BadFmu::NotAZip,
            &["zipfile.BadZipFile: File is not a zip file"],
        ),
        (
            BadFmu::NoModelDescription,
            &["KeyError: \"There is no item named 'modelDescription.xml' in the archive\""],
        ),
        (
            BadFmu::ModelExchangeOnly,
            &["Exception: FMI type \"CoSimulation\" is not supported by the FMU"],
        ),
        (BadFmu::MissingSymbol, &[lag::OMITTED_FUNCTION]),
        // ctypes opens it with RTLD_NOW: refused at load, as by the runner.
        (
            BadFmu::UndefinedFunction,
            &["Failed to load shared library", &undefined],
        ),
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

    // The binary that calls an undefined function loads lazily (so an importer that
    // opens it RTLD_LAZY would die at its first fmi2Instantiate) and not eagerly.
    let f = std::fs::File::open(fixtures::bad_fmu(BadFmu::UndefinedFunction)).unwrap();
    let mut zip = zip::ZipArchive::new(f).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let so = tmp.path().join("Lag.so");
    let mut entry = zip.by_name("binaries/linux64/Lag.so").unwrap();
    std::io::copy(&mut entry, &mut std::fs::File::create(&so).unwrap()).unwrap();
    assert!(dlopen_succeeds(&so, RTLD_LAZY), "RTLD_LAZY");
    assert!(!dlopen_succeeds(&so, RTLD_NOW), "RTLD_NOW");
    let names = entry_names(&fixtures::bad_fmu(BadFmu::UndefinedInPythonLayout));
    assert!(names.iter().any(|n| n == "resources/slavemodule.txt"));

    // All exist, with distinct names.
    let mut seen = std::collections::HashSet::new();
    for kind in BadFmu::ALL {
        let p = fixtures::bad_fmu(kind);
        assert!(p.is_file(), "{}", p.display());
        assert!(seen.insert(p.file_name().unwrap().to_owned()));
    }
}

// glibc's values (x86-64 Linux, the only platform of the fixtures).
const RTLD_LAZY: std::ffi::c_int = 1;
const RTLD_NOW: std::ffi::c_int = 2;

/// Whether `dlopen(so, mode)` succeeds (the library is closed again; loading Lag runs
/// no code of its own).
fn dlopen_succeeds(so: &Path, mode: std::ffi::c_int) -> bool {
    use std::ffi::{c_char, c_int, c_void, CString};
    use std::os::unix::ffi::OsStrExt as _;
    extern "C" {
        fn dlopen(filename: *const c_char, flags: c_int) -> *mut c_void;
        fn dlclose(handle: *mut c_void) -> c_int;
    }
    let path = CString::new(so.as_os_str().as_bytes()).unwrap();
    // SAFETY: a NUL-terminated path; Lag.so has no initialisers; the handle is closed
    // once.
    unsafe {
        let handle = dlopen(path.as_ptr(), mode);
        if !handle.is_null() {
            dlclose(handle);
        }
        !handle.is_null()
    }
}

/// Instantiates the Lag binary directly (through the runner's raw FMI layer) with a
/// given resource location; returns whether it succeeded and what it logged.
fn instantiate_lag(resource_location: &str) -> (bool, String) {
    use std::ffi::CString;
    let fmu = runner::Fmu::load(fixtures::lag_fmu()).expect("load Lag.fmu");
    let lib = fmu.library().fmi2().unwrap();
    let callbacks = runner::fmi2::Callbacks::new();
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
