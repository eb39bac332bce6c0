//! Each FMU's `win64` DLL run under Wine by a small C importer (tests/fixtures/importer,
//! built for Windows by Zig). It is compared with its `linux64` binary run by the same
//! importer built for Linux: the same calls (instantiate, initialise, the default experiment
//! step by step), the same outputs. An FMU state serialised by one platform's binary restores
//! in the other's. The DLL reports the model description packed in the FMU.
//!
//! The bound: the outputs agree within 1e-12 of each output's largest magnitude over the
//! run, or of 1 where that is smaller (an output that stays near 0, where rounding is
//! absolute). Both binaries are compiled from the same Rust with the same IEEE double
//! arithmetic. What may differ is the C library's transcendental functions: exp, pow, sin,
//! ln from glibc on Linux, the Universal CRT's api-ms-win-crt-math on Windows, here Wine's.
//! Each is faithfully rounded, so one unit in the last place apart at most. The models are
//! stable (damped, or a record played back), so such differences do not grow. A Driveline
//! gear shift or clutch lock-up decided within that rounding could move by a step, which the
//! bound would show. A few units in the last place (about 1e-16 relative) are expected.
//! 1e-12 leaves room for ten thousand of them and is still ten orders of magnitude below a
//! change of the physics. A run restored half way steps on a grid that starts there
//! (t = t_half + k h), whose steps differ from the whole run's in the last bits: the same
//! bound holds.
//!
//! The FMI 3.0 archives' `x86_64-windows` DLLs (the same files) are run the same way through
//! their fmi3 functions by tests/fixtures/importer3. They get FMI 3.0's resource path: a
//! native Windows path with a trailing backslash (`Z:\…\resources\`), which Crash needs to
//! find its record. The same bound holds.

use std::io::Read;
use std::path::{Path, PathBuf};

use e2e::prerequisites::not_run;
use e2e::which;
use e2e::windows::{run_linux, run_linux3, run_windows, run_windows3, wine_path, zig_python};
use e2e::{packed_fmus, packed_fmus3};

const BOUND: f64 = 1e-12;

/// What the runs of one FMU need: its two binaries, resources, GUID, outputs and
/// default experiment.
struct Unpacked {
    dir: tempfile::TempDir,
    id: String,
    xml: String,
    guid: String,
    outputs: String,
    stop: f64,
    step: f64,
}

fn unpack(fmu: &Path) -> Unpacked {
    let dir = tempfile::tempdir().unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    for i in 0..zip.len() {
        let mut e = zip.by_index(i).unwrap();
        let out = dir.path().join(e.name().unwrap().into_owned());
        std::fs::create_dir_all(out.parent().unwrap()).unwrap();
        let mut data = Vec::new();
        e.read_to_end(&mut data).unwrap();
        std::fs::write(out, data).unwrap();
    }
    let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml")).unwrap();
    let md = fmi2::md::ModelDescription::from_xml(&xml).unwrap();
    let outputs: Vec<String> = md
        .variables()
        .iter()
        .filter(|v| {
            v.causality() == fmi2::md::Causality::Output
                && v.var_type() == Some(fmi2::md::VarType::Real)
        })
        .map(|v| v.value_reference.to_string())
        .collect();
    let e = md
        .default_experiment
        .as_ref()
        .expect("a default experiment");
    Unpacked {
        id: fmu.file_stem().unwrap().to_string_lossy().into_owned(),
        guid: md.guid.clone(),
        outputs: outputs.join(","),
        stop: e.stop_time.expect("a stop time"),
        step: e.step_size.expect("a step size"),
        xml,
        dir,
    }
}

fn table(text: &[u8]) -> Vec<Vec<f64>> {
    String::from_utf8_lossy(text)
        .lines()
        .map(|l| l.trim().split(',').map(|c| c.parse().unwrap()).collect())
        .collect()
}

