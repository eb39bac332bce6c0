//! Seeded sampling and failure probabilities (`dsl::sampling`, `probability`). Moments and
//! quantiles are checked against closed forms, the intervals against closed forms and a
//! published table. The same points and figures come out byte for byte in every mode: a sweep
//! in worker processes, in threads, on 1 or 2 threads, or in 3 shards (each in another of
//! those modes) merged. A run killed mid-sweep (SIGKILL) and resumed from its journal ends
//! with the summary of one that was not.
//!
//! Statistical tolerances: every sample has a fixed seed, so nothing can flake. The bounds
//! are 5 standard errors, which a correct sampler misses with a probability of some 6e-7 per
//! comparison. A sampler off by a tenth of a standard deviation (at n = 100 000, 30 standard
//! errors) cannot pass.

use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::Stdio;
use std::time::{Duration, Instant};

use dsl::sampling::{unit_points, Design, Dist};
use e2e::shards::{assert_same_results, merge, records, run, runner};

const N: usize = 100_000;

fn draws(d: &Dist, design: Design, seed: u64) -> Vec<f64> {
    unit_points(design, 1, N, seed)
        .unwrap()
        .into_iter()
        .map(|u| d.quantile(u[0]))
        .collect()
}

/// Sample mean and (n − 1) variance.
fn moments(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

/// Asserts that the sample's mean and variance are those of a distribution with mean
/// `mean`, variance `var` and fourth central moment `mu4`, within 5 standard errors.
/// The variance's standard error is sqrt((mu4 − var²) / n).
fn assert_moments(what: &str, x: &[f64], mean: f64, var: f64, mu4: f64) {
    let n = x.len() as f64;
    let (m, v) = moments(x);
    let se_mean = (var / n).sqrt();
    let se_var = ((mu4 - var * var) / n).sqrt();
    assert!(
        (m - mean).abs() <= 5.0 * se_mean,
        "{what}: mean {m}, expected {mean} ± {}",
        5.0 * se_mean
    );
    assert!(
        (v - var).abs() <= 5.0 * se_var,
        "{what}: variance {v}, expected {var} ± {}",
        5.0 * se_var
    );
}

#[test]
fn moments_match_the_closed_forms() {
    for design in [Design::Random, Design::LatinHypercube, Design::Sobol] {
        // Normal(10, 2): mu4 = 3 sigma^4.
        let x = draws(&Dist::normal(10.0, 2.0).unwrap(), design, 42);
        assert_moments(&format!("normal {design:?}"), &x, 10.0, 4.0, 3.0 * 16.0);
        // Uniform(100, 400): variance w^2/12, mu4 = w^4/80.
        let x = draws(&Dist::uniform(100.0, 400.0).unwrap(), design, 43);
        let w: f64 = 300.0;
        assert_moments(
            &format!("uniform {design:?}"),
            &x,
            250.0,
            w * w / 12.0,
            w.powi(4) / 80.0,
        );
        // Lognormal(0.5, 0.4): E[X^k] = exp(k mu + k^2 s^2 / 2); the central moments
        // from the raw ones.
        let (mu, s) = (0.5f64, 0.4f64);
        let raw = |k: f64| (k * mu + k * k * s * s / 2.0).exp();
        let m = raw(1.0);
        let var = raw(2.0) - m * m;
        let mu4 = raw(4.0) - 4.0 * m * raw(3.0) + 6.0 * m * m * raw(2.0) - 3.0 * m.powi(4);
        let x = draws(&Dist::lognormal(mu, s).unwrap(), design, 44);
        assert_moments(&format!("lognormal {design:?}"), &x, m, var, mu4);
    }
}

#[test]
fn truncated_normal_has_the_closed_form_mean_and_stays_inside() {
    // N(0, 1) on [-1, 2]: mean (pdf(a) - pdf(b)) / Z, variance
    // 1 + (a pdf(a) - b pdf(b)) / Z - mean^2, Z = Phi(b) - Phi(a). Phi and the pdf at -1 and 2
    // come from Abramowitz and Stegun's Table 26.1 (scipy.stats.norm agrees).
    let (a, b) = (-1.0, 2.0);
    let (pdf_a, pdf_b) = (0.241_970_724_519_143_37, 0.053_990_966_513_188_06);
    let z = 0.977_249_868_051_820_8 - 0.158_655_253_931_457_07;
    let mean = (pdf_a - pdf_b) / z;
    let var = 1.0 + (a * pdf_a - b * pdf_b) / z - mean * mean;
    let d = Dist::truncated(Dist::normal(0.0, 1.0).unwrap(), a, b).unwrap();
    let x = draws(&d, Design::Random, 7);
    assert!(x.iter().all(|v| (a..=b).contains(v)));
    let (m, v) = moments(&x);
    // The variance's standard error bounded by that of the untruncated normal,
    // sqrt(2/n): the truncation only narrows the tails.
    let n = x.len() as f64;
    assert!(
        (m - mean).abs() <= 5.0 * (var / n).sqrt(),
        "mean {m} vs {mean}"
    );
    assert!(
        (v - var).abs() <= 5.0 * (2.0 / n).sqrt(),
        "var {v} vs {var}"
    );
}

#[test]
fn empirical_quantiles_match_the_closed_forms() {
    // The fraction of draws below the p-quantile is binomial: within 5 sqrt(p(1-p)/n).
    let d = Dist::lognormal(1.0, 0.5).unwrap();
    let x = draws(&d, Design::Random, 11);
    for (p, z) in [
        (0.5, 0.0),
        (0.975, 1.959_963_984_540_054),
        (0.1, -1.281_551_565_544_600_5),
    ] {
        // The lognormal's p-quantile is exp(mu + sigma z_p), z_p tabulated.
        let q = (1.0f64 + 0.5 * z).exp();
        assert!((d.quantile(p) - q).abs() <= 1e-12 * q, "quantile {p}");
        let below = x.iter().filter(|&&v| v < q).count() as f64 / N as f64;
        let se = (p * (1.0 - p) / N as f64).sqrt();
        assert!(
            (below - p).abs() <= 5.0 * se,
            "{below} below the {p} quantile"
        );
    }
}

#[test]
fn latin_hypercube_strata_are_hit_once_per_dimension() {
    let n = 1000;
    let u = unit_points(Design::LatinHypercube, 4, n, 2010).unwrap();
    for d in 0..4 {
        let mut strata: Vec<usize> = u.iter().map(|p| (p[d] * n as f64) as usize).collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "dimension {d}");
    }
}

