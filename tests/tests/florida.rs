//! Engine (driven) + Driveline with the Zastava Florida 1.4 set, through the runner
//! (`scenarios/florida.json`):
//! - the full-throttle run from standstill through the gears (paper 1, Figs. 15–16);
//! - top speed and 0–100 km/h against the published figures;
//! - elasticity in 3rd and 5th for three engine powers (Figs. 20–24);
//! - the four shift laws of Fig. 14;
//! - the same run by a small FMPy master.
//!
//! The closed forms here are the paper's (MODELS.md sections 1 and 2), written out in
//! the test from the Florida module's numbers, not taken from the model crates.

use driveline::florida::{self as fl, engine as fe, published};
use e2e::fixtures::{self, Table};
use serde_json::{json, Value};
use std::f64::consts::PI;

const G: f64 = 9.80665;
const RPM: f64 = PI / 30.0;
const KMH: f64 = 1.0 / 3.6;

/// `scenarios/florida.json` with absolute FMU and input paths and `edit` applied, run
/// by `runner system`; returns the result and the system file it ran (in `dir`).
fn run_in(dir: &tempfile::TempDir, edit: impl FnOnce(&mut Value)) -> (Table, std::path::PathBuf) {
    let root = e2e::workspace_root();
    let text = std::fs::read_to_string(root.join("scenarios/florida.json")).unwrap();
    let mut j: Value = serde_json::from_str(&text).unwrap();
    j["instances"][0]["fmu"] = json!(e2e::fmu("Engine"));
    j["instances"][1]["fmu"] = json!(e2e::fmu("Driveline"));
    j["input"] = json!(root.join("scenarios/florida_launch.csv"));
    edit(&mut j);
    let file = dir.path().join("florida.json");
    let out = dir.path().join("out.csv");
    std::fs::write(&file, serde_json::to_string_pretty(&j).unwrap()).unwrap();
    let (table, stderr) = fixtures::runner_system(&file, &out);
    // engine_speed is a state of the Driveline (no dependence on engine_torque), so
    // the Engine's torque -> speed feedthrough closes no loop of direct feedthrough.
    assert!(!stderr.contains("algebraic loop"), "{stderr}");
    (table, file)
}

fn run(edit: impl FnOnce(&mut Value)) -> Table {
    run_in(&tempfile::tempdir().unwrap(), edit).0
}

/// A number as JSON: whole numbers as integers, which Integer variables need.
fn number(x: f64) -> Value {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        json!(x as i64)
    } else {
        json!(x)
    }
}

/// A flying start: no launch input, start values added, `stop` seconds.
fn flying(engine: &[(&str, f64)], driveline: &[(&str, f64)], stop: f64) -> Table {
    run(|j| {
        j.as_object_mut().unwrap().remove("input");
        for &(k, v) in engine {
            j["instances"][0]["start"][k] = number(v);
        }
        for &(k, v) in driveline {
            j["instances"][1]["start"][k] = number(v);
        }
        j["stop"] = json!(stop);
    })
}

/// The time at which the speed first reaches `v` (linear between rows).
fn time_at(t: &Table, v: f64) -> f64 {
    let (time, speed) = (t.column("time"), t.column("driveline.v"));
    let i = speed
        .iter()
        .position(|&x| x >= v)
        .unwrap_or_else(|| panic!("{} km/h is never reached", v / KMH));
    assert!(i > 0, "starts above {} km/h", v / KMH);
    time[i - 1] + (time[i] - time[i - 1]) * (v - speed[i - 1]) / (speed[i] - speed[i - 1])
}

/// The Florida set as numbers (the values the FMUs default to, or florida.json sets).
struct Car {
    m: f64,
    r: f64,
    i0: f64,
    gears: [f64; 5],
    eta: f64,
    f0: f64,
    /// The rolling resistance's speed term: f = f_0 + f_v v / (160 km/h).
    fv: f64,
    /// rho C_d A / 2.
    b: f64,
    je: f64,
    jw: f64,
}

impl Car {
    fn florida() -> Car {
        Car {
            m: fl::M.value,
            r: fl::R_D.value,
            i0: fl::I_0.value,
            gears: [fl::I_1, fl::I_2, fl::I_3, fl::I_4, fl::I_5].map(|v| v.value),
            eta: fl::ETA.value,
            f0: fl::F_0.value,
            fv: fl::F_V.value,
            b: 0.5 * fl::RHO.value * fl::C_D.value * fl::A.value,
            je: fl::J_E.value,
            jw: fl::J_W.value,
        }
    }

    fn ratio(&self, k: usize) -> f64 {
        self.gears[k - 1] * self.i0
    }

