//! The Crash model through the export kit's instance code (`Direct`): the same
//! state machine, checks and FMU states as through the C ABI.

// An integration test: helpers may unwrap and panic (clippy.toml allows it in #[test] only).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::G as STANDARD_GRAVITY;

use crash::*;
use fmu_export::{Direct, Var};
use std::path::Path;

const RESOURCES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/resources");

fn playback(changes: &[(Var, f64)], file: Option<&str>) -> Result<Direct<Crash>, String> {
    let strings: Vec<(Var, &str)> = file.map(|f| (RECORD_FILE, f)).into_iter().collect();
    Direct::<Crash>::build(changes, &strings, Some(Path::new(RESOURCES))).map_err(|e| e.to_string())
}

fn table1() -> record::Record {
    record::read(&Path::new(RESOURCES).join("table1.csv")).unwrap()
}

#[test]
fn the_default_plays_back_table1_row_by_row() {
    let r = table1();
    let d = pulse::forward_differences(&r.t, &r.x).unwrap();
    let mut fmu = playback(&[(G, 10.0)], None).unwrap();
    for i in 0..r.t.len() {
        if i > 0 {
            fmu.step(0.008).unwrap();
        }
        // Each communication point is a sample (up to the master's time rounding):
        // the library's values to rounding (1e-12 of the largest).
        assert!((fmu[X] - d.x[i]).abs() < 1e-15, "x at row {}", i + 1);
        assert!((fmu[VEL] - d.v[i]).abs() < 1e-12, "v at row {}", i + 1);
        assert!((fmu[A] - d.a[i]).abs() < 1e-9, "a at row {}", i + 1);
        assert!(
            (fmu[A_G] - d.a[i] / 10.0).abs() < 1e-10,
            "a_g at row {}",
            i + 1
        );
    }
    // At the end, the criteria of the whole record.
    let p = criteria::pulse(&r.t, &d.a, 10.0).unwrap();
    let def = criteria::deformation(&r.t, &d.x, &d.v).unwrap();
    assert_eq!(fmu[A_PEAK_G], p.a_peak_g);
    assert_eq!(fmu[T_PEAK], p.t_peak);
    assert_eq!(fmu[CLIP3MS_G], p.clip3ms_g);
    assert_eq!(fmu[GSI], p.gsi);
    assert_eq!(fmu[HIC15], p.hic15.value);
    assert_eq!(fmu[HIC36], p.hic36.value);
    assert_eq!(fmu[DELTA_V], p.delta_v);
    assert_eq!(fmu[X_MAX], def.x_max);
    assert_eq!(fmu[T_X_MAX], def.t_x_max);
    assert_eq!(fmu[X_PERM], def.x_perm);
    assert_eq!(fmu[T_X_PERM], def.t_x_perm);
    assert_eq!(fmu[RESTITUTION], def.restitution);
    assert_eq!(fmu[ONE_SIGN], 0.0);
    // Past the record's end: the FMU ends there (fmi2Discard, terminated), and
    // steps no further.
    // (The master's 20 steps of 8 ms end a rounding past 0.16 s: nothing is left.)
    let e = fmu.step(0.008).unwrap_err();
    assert!(
        matches!(e, fmu_export::Error::Ended { at, .. } if (at - 0.16).abs() < 1e-15),
        "{e}"
    );
    assert!(e.to_string().contains("table1.csv ends at 0.16 s"), "{e}");
    assert!(fmu.terminated());
    assert!((fmu.time() - 0.16).abs() < 1e-15);
    assert_eq!(fmu[X_PERM], def.x_perm);
    let again = fmu.step(0.008).unwrap_err().to_string();
    assert!(again.contains("illegal call sequence"), "{again}");
}