#[test]
fn sobol_first_points_are_the_published_sequence() {
    // Dimension 1 is the van der Corput sequence in base 2. Dimension 2 (Joe and Kuo's first
    // primitive polynomial x + 1, m_1 = 1) gives 0, 1/2, 1/4, 3/4, 3/8, 7/8, 1/8, 5/8 (Bratley
    // and Fox 1988, Table 2; Joe and Kuo 2008).
    let p = dsl::sampling::sobol_integers(2, 8).unwrap();
    let as_f = |v: u32| f64::from(v) / 4_294_967_296.0;
    let d1: Vec<f64> = p.iter().map(|x| as_f(x[0])).collect();
    let d2: Vec<f64> = p.iter().map(|x| as_f(x[1])).collect();
    assert_eq!(d1, [0.0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125]);
    assert_eq!(d2, [0.0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625]);
}

#[test]
fn clopper_pearson_meets_its_closed_forms_and_the_table() {
    use dsl::probability::clopper_pearson;
    for n in [1, 7, 20, 1000] {
        let (lo, hi) = clopper_pearson(0, n, 0.95).unwrap();
        let closed = 1.0 - 0.025f64.powf(1.0 / n as f64);
        assert!(lo == 0.0 && (hi - closed).abs() < 1e-12, "0 of {n}: {hi}");
        let (lo, hi) = clopper_pearson(n, n, 0.95).unwrap();
        let closed = 0.025f64.powf(1.0 / n as f64);
        assert!(hi == 1.0 && (lo - closed).abs() < 1e-12, "{n} of {n}: {lo}");
    }
    // 5 of 20 at 95 %: [0.0866, 0.4910] as tabulated to 4 places (e.g. R's
    // binom.test(5, 20)$conf.int: 0.08657147 0.49104587); half a unit of the last
    // place printed.
    let (lo, hi) = clopper_pearson(5, 20, 0.95).unwrap();
    assert!((lo - 0.086_571_47).abs() < 5e-9, "{lo}");
    assert!((hi - 0.491_045_87).abs() < 5e-9, "{hi}");
}