/// Asserts the two runs' outputs (all columns but the time) within the bound; returns
/// how many of the numbers differ at all.
fn same(what: &str, linux: &[Vec<f64>], windows: &[Vec<f64>]) -> usize {
    assert_eq!(linux.len(), windows.len(), "{what}: rows");
    let columns = linux.first().map_or(0, Vec::len);
    let mut differ = 0;
    for j in 1..columns {
        let scale = linux.iter().map(|r| r[j].abs()).fold(1.0, f64::max);
        for (k, (a, b)) in linux.iter().zip(windows).enumerate() {
            differ += usize::from(a[j].to_bits() != b[j].to_bits());
            assert!(
                (a[j] - b[j]).abs() <= BOUND * scale,
                "{what}: column {j}, row {k}: linux64 {} against win64 {} (bound {BOUND} of {scale})",
                a[j],
                b[j]
            );
        }
    }
    differ
}

fn ok(what: &str, out: &std::process::Output) -> Vec<Vec<f64>> {
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    table(&out.stdout)
}

/// The two importers' runs of one FMU: its binaries, resources and experiment.
struct Runs<'a> {
    u: &'a Unpacked,
    wine: &'a Path,
    so: String,
    /// The DLL's path as Wine's programs see it.
    dll: String,
    linux_uri: String,
    windows_uri: String,
    stop: String,
    step: String,
}

impl Runs<'_> {
    fn args<'b>(&'b self, binary: &'b str, uri: &'b str, extra: &[&'b str]) -> Vec<&'b str> {
        let mut a = vec![
            binary,
            &self.u.guid,
            uri,
            &self.stop,
            &self.step,
            &self.u.outputs,
        ];
        a.extend_from_slice(extra);
        a
    }

    fn linux(&self, extra: &[&str]) -> std::process::Output {
        run_linux(&self.args(&self.so, &self.linux_uri, extra))
    }

    fn windows(&self, extra: &[&str]) -> std::process::Output {
        run_windows(self.wine, &self.args(&self.dll, &self.windows_uri, extra))
    }
}

#[test]
fn every_win64_binary_runs_under_wine_as_its_linux64_binary_does() {
    const TEST: &str = "win64 binaries under Wine (tests/windows.rs)";
    let Some(wine) = which("wine").or_else(|| which("wine64")) else {
        not_run(
            TEST,
            "no Wine here",
            "`sudo apt-get install wine64`, then `cargo xtask test`",
        );
        return;
    };
    if !zig_python().is_file() {
        not_run(
            TEST,
            "no cross toolchain (target/cross-venv), which builds the Windows importer",
            "`cargo xtask pack` (it installs it), then `cargo xtask test`",
        );
        return;
    }
    for fmu in packed_fmus() {
        let u = unpack(&fmu);
        let dir = u.dir.path();
        let (so, dll) = (
            dir.join(format!("binaries/linux64/{}.so", u.id)),
            dir.join(format!("binaries/win64/{}.dll", u.id)),
        );
        if !dll.is_file() {
            not_run(
                TEST,
                &format!("{} carries no win64 binary", fmu.display()),
                "`cargo xtask pack` (all platforms), then `cargo xtask test`",
            );
            return;
        }
        let resources: PathBuf = dir.join("resources");
        let r = Runs {
            u: &u,
            wine: &wine,
            so: so.display().to_string(),
            dll: wine_path(&dll),
            linux_uri: format!("file://{}", resources.display()),
            windows_uri: format!("file:///{}", wine_path(&resources).replace('\\', "/")),
            stop: u.stop.to_string(),
            step: u.step.to_string(),
        };
        let linux = ok("linux64", &r.linux(&[]));
        let windows = ok("win64 under Wine", &r.windows(&[]));
        let differ = same(&u.id, &linux, &windows);
        // An FMU state serialised half way by one platform's binary restores in the
        // other's, and the run goes on as the whole run does.
        let half = linux.len() / 2;
        let (k, t_half) = (half.to_string(), linux[half][0].to_string());
        let (w_state, l_state) = (dir.join("windows.state"), dir.join("linux.state"));
        let (w_state_win, l_state_lin) = (wine_path(&w_state), l_state.display().to_string());
        ok(
            "win64 saving a state",
            &r.windows(&["save", &w_state_win, &k]),
        );
        let restored = ok(
            "linux64 restoring the win64 state",
            &r.linux(&["restore", &w_state.display().to_string(), &t_half]),
        );
        same(
            &format!("{}: the win64 state in linux64", u.id),
            &linux[half..],
            &restored,
        );
        ok(
            "linux64 saving a state",
            &r.linux(&["save", &l_state_lin, &k]),
        );
        let restored = ok(
            "win64 restoring the linux64 state",
            &r.windows(&["restore", &wine_path(&l_state), &t_half]),
        );
        same(
            &format!("{}: the linux64 state in win64", u.id),
            &linux[half..],
            &restored,
        );
        // The DLL reports the description packed in the FMU (the Linux binary's).
        let described = run_windows(&wine, &[&r.dll, "--describe"]);
        assert!(
            described.status.success(),
            "{}",
            String::from_utf8_lossy(&described.stderr)
        );
        assert_eq!(
            String::from_utf8_lossy(&described.stdout),
            u.xml,
            "{}: the win64 binary reports another model description",
            u.id
        );
        let cells = linux.len() * (linux[0].len() - 1);
        println!(
            "{}: {} rows under Wine, {differ} of {cells} outputs not bit-identical (bound {BOUND}); states cross both ways; the same model description",
            u.id,
            linux.len()
        );
    }
}