#[test]
fn a_step_across_the_records_end_ends_at_it() {
    // From 0.152 s, a step of 12 ms ends at the last sample (0.16 s). It gives the
    // outputs and criteria of the whole record, as a run that steps onto it.
    let mut across = playback(&[], None).unwrap();
    let mut onto = playback(&[], None).unwrap();
    for _ in 0..19 {
        across.step(0.008).unwrap();
        onto.step(0.008).unwrap();
    }
    onto.step(0.008).unwrap();
    let e = across.step(0.012).unwrap_err();
    assert!(
        matches!(e, fmu_export::Error::Ended { at, .. } if at == 0.16),
        "{e}"
    );
    assert!(across.terminated() && !onto.terminated());
    // onto's time is 20 steps of 8 ms: 0.16 to rounding.
    assert_eq!(across.time(), 0.16);
    assert!((onto.time() - 0.16).abs() < 1e-15);
    // Bit for bit (NaN, the start of a variable never computed, is its own).
    assert_eq!(
        format!("{:?}", across.values()),
        format!("{:?}", onto.values())
    );
}

#[test]
fn criteria_run_with_the_record() {
    // Half way (80 ms), the criteria are those of the first 11 samples.
    let r = table1();
    let d = pulse::forward_differences(&r.t, &r.x).unwrap();
    let mut fmu = playback(&[], None).unwrap();
    for _ in 0..10 {
        fmu.step(0.008).unwrap();
    }
    let p = criteria::pulse(&r.t[..11], &d.a[..11], STANDARD_GRAVITY).unwrap();
    assert_eq!(fmu[HIC36], p.hic36.value);
    assert_eq!(fmu[GSI], p.gsi);
    assert_eq!((fmu[X_MAX], fmu[T_X_MAX]), (0.1126, 0.080));
    // Between samples x, v, a interpolate; the criteria wait for the next sample.
    fmu.step(0.004).unwrap();
    assert!((fmu[X] - (0.1126 + 0.1097) / 2.0).abs() < 1e-15);
    assert_eq!(fmu[GSI], p.gsi);
}

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn malformed_record_files_are_refused_at_initialisation() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("missing.csv", None, "cannot read"),
        (
            "cell.csv",
            Some("t,x\n0,0\n0.008,0.001\n0.016,1 mm\n"),
            "line 4, column 2: \"1 mm\" is not a finite number",
        ),
        (
            "time.csv",
            Some("0,0\n0.008,0.001\n0.008,0.002\n"),
            "line 3, column 1: time 0.008 s does not increase",
        ),
        (
            "short.csv",
            Some("0,0\n0.008,0.001\n"),
            "line 2: the record ends after 2 samples; at least 3 are needed",
        ),
    ];
    for (name, text, message) in cases {
        let path = match text {
            Some(t) => write(&dir, name, t),
            None => dir.path().join(name).to_string_lossy().into_owned(),
        };
        let e = playback(&[], Some(&path))
            .err()
            .unwrap_or_else(|| panic!("{name} was accepted"));
        assert!(e.contains(&format!("record_file: {path}")), "{name}: {e}");
        assert!(e.contains(message), "{name}: {e}");
        println!("{name}: {e}");
    }
}

#[test]
fn a_users_record_plays_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        &dir,
        "mine.csv",
        "time,displacement\n0.1,0\n0.2,0.01\n0.3,0.04\n0.4,0.09\n",
    );
    // The record starts at 0.1 s: the start time must lie in it.
    let e = playback(&[], Some(&path)).err().unwrap();
    assert!(e.contains("start time 0 s lies outside the record"), "{e}");
}

#[test]
fn the_table1_record_is_too_coarse_for_cfc_60() {
    let e = playback(&[(CFC_FILTER, 1.0)], None).err().unwrap();
    assert!(
        e.contains("CFC 60 needs a sample rate of at least 600 Hz; the record has 125 Hz"),
        "{e}"
    );
    assert!(e.contains("cfc_filter = true, cfc = 60"), "{e}");
    assert!(
        e.contains(
            "which allows no J211 class: those need at least 600 Hz, and at 125 Hz the highest \
             CFC is 12.5, an extrapolation of J211's formula"
        ),
        "{e}"
    );
    // CFC 12 runs at 125 Hz (10 CFC = 120 Hz): the formula outside J211's classes.
    let fmu = playback(&[(CFC_FILTER, 1.0), (CFC, 12.0)], None).unwrap();
    assert!(fmu[X].is_finite());
}