#[test]
fn wilson_meets_its_formula_in_another_form() {
    // Wilson (1927) in its other algebraic form:
    // (2 k + z^2 ± z sqrt(z^2 + 4 k (n - k) / n)) / (2 (n + z^2)), z = z_{0.975} from the
    // tables; 90 %: z_{0.95} = 1.6448536269514722.
    for (level, z) in [
        (0.95, 1.959_963_984_540_054),
        (0.9, 1.644_853_626_951_472_2),
    ] {
        for (k, n) in [(0, 10), (5, 20), (28, 200), (200, 200)] {
            let (kf, nf) = (k as f64, n as f64);
            let root = z * (z * z + 4.0 * kf * (nf - kf) / nf).sqrt();
            let lo = (2.0 * kf + z * z - root) / (2.0 * (nf + z * z));
            let hi = (2.0 * kf + z * z + root) / (2.0 * (nf + z * z));
            let (wl, wh) = dsl::probability::wilson(k, n, level).unwrap();
            // Rounding of the two forms: a few ulps of numbers below 1.
            assert!(
                (wl - lo.max(0.0)).abs() < 1e-14,
                "{k}/{n} {level}: {wl} vs {lo}"
            );
            assert!(
                (wh - hi.min(1.0)).abs() < 1e-14,
                "{k}/{n} {level}: {wh} vs {hi}"
            );
        }
    }
}

/// A sweep over seeded points with no FMU in it, fast in every mode. It holds independent
/// draws, a Latin hypercube and a Sobol design of the same parameters in one sweep, since a
/// shard runs a script up to its first sweep. A probability is reported from it.
const SCRIPT: &str = r#"
let params = |design| #{ a: normal(0.0, 1.0), b: truncated(lognormal(0.0, 0.5), 0.5, 3.0), c: uniform(-1, 1), design: design };
let pts = sample(params.call("random"), 60, 99) + latin_hypercube(params.call("lhs"), 30, 5)
          + sobol(params.call("sobol"), 16, 8);
