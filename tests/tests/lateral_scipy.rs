//! The Rust algebraic Riccati solver (lateral::riccati::care) against SciPy's
//! solve_continuous_are and an exact-residual reference. The problems are random and
//! stabilisable, of 2 to 6 states and 1 to 3 inputs: generic, stabilisable but not
//! controllable, with a Jordan double zero, and badly scaled, over several seeds.
//! tests/python/care_random.py generates and solves them, and explains the reference and the
//! noise floor.
//!
//! The tolerance rule on the relative gain error against the exact reference, per case: the
//! issue's 1e-9, or, if larger,
//! - 1000 times the case's noise floor (the change of K when its data move by one
//!   rounding). 1e-9 against a floor up to 1e-12 leaves a factor of 1000 for the solver's
//!   own rounding (a few dozen operations on each entry). Where the floor is near 1e-9 no
//!   double-precision solver can be held to 1e-9;
//! - 1/1000 of SciPy's own error, where SciPy misses the reference by more than 1e-6. Such
//!   a problem's Hamiltonian is too ill-conditioned for a backward-stable QZ method in
//!   double precision. It is 1 case in 900: seed 1 case 75, ‖P‖ = 7e16, where SciPy's P
//!   does not even stabilise the loop. On it ours must be 1000 times closer.
//!
//! Against SciPy: that tolerance plus SciPy's own distance from the reference.

use e2e::run_python_file;
use lateral::riccati::care;
use nalgebra::DMatrix;

fn matrix(v: &serde_json::Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// The seeds: 1 to 8 and the original 20101.
const SEEDS: [u64; 9] = [1, 2, 3, 4, 5, 6, 7, 8, 20101];
const CASES: usize = 100;

/// The per-case tolerance on the relative gain error against the exact reference.
fn tolerance(noise_floor: f64, scipy_error: f64) -> f64 {
    let scipy_fails = if scipy_error > 1e-6 {
        1e-3 * scipy_error
    } else {
        0.0
    };
    1e-9f64.max(1e3 * noise_floor).max(scipy_fails)
}

#[test]
fn care_gain_equals_scipy_and_the_exact_reference_on_random_systems() {
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    let mut relaxed = Vec::new();
    for seed in SEEDS {
        let path = dir.path().join(format!("care_{seed}.json"));
        run_python_file(
            "care_random.py",
            &[
                &CASES.to_string(),
                &seed.to_string(),
                path.to_str().unwrap(),
            ],
        );
        let cases: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let cases = cases.as_array().unwrap();
        assert_eq!(cases.len(), CASES);
        // (error against the reference, case, kind) and the same against SciPy.
        let mut worst = (0.0, 0, String::new());
        let mut worst_scipy = (0.0, 0);
        for (i, c) in cases.iter().enumerate() {
            let (a, b, q, r) = (
                matrix(&c["a"]),
                matrix(&c["b"]),
                matrix(&c["q"]),
                matrix(&c["r"]),
            );
            let k_exact = matrix(&c["k_exact"]);
            let k_scipy = r
                .clone()
                .lu()
                .solve(&(b.transpose() * matrix(&c["p_scipy"])))
                .unwrap();
            let kind = c["kind"].as_str().unwrap().to_string();
            let floor = c["noise_floor"].as_f64().unwrap();
            let scipy_error = c["scipy_error"].as_f64().unwrap();
            let tol = tolerance(floor, scipy_error);
            let ours = match care(&a, &b, &q, &r) {
                Ok(l) => l,
                Err(e) => {
                    failures.push(format!("seed {seed} case {i} ({kind}): {e}"));
                    continue;
                }
            };
            let err = (&ours.k - &k_exact).norm() / k_exact.norm();
            let vs_scipy = (&ours.k - &k_scipy).norm() / k_scipy.norm();
            if err.is_nan() || err > tol {
                failures.push(format!(
                    "seed {seed} case {i} ({kind}, n = {}): gain {err:.2e} from the reference (tolerance {tol:.1e}, noise floor {floor:.1e}, SciPy {scipy_error:.1e})",
                    a.nrows()
                ));
            }
            if vs_scipy.is_nan() || vs_scipy > tol + scipy_error {
                failures.push(format!(
                    "seed {seed} case {i} ({kind}): gain {vs_scipy:.2e} from SciPy's (SciPy {scipy_error:.1e} from the reference)"
                ));
            }
            if tol > 1e-9 {
                relaxed.push(format!(
                    "seed {seed} case {i} ({kind}): noise floor {floor:.1e}, ours {err:.1e}, SciPy {scipy_error:.1e} from the reference"
                ));
            }
            if err > worst.0 {
                worst = (err, i, kind);
            }
            if vs_scipy > worst_scipy.0 {
                worst_scipy = (vs_scipy, i);
            }
        }
        println!(
            "seed {seed}: largest relative gain error against the exact reference {:.1e} (case {}, {}); against SciPy {:.1e} (case {})",
            worst.0, worst.1, worst.2, worst_scipy.0, worst_scipy.1
        );
    }
    for r in &relaxed {
        println!("tolerance above 1e-9: {r}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