#[test]
fn without_a_resource_location_the_default_record_is_named() {
    let e = Direct::<Crash>::build(&[], &[], None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("\"table1.csv\""), "{e}");
}

/// Mode 1 with a set's parameters.
fn barrier(set: &sets::Set, h_max: f64) -> Direct<Crash> {
    let mut c = vec![
        (MODE, 1.0),
        (M, set.mass),
        (V0, set.speed),
        (UNLOAD_RATIO, set.unload_ratio),
        (ZETA, set.zeta),
        (H_MAX, h_max),
    ];
    for (i, (x, f)) in set.points.iter().enumerate() {
        c.push(([X_LOAD1, X_LOAD2, X_LOAD3][i], *x));
        c.push(([F_LOAD1, F_LOAD2, F_LOAD3][i], *f));
    }
    if let Some(e) = set.engine {
        c.extend([
            (M_ENGINE, e.mass),
            (OMEGA_MOUNT, e.mount_omega),
            (ZETA_MOUNT, e.mount_zeta),
        ]);
        match e.front {
            Some((gap, f, x)) => c.extend([
                (ENGINE_FRONT, 1.0),
                (GAP_ENGINE, gap),
                (F_ENGINE, f),
                (X_ENGINE, x),
            ]),
            None => c.push((ENGINE_FRONT, 0.0)),
        }
    }
    Direct::<Crash>::build(&c, &[], None).unwrap()
}

/// The fragile pedal joint per unit mass (1 kg, forces in N = m/s²) from Table 1's
/// arrival, as a set: a loading curve that falls and rises again.
fn fragile_joint() -> sets::Set {
    let arrival = joint::arrival(&table1()).unwrap();
    let curve = joint::FRAGILE.curve(&arrival).unwrap();
    sets::Set {
        name: joint::FRAGILE.name,
        mass: 1.0,
        speed: arrival.v,
        points: curve.points,
        unload_ratio: 20.0,
        zeta: 0.0,
        engine: None,
    }
}

#[test]
fn mode_1_runs_the_library_model() {
    // Every set, 0.3 s in communication steps of 1 ms, against the library's own run with the
    // same internal step, 1e-4 s. The FMU steps from one 0.1 ms grid sample to the next by that
    // interval itself, not by a difference of times. It feeds the criteria the same samples at
    // the same times, so everything is equal to the bit.
    for set in [
        sets::VEHICLE,
        sets::vehicle_damped().unwrap(),
        sets::vehicle_front_engine().unwrap(),
        sets::vehicle_rear_engine().unwrap(),
        fragile_joint(),
    ] {
        let mut fmu = barrier(&set, 1e-4);
        for _ in 0..300 {
            fmu.step(1e-3).unwrap();
        }
        let run = set.impact().unwrap().run(1e-4, 0.3).unwrap();
        let p = criteria::pulse(&run.t, &run.a, STANDARD_GRAVITY).unwrap();
        let d = criteria::deformation(&run.t, &run.x, &run.v).unwrap();
        let n = run.t.len() - 1;
        let close = |a: f64, b: f64, what: &str| assert_eq!(a, b, "{}: {what}", set.name);
        close(fmu[X], run.x[n], "x");
        close(fmu[VEL], run.v[n], "v");
        close(fmu[A_PEAK_G], p.a_peak_g, "a_peak_g");
        close(fmu[T_PEAK], p.t_peak, "t_peak");
        close(fmu[HIC15], p.hic15.value, "HIC15");
        close(fmu[HIC36], p.hic36.value, "HIC36");
        close(fmu[GSI], p.gsi, "GSI");
        close(fmu[CLIP3MS_G], p.clip3ms_g, "clip3ms_g");
        close(fmu[DELTA_V], p.delta_v, "delta_v");
        close(fmu[X_MAX], d.x_max, "x_max");
        close(fmu[X_PERM], d.x_perm, "x_perm");
        close(fmu[RESTITUTION], d.restitution, "restitution");
        assert_eq!(fmu[ONE_SIGN] == 1.0, p.one_sign, "{}: one_sign", set.name);
    }
}