let rows = sweep("mc", pts, |p| #{ y: p.a * p.b + p.c, event: p.a * p.b + p.c > 0.5 });
probability("p_event", column(rows, "event"), #{ level: 0.9 });
check("ran", rows.all(|r| r.ok));
"#;

#[test]
fn points_and_figures_are_the_same_in_every_mode_and_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let script = tmp.path().join("mc.rhai");
    std::fs::write(&script, SCRIPT).unwrap();
    let script = script.to_str().unwrap().to_string();
    let go = |dir: &PathBuf, args: &[&str]| {
        let mut cmd = runner(&["run", &script, "--results"]);
        cmd.arg(dir).args(args);
        let (code, text) = run(cmd);
        assert_eq!(code, Some(0), "{args:?}: {text}");
    };
    let whole = tmp.path().join("workers");
    go(&whole, &[]);
    let modes = [
        ("one_thread", &["--threads", "1"][..]),
        ("two_threads", &["--threads", "2"][..]),
        ("in_process", &["--in-process"][..]),
        (
            "in_process_one_thread",
            &["--in-process", "--threads", "1"][..],
        ),
    ];
    for (name, args) in modes {
        let dir = tmp.path().join(name);
        go(&dir, args);
        // The files (summary, CSV) and the 106 points' records.
        assert!(assert_same_results(&whole, &dir) >= 106, "{name}");
    }
    // Three shards, each in another mode: worker processes on 1 thread, threads, the
    // default.
    let shards: Vec<PathBuf> = (0..3).map(|k| tmp.path().join(format!("s{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        let shard = format!("{k}/3");
        let mut args = vec!["--shard", shard.as_str()];
        args.extend(modes[k].1);
        go(dir, &args);
    }
    let merged = tmp.path().join("merged");
    let (code, text) = merge(&shards, &merged);
    assert_eq!(code, Some(0), "{text}");
    assert!(assert_same_results(&whole, &merged) >= 106);
    // The figure is there, and is k / n of the rows.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(merged.join("summary.json")).unwrap()).unwrap();
    let figure = |name: &str| {
        summary["figures"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["name"] == name)
            .unwrap()["value"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(figure("p_event_n"), 106.0);
    assert_eq!(figure("p_event"), figure("p_event_k") / 106.0);
}

/// A Monte Carlo sweep of the Engine (a run of 2 s of simulated time per point), slow
/// enough in all to be killed in the middle.
const ENGINE_MC: &str = r#"
let sys = system();
sys.add("e", "Engine");
sys.stop_time = 20.0;
let pts = sample(#{ P_emax: truncated(normal(60e3, 8e3), 40e3, 80e3), e_n: uniform(0.1, 0.75) }, 1000, 2024);
let rows = sweep("s", pts, |p| #{ n: sys.run(#{ P_emax: p.P_emax, e_n: p.e_n }).final("n") });
let n = column(rows, "n");
let mean = n.reduce(|s, x| s + x, 0.0) / n.len();
report("mean_n", mean);
probability("p_above_mean", n.map(|x| x > mean));
check("every point ran", rows.all(|r| r.ok));
"#;

/// A run killed (SIGKILL to its process group, workers and all) once its journal holds some
/// records. Its journal's end is then torn as a kill in the middle of a write leaves it. It
/// resumes with --resume: it reuses exactly the whole records, drops the torn line, computes
/// the rest, and ends with the uninterrupted run's summary, CSV and records. In worker
/// processes and in threads.
#[test]
fn a_run_killed_mid_sweep_resumes_to_the_same_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let script = tmp.path().join("mc.rhai");
    std::fs::write(&script, ENGINE_MC).unwrap();
    let script = script.to_str().unwrap().to_string();
    let whole = tmp.path().join("whole");
    let mut cmd = runner(&["run", &script, "--results"]);
    cmd.arg(&whole);
    let (code, text) = run(cmd);
    assert_eq!(code, Some(0), "{text}");
    for mode in [&[][..], &["--in-process"][..]] {
        let dir = tmp.path().join(format!("killed{}", mode.len()));
        let mut cmd = runner(&["run", &script, "--threads", "1", "--results"]);
        cmd.arg(&dir)
            .args(mode)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0);
        let mut child = cmd.spawn().unwrap();
        let start = Instant::now();
        while records(&dir, "s").len() < 30 {
            assert!(start.elapsed() < Duration::from_secs(60), "no records");
            assert!(child.try_wait().unwrap().is_none(), "it ended by itself");
            std::thread::sleep(Duration::from_millis(2));
        }
        // SAFETY: kill(2) on the process group of our own child, which is running.
        unsafe { libc::kill(-(child.id() as i32), libc::SIGKILL) };
        child.wait().unwrap();
        assert!(!dir.join("summary.json").exists(), "killed before the end");
        let kept = records(&dir, "s").len();
        assert!(
            (30..1000).contains(&kept),
            "{mode:?}: {kept} records when killed"
        );
        let journals = dsl::journal::journals(&dir.join("sweeps/s")).unwrap();
        assert_eq!(journals.len(), 1);
        let mut torn = std::fs::OpenOptions::new()
            .append(true)
            .open(&journals[0])
            .unwrap();
        std::io::Write::write_all(&mut torn, b"{\"index\":299,\"id\":\"12").unwrap();
        let mut cmd = runner(&["run", &script, "--resume", "--results"]);
        cmd.arg(&dir).args(mode);
        let (code, text) = run(cmd);
        assert_eq!(code, Some(0), "{mode:?}: {text}");
        assert!(
            text.contains(&format!(
                "sweep s: {kept} of 1000 points from earlier records, {} computed, 1 torn or damaged journal lines dropped",
                1000 - kept
            )),
            "{mode:?}: {text}"
        );
        assert_eq!(
            dsl::journal::journals(&dir.join("sweeps/s")).unwrap().len(),
            2
        );
        // summary.json (its figures and check), the CSV and all 1000 records.
        assert!(assert_same_results(&whole, &dir) >= 1000, "{mode:?}");
    }
}