    /// m delta = m + (4 J_w + eta J_e (i_m i_0)^2) / r_d^2 in gear k.
    fn m_delta(&self, k: usize) -> f64 {
        let g = self.ratio(k);
        self.m + (4.0 * self.jw + self.eta * self.je * g * g) / (self.r * self.r)
    }

    fn resistance(&self, v: f64) -> f64 {
        (self.f0 + self.fv * v / (160.0 * KMH)) * self.m * G + self.b * v * v
    }

    /// The speed in gear k where the full-load tractive force meets the resistance,
    /// by bisection between `lo` and `hi` (which must bracket it).
    fn balance(&self, e: &Engine, k: usize, lo: f64, hi: f64) -> f64 {
        let (mut lo, mut hi) = (lo, hi);
        assert!(self.accel(e, k, lo) > 0.0 && self.accel(e, k, hi) < 0.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if self.accel(e, k, mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// The tractive balance in gear k at full load: a = (F_o - R) / (m delta).
    fn accel(&self, e: &Engine, k: usize, v: f64) -> f64 {
        let g = self.ratio(k);
        (self.eta * g * e.torque(g * v / self.r) / self.r - self.resistance(v)) / self.m_delta(k)
    }
}

/// The empirical full-load torque T = a w^2 + b w + c (MODELS.md section 1), in its
/// polynomial range (above idle, below the governor's droop).
struct Engine {
    a: f64,
    b: f64,
    c: f64,
}

impl Engine {
    fn new(p_emax: f64) -> Engine {
        let (n_p, e_n) = (fe::N_P.value, fe::E_N.value);
        let w_p = n_p * RPM;
        let t_p = p_emax / w_p;
        let a = -t_p / (2.0 * w_p * w_p * (1.0 - e_n));
        Engine {
            a,
            b: -2.0 * a * e_n * w_p,
            c: t_p * (3.0 - 4.0 * e_n) / (2.0 * (1.0 - e_n)),
        }
    }

    fn torque(&self, w: f64) -> f64 {
        let (lo, hi) = (
            fe::N_IDLE.value * RPM,
            (fe::N_MAX.value - fe::N_DROOP.value) * RPM,
        );
        assert!(
            w >= lo && w <= hi,
            "{} rpm is outside the polynomial range",
            w / RPM
        );
        (self.a * w + self.b) * w + self.c
    }
}

#[test]
fn florida_json_carries_the_florida_module() {
    // The Engine's Florida values are start values in the system file; the
    // Driveline's are its defaults (its table is built from the same module), so the
    // file sets only the experiment: standstill, law (a), drive.
    let text =
        std::fs::read_to_string(e2e::workspace_root().join("scenarios/florida.json")).unwrap();
    let j: Value = serde_json::from_str(&text).unwrap();
    let engine = &j["instances"][0]["start"];
    for (name, value) in [
        ("P_emax", fe::P_EMAX),
        ("n_P", fe::N_P),
        ("e_n", fe::E_N),
        ("n_idle", fe::N_IDLE),
        ("n_max", fe::N_MAX),
        ("n_droop", fe::N_DROOP),
    ] {
        assert_eq!(engine[name].as_f64(), Some(value.value), "engine {name}");
    }
    assert_eq!(engine["bench"], json!(false));
    assert_eq!(engine["throttle"].as_f64(), Some(1.0), "full throttle");
    let driveline = j["instances"][1]["start"].as_object().unwrap();
    let keys: Vec<&str> = driveline.keys().map(String::as_str).collect();
    assert_eq!(keys, ["gear", "shift_law", "v_0"]);
}

/// The scenarios' Florida engine (scenarios/lib/florida.rhai: the Engine FMU's own
/// defaults are a generic engine's, so the script names the Florida's) is this
/// module's engine set, to the digit.
#[test]
fn florida_rhai_carries_the_florida_module() {
    let text =
        std::fs::read_to_string(e2e::workspace_root().join("scenarios/lib/florida.rhai")).unwrap();
    let constant = |name: &str| -> f64 {
        let line = text
            .lines()
            .find_map(|l| l.strip_prefix(&format!("const {name} = ")))
            .unwrap_or_else(|| panic!("florida.rhai has no const {name}"));
        line.trim_end_matches(';').parse().unwrap()
    };
    assert_eq!(constant("P_EMAX"), fe::P_EMAX.value);
    assert_eq!(constant("N_P"), fe::N_P.value);
    assert_eq!(constant("E_N"), fe::E_N.value);
}

/// florida.json for 20 s with `edit` applied. Every communication step is recorded, with
/// the clutch, shift and tyre-force outputs. So each row's acceleration can be checked
/// against the torque the Driveline was given for the step before it.
fn through_the_gears(edit: impl FnOnce(&mut Value)) -> Table {
    run(|j| {
        j["stop"] = json!(20.0);
        j["output_interval"] = j["step"].clone();
        for extra in [
            "driveline.clutch_locked",
            "driveline.shifting",
            "driveline.traction_force",
        ] {
            j["record"].as_array_mut().unwrap().push(json!(extra));
        }
        edit(j);
    })
}

/// Checks every row of a run through the gears against the paper's balances. Returns the
/// rows checked per gear (locked, gripping) and the rows in spin. In gear, clutch locked,
/// tyres gripping: a is the tractive balance with the engine torque of the row before (held
/// over the step), to rounding (1e-9). With the wheels spinning, the body gets the tyre's
/// sliding force less R(v). That force is mu(s) (psi + f_0 h / L) m g / (1 + mu h / L), with
/// mu = phi - (phi - phi_s) s. It is Wong's front-drive load transfer of F less the rolling
/// resistance. The distance is the integral of the speed (trapezoid on the 5 ms grid:
/// 1e-6).
fn check_rows(t: &Table, car: &Car) -> ([usize; 6], usize) {
    let (time, v, a, s) = (
        t.column("time"),
        t.column("driveline.v"),
        t.column("driveline.a"),
        t.column("driveline.s"),
    );
    let (gear, locked, slip, shifting, torque, traction) = (
        t.column("driveline.gear_engaged"),
        t.column("driveline.clutch_locked"),
        t.column("driveline.wheel_slip"),
        t.column("driveline.shifting"),
        t.column("engine.torque"),
        t.column("driveline.traction_force"),
    );
    let (phi, phi_s) = (fl::PHI.value, fl::PHI_S.value);
    let kappa = fl::H_CG.value / fl::WHEELBASE.value;
    let body = car.m + 2.0 * car.jw / (car.r * car.r);
    let mut checked = [0usize; 6];
    let mut spinning = 0;
    for n in 1..t.rows.len() {
        let k = gear[n] as usize;
        if slip[n] > 0.0 {
            let mu = phi - (phi - phi_s) * slip[n];
            let f = mu * (fl::AXLE_LOAD.value + car.f0 * kappa) * car.m * G / (1.0 + mu * kappa);
            assert!(
                (traction[n] - f).abs() <= 1e-9 * f,
                "t = {}: tyre force {} vs {f}",
                time[n],
                traction[n]
            );
            let expected = (f - car.resistance(v[n])) / body;
            assert!(
                (a[n] - expected).abs() <= 1e-9 * (1.0 + expected.abs()),
                "t = {}: a in spin",
                time[n]
            );
            spinning += 1;
        } else if k >= 1 && locked[n] == 1.0 && shifting[n] == 0.0 {
            let g = car.ratio(k);
            let expected =
                (car.eta * g * torque[n - 1] / car.r - car.resistance(v[n])) / car.m_delta(k);
            assert!(
                (a[n] - expected).abs() <= 1e-9 * (1.0 + expected.abs()),
                "t = {}: a = {} in gear {k}, tractive balance {expected}",
                time[n],
                a[n]
            );
            checked[k] += 1;
        }
    }
    let mut integral = 0.0;
    for n in 1..t.rows.len() {
        integral += 0.5 * (v[n] + v[n - 1]) * (time[n] - time[n - 1]);
    }
    let s_end = *s.last().unwrap();
    assert!(
        (integral - s_end).abs() <= 1e-6 * s_end,
        "S = {s_end}, integral of v = {integral}"
    );
    (checked, spinning)
}

/// How often a run's mode output changes between on and off.
fn switches(x: &[f64], on: fn(f64) -> bool) -> usize {
    (1..x.len()).filter(|&n| on(x[n]) != on(x[n - 1])).count()
}

/// The rows where the gear engaged changes to a higher one.
fn upshifts(t: &Table) -> Vec<usize> {
    let gear = t.column("driveline.gear_engaged");
    let mut last = gear[0];
    let mut rows = Vec::new();
    for (n, &g) in gear.iter().enumerate().skip(1) {
        if g > 0.0 {
            if g > last {
                rows.push(n);
            }
            last = g;
        }
    }
    rows
}

/// The figures of a run through the gears: when each gear engages, the largest
/// acceleration in it, and a table every second.
fn print_figures(t: &Table) {
    let (time, v, a, s, gear) = (
        t.column("time"),
        t.column("driveline.v"),
        t.column("driveline.a"),
        t.column("driveline.s"),
        t.column("driveline.gear_engaged"),
    );
    for k in 1..=4 {
        let rows: Vec<usize> = (0..t.rows.len())
            .filter(|&n| gear[n] as usize == k)
            .collect();
        let peak = rows.iter().map(|&n| a[n]).fold(f64::MIN, f64::max);
        let first = rows[0];
        println!(
            "  gear {k}: from t = {:5.2} s at {:5.1} km/h (S = {:6.1} m), largest a = {peak:.2} m/s2",
            time[first],
            v[first] / KMH,
            s[first]
        );
    }
    println!(
        "  {:>5} {:>8} {:>8} {:>7} {:>4}",
        "t [s]", "S [m]", "v [km/h]", "a", "gear"
    );
    for n in (0..t.rows.len()).step_by(200) {
        println!(
            "  {:5.1} {:8.1} {:8.2} {:7.3} {:4}",
            time[n],
            s[n],
            v[n] / KMH,
            a[n],
            gear[n]
        );
    }
}

#[test]
fn full_throttle_from_standstill_through_the_gears() {
    // Paper Figs. 15-16: S(t), v(t) and a(t) by gear, law (a), full throttle, the
    // clutch engaged over the first second from idle, 0.4 s shifts.
    let car = Car::florida();
    let t = through_the_gears(|_| {});
    let (checked, spinning) = check_rows(&t, &car);
    assert!(
        checked[2..5].iter().all(|&c| c > 100),
        "rows checked per gear: {checked:?}"
    );
    // At phi = 0.75 the wheels spin through 1st (see the tyre-curve test).
    assert!(spinning > 500, "{spinning} rows with the wheels spinning");
    // No chattering, each mode change has its reason. The wheels break away at the launch and
    // regrip in the 1-2 shift's neutral. They break away again as the clutch grabs 2nd and
    // regrip once it has locked (4 changes). The clutch locks at the launch and unlocks and
    // relocks at each of the three shifts (7).
    let tyre = switches(&t.column("driveline.wheel_slip"), |s| s > 0.0);
    let clutch = switches(&t.column("driveline.clutch_locked"), |l| l == 1.0);
    assert_eq!(
        (tyre, clutch),
        (4, 7),
        "tyre and clutch mode changes in 20 s"
    );
    // Law (a): each upshift starts at the maker's speed. On the first row of a shift
    // the car has decelerated for less than one 5 ms step since (0.01 m/s at most).
    let (v, shifting) = (t.column("driveline.v"), t.column("driveline.shifting"));
    let shift_speeds = [fl::V_12, fl::V_23, fl::V_34].map(|x| x.value);
    let starts: Vec<usize> = (1..t.rows.len())
        .filter(|&n| shifting[n] == 1.0 && shifting[n - 1] == 0.0)
        .collect();
    assert_eq!(starts.len(), 3, "three upshifts in 20 s");
    for (&n, want) in starts.iter().zip(shift_speeds) {
        assert!(
            (v[n] - want).abs() < 0.01 && v[n] <= want,
            "upshift at {} m/s, maker's {want}",
            v[n]
        );
    }
    // The published 0-100 km/h of about 14 s and 0-60 mph (96.56 km/h) in 13.2 s (a road test
    // of the Yugo Sana 1.4): each within 10 %. The model's run depends on the launch: the
    // clutch engaged over 1 s moves it 0.1-0.3 s either way. The shift time of 0.3-0.5 s per
    // shift moves it by 0.2 s each: +-0.7 s. It also depends on the mass (+-2 %) and power
    // (52-57 kW) of the public ranges.
    let t100 = time_at(&t, 100.0 * KMH);
    let t60mph = time_at(&t, 96.56 * KMH);
    for (got, want, what) in [
        (t100, published::ZERO_TO_100, "0-100 km/h"),
        (t60mph, published::ZERO_TO_60MPH, "0-60 mph"),
    ] {
        assert!(
            (got - want).abs() <= 0.10 * want,
            "{what} in {got:.2} s, published {want} s"
        );
    }
    println!(
        "Florida 1.4, full throttle from standstill, law (a): 0-100 km/h in {t100:.2} s \
         (published about {} s), 0-60 mph in {t60mph:.2} s (published {} s)",
        published::ZERO_TO_100,
        published::ZERO_TO_60MPH
    );
    print_figures(&t);
}

#[test]
fn the_papers_conditions_clutch_engaged_and_no_shift_time() {
    // Paper section 4: Figs. 15-16 were computed at full throttle with "the clutch
    // which is always connected (the time required for the ratio gear alternation is
    // being neglected)". The same law (a) run with t_shift = 0 and the clutch engaged
    // throughout. An engaged clutch cannot start from rest: it would stall the
    // engine. So the car starts rolling in 1st at the engine's idle speed,
    // v_0 = n_idle r_d / (i_1 i_0) = 5.6 km/h. Each upshift is instantaneous: the
    // clutch, engaged, slips until the engine has come down to the new gear's speed,
    // and traction never stops. The rows obey the same balances as the launch, and the
    // shifts come at the maker's speeds. Without the launch and the two interruptions
    // before 100 km/h the car gets there sooner.
    let car = Car::florida();
    let v_idle = fe::N_IDLE.value * RPM * car.r / car.ratio(1);
    let t = through_the_gears(|j| {
        j.as_object_mut().unwrap().remove("input");
        j["instances"][1]["start"]["v_0"] = json!(v_idle);
        j["instances"][1]["start"]["t_shift"] = json!(0.0);
    });
    let (checked, _) = check_rows(&t, &car);
    assert!(
        checked[1..5].iter().all(|&c| c > 100),
        "rows checked per gear: {checked:?}"
    );
    assert!(t.column("driveline.shifting").iter().all(|&x| x == 0.0));
    let v = t.column("driveline.v");
    let ups = upshifts(&t);
    assert_eq!(ups.len(), 3, "three upshifts in 20 s");
    for (&n, want) in ups.iter().zip([fl::V_12, fl::V_23, fl::V_34]) {
        // The new gear shows on the first row after the located shift: the car has
        // accelerated for less than a 5 ms step since (0.02 m/s at most).
        assert!(
            (v[n] - want.value).abs() < 0.02 && v[n] >= want.value,
            "upshift at {} m/s, maker's {}",
            v[n],
            want.value
        );
    }
    let t100 = time_at(&t, 100.0 * KMH);
    let launch = time_at(&through_the_gears(|_| {}), 100.0 * KMH);
    assert!(t100 < launch, "{t100} s against the launch's {launch} s");
    println!(
        "the paper's conditions (clutch engaged, t_shift = 0, rolling off at {:.1} km/h): \
         100 km/h at {t100:.2} s (the launch with 0.4 s shifts: {launch:.2} s)",
        v_idle / KMH
    );
    print_figures(&t);
}

#[test]
fn the_launch_spins_through_first_whatever_the_falling_branch() {
    // The standstill launch of florida.json with the set's tyre curve: mu falls from phi = 0.75
    // at zero slip to phi_s = 0.64 at full spin. Also with the flat curve phi_s = phi, the most
    // a spinning tyre whose curve peaks at phi can transmit. And on a dry road (phi = 0.9,
    // phi_s = 0.85 phi as in the set). At phi = 0.75 the engine's drive force through 1st is
    // eta i_1 i_0 T / r_d, 4030 N even at n_P. It stays above the most a spinning tyre gives,
    // phi N = 3900 N. So once spinning the wheels cannot slow to the body's speed in 1st. The
    // clutch grabbing 2nd after the shift (160 N.m through i_2 i_0, 4460 N) spins them again.
    // With either curve the spin lasts into 2nd, so it is not an artefact of the falling
    // branch. The flat curve only transmits more while spinning, so it is quicker; what it
    // saves is what the falling branch costs. More grip regrips sooner.
    let launch = |changes: &[(&str, f64)]| {
        let t = run(|j| {
            j["stop"] = json!(20.0);
            for &(k, v) in changes {
                j["instances"][1]["start"][k] = number(v);
            }
        });
        let (time, slip, gear) = (
            t.column("time"),
            t.column("driveline.wheel_slip"),
            t.column("driveline.gear_engaged"),
        );
        let spin: Vec<usize> = (0..t.rows.len()).filter(|&n| slip[n] > 0.0).collect();
        let last = *spin.last().unwrap();
        (time_at(&t, 100.0 * KMH), time[last], gear[last])
    };
    let set = launch(&[]);
    let flat = launch(&[("phi_s", fl::PHI.value)]);
    let dry = launch(&[("phi", 0.9), ("phi_s", 0.9 * 0.85)]);
    for (name, r) in [("set", set), ("flat", flat), ("dry", dry)] {
        println!(
            "launch, tyre curve {name}: 0-100 km/h in {:.2} s, the wheels spin until t = {:.2} s (gear {})",
            r.0, r.1, r.2
        );
    }
    assert!(
        set.2 >= 2.0 && flat.2 >= 2.0,
        "spin ends in gear {} / {}",
        set.2,
        flat.2
    );
    assert!(flat.0 < set.0, "flat curve {} s, set {} s", flat.0, set.0);
    assert!(dry.1 < set.1, "dry road spins until {} s", dry.1);
    println!(
        "  the falling branch costs {:.2} s of the 0-100 km/h time",
        set.0 - flat.0
    );
}

#[test]
fn top_speed_is_the_power_balance_in_fifth() {
    // Full throttle in 5th from 165 km/h for 300 s. The approach's time constant is about 25 s,
    // so the speed has settled to 1e-7. It settles where
    // eta i_5 i_0 T(w) / r_d = f m g + rho C_d A v^2 / 2 with w = i_5 i_0 v / r_d. That holds
    // for the paper's constant f = f_0 (the default). It holds with Wong's speed term for car
    // tyres too, f = f_0 + 0.01 v / (160 km/h) (f_v = 0.01). Wong states it for moderate
    // speeds, so at 160 km/h it is an extrapolation.
    let florida = Car::florida();
    let e = Engine::new(fe::P_EMAX.value);
    let mut kmh = [0.0; 2];
    for (i, fv) in [0.0, 0.01].into_iter().enumerate() {
        let car = Car {
            fv,
            ..Car::florida()
        };
        let balance = car.balance(&e, 5, 40.0, 48.0);
        let top = flying(
            &[],
            &[
                ("v_0", 165.0 * KMH),
                ("shift_law", 0.0),
                ("gear", 5.0),
                ("f_v", fv),
            ],
            300.0,
        );
        let v_top = *top.column("driveline.v").last().unwrap();
        assert!(
            (v_top - balance).abs() <= 1e-6 * balance,
            "f_v = {fv}: top speed {v_top} m/s, power balance {balance} m/s"
        );
        kmh[i] = v_top / KMH;
    }
    // In 4th the governor holds the engine below n_max, lower than 5th's top speed.
    let fourth = flying(
        &[],
        &[("v_0", 140.0 * KMH), ("shift_law", 0.0), ("gear", 4.0)],
        300.0,
    );
    let v4 = *fourth.column("driveline.v").last().unwrap();
    assert!(v4 / KMH < kmh[0]);
    // Published: 93 mph (150 km/h) to 97 mph (156 km/h) for the Yugo Sana 1.4, the
    // issue's "about 150-160 km/h". The model lies above it by the power balance: the
    // set's road load at 160 km/h is smaller than what eta P reaches the wheels with.
    // What the top of the band (160 km/h) would need, each alone, from the same
    // balance in 5th: a drag area C_d A, a frontal area at the public C_d = 0.31, or
    // a power at the wheels eta P_emax. Take the frontal area of a 1.658 m x 1.410 m
    // hatchback (80-85 % of width x height). Then none of them is in the public ranges
    // (C_d 0.28-0.31, P_emax 52-57 kW). That is the model's miss.
    let v_band = published::TOP_SPEED_KMH.1 * KMH;
    let k = florida.ratio(5);
    let w = k * v_band / florida.r;
    let force = florida.eta * k * e.torque(w) / florida.r;
    let rolling = florida.f0 * florida.m * G;
    let cd_a = (force - rolling) / (0.5 * fl::RHO.value * v_band * v_band);
    let area = cd_a / fl::C_D.value;
    let wheel_power = fe::P_EMAX.value * florida.eta * florida.resistance(v_band) / force;
    let fill = area / (1.658 * 1.410);
    assert!(
        fill > 0.85,
        "160 km/h would need A = {area:.2} m2, {:.0} % of width x height: within reach",
        100.0 * fill
    );
    // The 5th gear moves it too. The Fiat Tipo 1.4 shares the engine and has a longer 5th
    // (33.2 km/h per 1000 rpm, florida.rs). With it the engine runs below n_P at top
    // speed, where it gives less than P_emax.
    let tipo = {
        let mut car = Car::florida();
        car.gears[4] = 1000.0 * RPM * car.r / (33.2 * KMH) / car.i0;
        car.balance(&e, 5, 35.0, 50.0)
    };
    let (lo_pub, hi_pub) = published::TOP_SPEED_KMH;
    println!(
        "top speed in 5th: {:.1} km/h with the paper's constant f_0 (default), {:.1} km/h with \
         Wong's speed term (f_v = 0.01); {:.1} km/h in 4th (governed); published {lo_pub}-{hi_pub} km/h",
        kmh[0],
        kmh[1],
        v4 / KMH
    );
    println!(
        "  160 km/h would need C_d A = {cd_a:.3} m2 (the set has {:.3}), i.e. A = {area:.2} m2 \
         at C_d = {} ({:.0} % of width x height), or eta P_emax = {:.1} kW at the wheels (the set \
         has {:.1})",
        fl::C_D.value * fl::A.value,
        fl::C_D.value,
        100.0 * fill,
        wheel_power / 1e3,
        florida.eta * fe::P_EMAX.value / 1e3
    );
    println!(
        "  with the Tipo 1.4's 5th (33.2 km/h per 1000 rpm, i_5 = {:.3}): {:.1} km/h (power balance)",
        1000.0 * RPM * florida.r / (33.2 * KMH) / florida.i0,
        tipo / KMH
    );
}

#[test]
fn elasticity_in_3rd_and_5th_grows_with_engine_power() {
    // Paper Figs. 20-24: 60-100 km/h in 3rd, 80-120 km/h in 5th, full throttle, for
    // three maximum powers (the Florida's 52 kW and about 15 % either side). Each time
    // against the tractive balance's t = integral of dv / a(v) (Simpson, 4000 panels):
    // within 5e-4. The co-simulation holds the engine torque over each 5 ms step, i.e.
    // delays it by about h/2, which on a run of about 10 s is of order
    // h / (2 * 10 s) = 2.5e-4.
    let car = Car::florida();
    let mut last = (f64::MAX, f64::MAX);
    let mut worst: f64 = 0.0;
    println!("elasticity, full throttle: P_emax, 3rd 60-100 km/h, 5th 80-120 km/h");
    for p in [45e3, 52e3, 60e3] {
        let e = Engine::new(p);
        let mut times = [0.0; 2];
        for (i, (k, v1, v2)) in [(3usize, 60.0, 100.0), (5, 80.0, 120.0)]
            .into_iter()
            .enumerate()
        {
            let (v1, v2) = (v1 * KMH, v2 * KMH);
            let t = flying(
                &[("P_emax", p)],
                &[("v_0", v1), ("shift_law", 0.0), ("gear", k as f64)],
                40.0,
            );
            let got = time_at(&t, v2);
            let n = 4000;
            let hq = (v2 - v1) / n as f64;
            let f = |j: usize| 1.0 / car.accel(&e, k, v1 + j as f64 * hq);
            let mut sum = f(0) + f(n);
            for j in 1..n {
                sum += if j % 2 == 1 { 4.0 } else { 2.0 } * f(j);
            }
            let want = sum * hq / 3.0;
            assert!(
                (got - want).abs() <= 5e-4 * want,
                "P = {p} W, gear {k}: {got} s vs {want} s"
            );
            worst = worst.max((got - want).abs() / want);
            times[i] = got;
        }
        assert!(
            times[0] < last.0 && times[1] < last.1,
            "more power must be quicker"
        );
        last = (times[0], times[1]);
        println!(
            "  {:4.0} kW: {:5.2} s (mean {:.2} m/s2), {:5.2} s (mean {:.2} m/s2)",
            p / 1e3,
            times[0],
            40.0 * KMH / times[0],
            times[1],
            40.0 * KMH / times[1]
        );
    }
    println!("  co-simulation vs the tractive balance's integral: {worst:.1e} at most");
}

#[test]
fn shift_law_d_is_quickest_and_the_laws_at_n_t_slowest() {
    // Paper Fig. 14 over the same range, 20-100 km/h from a flying start in drive: the four laws
    // and law (b)'s shift at n_T. (d) holds the engine at n_P, so it always delivers P_emax, the
    // most there is. It must be the quickest, as the paper found. (c) holds n_T, where the
    // engine gives only P_emax e_n (3 - e_n) / 2 = 62.5 %. (b) at n_T runs between n_T and below
    // it. Both must be slower than every law that uses the engine up to n_P. (a) and (b) at n_P
    // differ only in the shift speed, 6250 rpm (derived, not published) against
    // n_P = 6000 rpm. Their order follows from that assumed number, so it is reported, not
    // asserted.
    let p_emax = fe::P_EMAX.value;
    let e_n = fe::E_N.value;
    let mut times = Vec::new();
    for (law, at_n_t) in [(1, false), (2, false), (2, true), (3, false), (4, false)] {
        let t = flying(
            &[],
            &[
                ("v_0", 20.0 * KMH),
                ("shift_law", f64::from(law)),
                ("b_at_n_T", f64::from(u8::from(at_n_t))),
                ("gear", 1.0),
            ],
            60.0,
        );
        times.push(time_at(&t, 100.0 * KMH));
        if law >= 3 {
            // While the CVT holds its target, the engine runs exactly there.
            let want = if law == 4 {
                p_emax
            } else {
                p_emax * e_n * (3.0 - e_n) / 2.0
            };
            let (speed, power) = (t.column("driveline.engine_speed"), t.column("engine.power"));
            let target = if law == 4 {
                fe::N_P.value
            } else {
                fe::N_P.value * e_n
            } * RPM;
            let held: Vec<f64> = speed
                .iter()
                .zip(&power)
                .filter(|(w, _)| (**w - target).abs() <= 1e-9 * target)
                .map(|(_, p)| *p)
                .collect();
            assert!(
                held.len() > 1000,
                "law {law} held its target for {} rows",
                held.len()
            );
            for p in held {
                assert!(
                    (p - want).abs() <= 1e-9 * want,
                    "law {law}: engine power {p} W"
                );
            }
        }
    }
    let [a, b, b_t, c, d] = [times[0], times[1], times[2], times[3], times[4]];
    println!(
        "shift laws, 20-100 km/h: (a) {a:.2} s, (b) at n_P {b:.2} s, (b) at n_T {b_t:.2} s, \
         (c) {c:.2} s, (d) {d:.2} s"
    );
    assert!(
        d < a && d < b && d < b_t && d < c,
        "(d) quickest: {times:?}"
    );
    assert!(
        c.min(b_t) > a.max(b),
        "(c) and (b) at n_T slowest: {times:?}"
    );
    println!(
        "  (a) vs (b) at n_P: {} by {:.2} s, from the assumed 6250 rpm of (a)'s shift speeds",
        if a < b { "(a) quicker" } else { "(b) quicker" },
        (a - b).abs()
    );
    // The CVT shares the step gearbox's eta = 0.90, which favours (d). A push-belt CVT
    // passes about 88 % (en.wikipedia, "Continuously variable transmission", read
    // 2026-12-15), with the final drive's 98 % (typical value) about 0.86: (d) must
    // still be quicker than (a), or the paper's ranking would hinge on the shared eta.
    let d_belt = time_at(
        &flying(
            &[],
            &[
                ("v_0", 20.0 * KMH),
                ("shift_law", 4.0),
                ("gear", 1.0),
                ("eta", 0.86),
            ],
            60.0,
        ),
        100.0 * KMH,
    );
    assert!(d_belt < a, "(d) with eta = 0.86: {d_belt} s, (a) {a} s");
    println!("  (d) with a belt CVT's eta = 0.86: {d_belt:.2} s");
}

#[test]
fn an_fmpy_master_agrees_with_the_runner() {
    // The standstill run of florida.json, every step recorded, stepped again by a
    // small Gauss-Seidel master over two FMPy FMU2Slaves (tests/python/driveline_fmpy.py).
    let dir = tempfile::tempdir().unwrap();
    let (table, file) = run_in(&dir, |j| {
        j["stop"] = json!(20.0);
        j["output_interval"] = j["step"].clone();
    });
    assert_eq!(table.rows.len(), 4001);
    let out = dir.path().join("out.csv");
    e2e::run_python_file(
        "driveline_fmpy.py",
        &[
            "master",
            e2e::fmu("Engine").to_str().unwrap(),
            e2e::fmu("Driveline").to_str().unwrap(),
            file.to_str().unwrap(),
            out.to_str().unwrap(),
        ],
    );
}

#[test]
fn the_launch_is_first_order_in_the_communication_step() {
    // The Gauss-Seidel master holds the Engine's torque over each step (the Driveline
    // locates its own events inside), so the result is first order in the step: the
    // 0-100 km/h time of the launch at 5, 2.5 and 1.25 ms. First order halves the
    // error with the step, so the two differences must be in the ratio 2; the next
    // order still shows at 10 ms (2.4 there), so 20 % is allowed. Richardson's
    // extrapolation then estimates the error at florida.json's 5 ms.
    let t100 = |h: f64| {
        let t = run(|j| {
            j["stop"] = json!(16.0);
            j["step"] = json!(h);
            j["output_interval"] = json!(h);
        });
        time_at(&t, 100.0 * KMH)
    };
    let [t5, t2, t1] = [t100(0.005), t100(0.0025), t100(0.00125)];
    let ratio = (t5 - t2) / (t2 - t1);
    assert!(
        (ratio - 2.0).abs() <= 0.4,
        "differences {} and {} s: ratio {ratio}",
        t5 - t2,
        t2 - t1
    );
    let limit = t1 - (t2 - t1);
    println!(
        "0-100 km/h at 5 / 2.5 / 1.25 ms: {t5:.4} / {t2:.4} / {t1:.4} s (ratio {ratio:.2}); \
         the 5 ms step's error is {:.3} s = {:.3} %",
        t5 - limit,
        100.0 * (t5 - limit) / limit
    );
}