#[test]
fn fmu_states_restore_the_run() {
    let mut fmu = barrier(&sets::vehicle_front_engine().unwrap(), 1e-4);
    for _ in 0..40 {
        fmu.step(1e-3).unwrap();
    }
    let saved = fmu.save();
    let bytes = fmu.serialize().unwrap();
    let run_on = |fmu: &mut Direct<Crash>| -> Vec<f64> {
        for _ in 0..60 {
            fmu.step(1e-3).unwrap();
        }
        [X, VEL, A, HIC15, GSI, CLIP3MS_G, X_MAX, RESTITUTION]
            .iter()
            .map(|&v| fmu[v])
            .collect()
    };
    let first = run_on(&mut fmu);
    fmu.restore(&saved).unwrap();
    assert_eq!(run_on(&mut fmu), first, "restored in memory");
    fmu.restore_serialized(&bytes).unwrap();
    assert_eq!(run_on(&mut fmu), first, "restored from bytes");
}

#[test]
fn barrier_parameters_are_checked() {
    let build = |c: &[(Var, f64)]| {
        let mut all = vec![(MODE, 1.0)];
        all.extend_from_slice(c);
        Direct::<Crash>::build(&all, &[], None)
            .err()
            .map(|e| e.to_string())
    };
    let e = build(&[(X_LOAD2, 0.1)]).unwrap();
    assert!(e.contains("0 < x_load1 < x_load2 < x_load3"), "{e}");
    let e = build(&[(F_LOAD3, 100e3)]).unwrap();
    assert!(e.contains("F_load3 > F_load2"), "{e}");
    let e = build(&[(H_MAX, 1e-2)]).unwrap();
    assert!(e.contains("h_max = 0.01 is out of range"), "{e}");
    // Unloading a million times stiffer than 480.6 kN/m on 1000 kg: ω_u = 21 923 rad/s,
    // so RK4 needs h ≤ 0.2/ω_u = 9.123e-6 s.
    let e = build(&[(UNLOAD_RATIO, 1e6)]).unwrap();
    assert!(
        e.contains("h_max = 0.0001 s is too large") && e.contains("9.123e-6 s"),
        "{e}"
    );
    let e = build(&[(UNLOAD_RATIO, 0.5)]).unwrap();
    assert!(e.contains("unload_ratio = 0.5 is out of range"), "{e}");
}

#[test]
fn the_criteria_sample_a_fixed_grid_whatever_h_max() {
    // The same impact at h_max = 1e-4 and 1e-6 s: the criteria take the pulse on the same
    // 10 kHz grid, so they differ only by RK4's error at 1e-4 s. Take the unloading quarter
    // wave of ω_u = √(100 · 480.6e3 / 1000) = 219 rad/s. Its phase error (h ω)⁴/120 per radian
    // bounds that error by 4e-8, its amplitude error (h ω)⁵ π/288 by 6e-11. GSI and delta_v,
    // whose samples straddle the fast unloading, err more; 1e-9.
    //
    // The FMU state holds HIC36's history of the last 36 ms (362 samples of 16 bytes: 5.8 kB),
    // a few clip events, the values and the kit's header. It must be under 10 kB and equal at
    // both steps. After ten times as long it may be larger only by the sample index's varint
    // (at most 10 bytes).
    let run = |h_max: f64, duration: f64| {
        let mut fmu = barrier(&sets::VEHICLE, h_max);
        for _ in 0..(duration / 1e-3).round() as usize {
            fmu.step(1e-3).unwrap();
        }
        let size = fmu.serialize().unwrap().len();
        (fmu, size)
    };
    let (coarse, size) = run(1e-4, 0.3);
    let (fine, fine_size) = run(1e-6, 0.3);
    for (v, name) in [
        (A_PEAK_G, "a_peak_g"),
        (CLIP3MS_G, "clip3ms_g"),
        (GSI, "GSI"),
        (HIC15, "HIC15"),
        (HIC36, "HIC36"),
        (DELTA_V, "delta_v"),
        (X_MAX, "x_max"),
        (X_PERM, "x_perm"),
        (RESTITUTION, "restitution"),
    ] {
        let (a, b) = (coarse[v], fine[v]);
        assert!(
            (a - b).abs() <= 1e-9 * b.abs(),
            "{name}: {a} at 1e-4 s, {b} at 1e-6 s"
        );
    }
    assert_eq!(coarse[T_PEAK], fine[T_PEAK], "t_peak, a grid time");
    let (_, long_size) = run(1e-4, 3.0);
    println!("FMU state: {size} bytes (h_max 1e-4 s, 0.3 s), {fine_size} (1e-6 s), {long_size} (1e-4 s, 3 s)");
    assert!(
        size < 10_000 && fine_size == size && long_size <= size + 10,
        "{size}, {fine_size}, {long_size}"
    );
}