#[test]
fn every_fmi3_windows_binary_runs_under_wine_as_its_linux_binary_does() {
    const TEST: &str = "FMI 3.0 x86_64-windows binaries under Wine (tests/windows.rs)";
    let Some(wine) = which("wine").or_else(|| which("wine64")) else {
        not_run(
            TEST,
            "no Wine here",
            "`sudo apt-get install wine64`, then `cargo xtask test`",
        );
        return;
    };
    if !zig_python().is_file() {
        not_run(
            TEST,
            "no cross toolchain (target/cross-venv), which builds the Windows importer",
            "`cargo xtask pack` (it installs it), then `cargo xtask test`",
        );
        return;
    }
    for fmu in packed_fmus3() {
        let dir = tempfile::tempdir().unwrap();
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
        zip.extract(dir.path()).unwrap();
        let id = fmu.file_stem().unwrap().to_string_lossy().into_owned();
        let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml")).unwrap();
        let md = fmi3::md::ModelDescription::from_xml(&xml).unwrap();
        let (so, dll) = (
            dir.path().join(format!("binaries/x86_64-linux/{id}.so")),
            dir.path().join(format!("binaries/x86_64-windows/{id}.dll")),
        );
        if !dll.is_file() {
            not_run(
                TEST,
                &format!("{} carries no x86_64-windows binary", fmu.display()),
                "`cargo xtask pack` (all platforms), then `cargo xtask test`",
            );
            return;
        }
        let outputs: Vec<String> = md
            .variables()
            .iter()
            .filter(|v| {
                v.variable().causality() == fmi3::md::Causality::Output
                    && v.var_type() == fmi3::md::VarType::Float64
            })
            .map(|v| v.value_reference().to_string())
            .collect();
        let outputs = outputs.join(",");
        let e = md.default_experiment.as_ref().unwrap();
        let (stop, step) = (
            e.stop_time.unwrap().to_string(),
            e.step_size.unwrap().to_string(),
        );
        let resources = dir.path().join("resources");
        // FMI 3.0's resource path: native, with a trailing separator.
        let linux_path = format!("{}/", resources.display());
        let windows_path = format!("{}\\", wine_path(&resources));
        let (so, dll_win) = (so.display().to_string(), wine_path(&dll));
        let token = md.instantiation_token.as_str();
        let linux = ok(
            "x86_64-linux",
            &run_linux3(&[&so, token, &linux_path, &stop, &step, &outputs]),
        );
        let windows = ok(
            "x86_64-windows under Wine",
            &run_windows3(
                &wine,
                &[&dll_win, token, &windows_path, &stop, &step, &outputs],
            ),
        );
        let differ = same(&format!("{id} (FMI 3.0)"), &linux, &windows);
        let described = run_windows3(&wine, &[&dll_win, "--describe"]);
        assert!(
            described.status.success(),
            "{}",
            String::from_utf8_lossy(&described.stderr)
        );
        assert_eq!(
            String::from_utf8_lossy(&described.stdout),
            xml,
            "{id}: the x86_64-windows binary reports another FMI 3.0 description"
        );
        let cells = linux.len() * (linux[0].len() - 1);
        println!(
            "{id} (FMI 3.0): {} rows under Wine with the resource path {windows_path}, {differ} of {cells} outputs not bit-identical (bound {BOUND}); the same model description",
            linux.len()
        );
    }
}