#[test]
fn steps_off_the_grid_wait_for_the_next_sample() {
    // Communication steps of 0.25 ms: every other one ends between grid samples. The state
    // there is integrated to the step's end (x, v, a are the body's now); the criteria wait for
    // the next 0.1 ms sample. After 0.3 s (a grid time) all agree with the 1 ms run to RK4's
    // error across the split steps (bound 3e-10 as in the test above; 1e-9).
    let mut fmu = barrier(&sets::VEHICLE, 1e-4);
    let mut reference = barrier(&sets::VEHICLE, 1e-4);
    for _ in 0..1200 {
        fmu.step(2.5e-4).unwrap();
    }
    for _ in 0..300 {
        reference.step(1e-3).unwrap();
    }
    for (v, name) in [
        (X, "x"),
        (VEL, "v"),
        (GSI, "GSI"),
        (HIC36, "HIC36"),
        (X_PERM, "x_perm"),
    ] {
        let (a, b) = (fmu[v], reference[v]);
        assert!((a - b).abs() <= 1e-9 * b.abs(), "{name}: {a} vs {b}");
    }
    // Half way through a 0.1 ms interval the criteria are those of the last sample.
    let mut half = barrier(&sets::VEHICLE, 1e-4);
    half.step(0.01).unwrap();
    let gsi = half[GSI];
    half.step(5e-5).unwrap();
    assert_eq!(half[GSI], gsi);
    assert!(half[X] > 0.0);
}

#[test]
fn a_state_is_not_restored_on_a_changed_record() {
    // Deserialising a state rebuilds the model, which reads record_file again. The
    // state remembers the record's checksum: the same file restores and continues
    // as before; a changed file is refused, naming it; a vanished one too.
    let dir = tempfile::tempdir().unwrap();
    let text = "time,displacement\n0,0\n0.001,0.001\n0.002,0.004\n0.003,0.009\n0.004,0.016\n";
    let path = write(&dir, "mine.csv", text);
    let mut fmu = playback(&[], Some(&path)).unwrap();
    fmu.step(0.002).unwrap();
    let bytes = fmu.serialize().unwrap();
    fmu.step(0.002).unwrap();
    let end = (fmu[X], fmu[GSI]);
    fmu.restore_serialized(&bytes).unwrap();
    fmu.step(0.002).unwrap();
    assert_eq!((fmu[X], fmu[GSI]), end, "restored on the same record");
    // One digit changed: the same length, other data.
    std::fs::write(&path, text.replace("0.009", "0.008")).unwrap();
    let e = fmu.restore_serialized(&bytes).unwrap_err().to_string();
    assert!(
        e.contains(&format!(
            "record_file {path}: the state was saved with a record of checksum"
        )) && e.contains("it has changed since"),
        "{e}"
    );
    std::fs::remove_file(&path).unwrap();
    let e = fmu.restore_serialized(&bytes).unwrap_err().to_string();
    assert!(e.contains("cannot read"), "{e}");
}
