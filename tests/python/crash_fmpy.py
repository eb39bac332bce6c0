"""Checks of Crash.fmu through FMPy, against paper 3's Table 1, SciPy and closed forms.

Run by tests/tests/crash_fmpy.rs as `python crash_fmpy.py <check> <Crash.fmu>`; each
check raises AssertionError with the numbers when it fails. The references are
independent of the Rust code: the paper's printed numbers, scipy.signal (butter,
filtfilt), the closed forms of the linear spring, and brute-force criteria in numpy.
"""
import math
import os
import sys
import tempfile

import numpy as np
import fmpy
from fmu_checks import assert_refused
from scipy import signal

# Paper 3, Table 1: t [ms], x [mm], v [m/s], a [g] as printed.
TABLE1 = [
    (0, 0.0, 0.32, -4.9), (8, 2.5, -0.07, 19.9), (16, 2.0, 1.52, -6.0),
    (24, 14.1, 1.04, -2.3), (32, 22.4, 0.86, 10.7), (40, 29.3, 1.72, 9.1),
    (48, 43.0, 2.45, 24.0), (56, 62.5, 4.36, -36.4), (64, 97.4, 1.45, -12.6),
    (72, 109.1, 0.45, -10.1), (80, 112.6, -0.37, -7.1), (88, 109.7, -0.93, 1.3),
    (96, 102.2, -0.83, 2.1), (104, 95.6, -0.66, 3.1), (112, 90.3, -0.42, 2.0),
    (120, 87.0, -0.26, 0.6), (128, 84.9, -0.21, -3.5), (136, 83.2, -0.49, 2.9),
    (144, 79.4, -0.25, 0.7), (152, 77.3, -0.19, 0.8), (160, 75.8, -0.13, 5.0),
]
G0 = 9.80665


def close(actual, expected, tol, what):
    assert abs(actual - expected) <= tol, \
        f"{what}: got {actual!r}, expected {expected!r} (tolerance {tol})"


def check_defaults(fmu):
    """The default experiment plays back Table 1, one row per communication step."""
    r = fmpy.simulate_fmu(fmu)
    assert len(r) == 21, f"{len(r)} rows, Table 1 has 21"
    for i, (t, x, v, a) in enumerate(TABLE1):
        close(r["time"][i], t / 1000, 1e-12, f"time of row {i + 1}")
        close(r["x"][i], x / 1000, 1e-12, f"x of row {i + 1}")
        # Rows 1-20: the printed speeds are forward differences of x, rounded to 0.01
        # with some digitising noise; 0.015 m/s is the bound of issue 9 (row 18 is
        # exactly 0.015 off: -0.475 against -0.49). Row 21 needs x at 168 ms.
        if i < 20:
            close(r["v"][i], v, 0.015 + 1e-12, f"v of row {i + 1}")
    # The criteria of the whole record at the end, against hand values: the largest |a|
    # is (109.1 - 2 * 97.4 + 62.5) mm / (8 ms)^2 = -362.5 m/s2 at 56 ms; the maximum
    # deformation 112.6 mm at 80 ms; 75.8 mm at the end.
    end = r[-1]
    close(end["a_peak_g"], 362.5 / G0, 1e-9, "a_peak_g")
    close(end["t_peak"], 0.056, 1e-12, "t_peak")
    close(end["x_max"], 0.1126, 1e-12, "x_max")
    close(end["t_x_max"], 0.080, 1e-12, "t_x_max")
    close(end["x_perm"], 0.0758, 1e-12, "x_perm")
    close(end["restitution"], 0.9375 / 4.3625, 1e-12, "restitution")
    assert not end["one_sign"], "Table 1's acceleration changes sign"
    print(f"Table 1 played back: peak {end['a_peak_g']:.2f} g at {end['t_peak'] * 1e3:.0f} ms, "
          f"3 ms clip {end['clip3ms_g']:.2f} g, GSI {end['GSI']:.2f}, HIC15 {end['HIC15']:.2f}, "
          f"HIC36 {end['HIC36']:.2f}, delta_v {end['delta_v']:.3f} m/s, x_max {end['x_max'] * 1e3:.1f} mm, "
          f"x_perm {end['x_perm'] * 1e3:.1f} mm, restitution {end['restitution']:.3f}")


def check_g_column(fmu):
    """The printed g column is a / 10, not a / 9.80665: with g = 10 the FMU's a_g is
    within 0.425 g of it on rows 1-19 (0.375 g from the printed speeds' 0.015 m/s,
    twice over 8 ms, plus 0.05 g of printing), with standard gravity it is not."""
    worst = {}
    for g in (10.0, G0):
        r = fmpy.simulate_fmu(fmu, start_values={"g": g})
        worst[g] = max(abs(r["a_g"][i] - TABLE1[i][3]) for i in range(19))
    print(f"printed g column, rows 1-19: worst difference {worst[10.0]:.3f} g with g = 10, "
          f"{worst[G0]:.3f} g with g = 9.80665")
    assert worst[10.0] <= 0.425, worst
    assert worst[G0] > 0.425, worst


def j211_coefficients(cfc, dt):
    """SAE J211-1 MAR95 Appendix C, in its own notation: y = a0 x + a1 x1 + a2 x2 + b1 y1 + b2 y2."""
    wd = 2 * math.pi * cfc * 2.0775
    wa = math.sin(wd * dt / 2) / math.cos(wd * dt / 2)
    den = 1 + math.sqrt(2) * wa + wa * wa
    a0 = wa * wa / den
    return a0, 2 * a0, a0, -2 * (wa * wa - 1) / den, (-1 + math.sqrt(2) * wa - wa * wa) / den


def check_scipy_filter(fmu):
    """The J211 route against SciPy: scipy.signal.butter(2, 2.0775 CFC) is J211's 2-pole
    filter (prewarped bilinear Butterworth), and filtfilt with odd padding over 10 ms and
    steady-state starts is the FMU's phaseless pass; then central differences."""
    rate, cfc = 10_000.0, 60
    dt = 1 / rate
    for c in (60, 180, 600, 1000):
        b, a = signal.butter(2, 2.0775 * c, fs=rate)
        a0, a1, a2, b1, b2 = j211_coefficients(c, dt)
        np.testing.assert_allclose(b, [a0, a1, a2], rtol=1e-12, err_msg=f"CFC {c} numerator")
        np.testing.assert_allclose(a, [1, -b1, -b2], rtol=1e-12, atol=1e-15, err_msg=f"CFC {c} denominator")
    # A 30 g, 90 ms half-sine deceleration with 50 um of noise, 10 kHz, from -50 ms.
    rng = np.random.default_rng(2010)
    t = np.arange(-500, 1501) * dt
    w, peak = math.pi / 0.090, 30 * G0
    v0 = 2 * peak / w
    s = np.clip(t, 0, 0.090)
    x = np.where(t < 0, v0 * t, v0 * s - peak / w * (s - np.sin(w * s) / w)) + 50e-6 * rng.standard_normal(t.size)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "noisy.csv")
        # 17 significant digits: the FMU reads exactly the numbers SciPy gets.
        np.savetxt(path, np.column_stack([t, x]), delimiter=",", fmt="%.17g", header="time [s],displacement [m]")
        t_read, x_read = np.loadtxt(path, delimiter=",", unpack=True)
        r = fmpy.simulate_fmu(fmu, start_time=t[0], stop_time=t[-1], step_size=dt, output_interval=dt,
                              start_values={"record_file": path, "cfc_filter": True, "cfc": cfc})
    assert len(r) == t.size, f"{len(r)} output rows for {t.size} samples"
    b, a = signal.butter(2, 2.0775 * cfc, fs=rate)
    xf = signal.filtfilt(b, a, x_read, padtype="odd", padlen=int(math.ceil(0.010 * rate)))
    vf = np.gradient(xf, dt, edge_order=2)
    af = np.empty_like(xf)
    af[1:-1] = (xf[2:] - 2 * xf[1:-1] + xf[:-2]) / dt**2
    af[0], af[-1] = af[1], af[-2]
    # Two implementations of the same recursion (direct form against SciPy's
    # transposed form with lfilter_zi) differ by rounding: 1e-15 of x, which the second
    # difference divides by dt^2 = 1e-8: some 1e-7 m/s2, 1e-9 of the peak. 1e-8 of
    # the peak for a and v, 1e-12 of the largest x for x.
    err_x = np.max(np.abs(r["x"] - xf)) / np.max(np.abs(xf))
    err_v = np.max(np.abs(r["v"] - vf)) / np.max(np.abs(vf))
    err_a = np.max(np.abs(r["a"] - af)) / np.max(np.abs(af))
    print(f"CFC {cfc} route vs scipy.signal.filtfilt: x {err_x:.1e}, v {err_v:.1e}, a {err_a:.1e} "
          f"(relative to the largest); filtered peak {np.max(np.abs(af)) / G0:.2f} g of 30 g")
    assert err_x <= 1e-12 and err_v <= 1e-8 and err_a <= 1e-8, (err_x, err_v, err_a)


def pw_linear_measure(a, t, c):
    """measure{t: |a(t)| >= c} of the piecewise-linear |a| (a of one sign)."""
    lo = np.minimum(np.abs(a[:-1]), np.abs(a[1:]))
    hi = np.maximum(np.abs(a[:-1]), np.abs(a[1:]))
    d = np.diff(t)
    share = np.where(c <= lo, 1.0, np.where(c > hi, 0.0, (hi - c) / np.where(hi > lo, hi - lo, 1.0)))
    return float(np.sum(d * share))


def check_barrier(fmu):
    """Mode 1 with the defaults (1000 kg on the linear k = m (30 g/v0)^2, unloading 100
    times stiffer, 13.42 m/s), sampled on the criteria's 0.1 ms grid: closed forms of the
    linear spring, and the criteria recomputed by brute force from FMPy's output."""
    h = 1e-4
    r = fmpy.simulate_fmu(fmu, stop_time=0.3, step_size=h, output_interval=h, start_values={"mode": 1})
    m, ratio, v0 = 1000.0, 100.0, 13.42
    k = m * (30 * G0 / v0) ** 2
    x_max = v0 * math.sqrt(m / k)
    end = r[-1]
    # Closed forms: the sampled maximum misses the crest, after which x falls along the
    # unloading quarter wave of amplitude x_max/ratio and w_u = sqrt(ratio k/m), by at
    # most (w_u h)^2/2 of that amplitude (2.4e-6 of x_max); the permanent set and the
    # rebound are exact up to RK4 (1e-9).
    w_u = math.sqrt(ratio * k / m)
    close(end["x_max"], x_max, (w_u * h) ** 2 / 2 / ratio * x_max, "x_max")
    close(end["a_peak_g"], 30.0, (w_u * h / 2) ** 2 / 2 * 30.0, "a_peak_g, 30 g")
    close(end["x_perm"], x_max * (1 - 1 / ratio), 1e-9 * x_max, "x_perm")
    close(end["restitution"], math.sqrt(1 / ratio), 1e-9, "restitution")
    close(end["delta_v"], -(1 + math.sqrt(1 / ratio)) * v0, 1e-6 * v0, "delta_v")
    a_g = r["a_g"]
    t = r["time"]
    assert np.all(a_g <= 0), "a barrier only pushes"
    # HIC by brute force over all sample pairs, trapezoid integral of |a| (exact for a
    # piecewise-linear a of one sign), windows up to 15 and 36 ms (+1e-9 for rounding).
    cum = np.concatenate([[0.0], np.cumsum(np.diff(t) * 0.5 * (np.abs(a_g[1:]) + np.abs(a_g[:-1])))])
    best = {0.015: 0.0, 0.036: 0.0}
    for i in range(len(t) - 1):
        dtw = t[i + 1:] - t[i]
        area = cum[i + 1:] - cum[i]
        vals = area**2.5 / dtw**1.5
        for wmax in best:
            ok = dtw <= wmax * (1 + 1e-9)
            if ok.any():
                best[wmax] = max(best[wmax], float(vals[ok].max()))
    close(end["HIC15"], best[0.015], 1e-9 * best[0.015], "HIC15")
    close(end["HIC36"], best[0.036], 1e-9 * best[0.036], "HIC36")
    # GSI: the integral of |a|^2.5 over the piecewise-linear interpolant (a keeps one
    # sign), in closed form per segment, d (q^3.5 - p^3.5) / (3.5 (q - p)), and where
    # q and p agree to 1e-6 the midpoint rule, whose error there, 2.5 * 1.5 / 24 times
    # the squared relative difference, is below 1e-12. The closed form cancels to
    # 1e-16 / 1e-6 = 1e-10 of a segment; 1e-9 of the sum.
    p, q, d = np.abs(a_g[:-1]), np.abs(a_g[1:]), np.diff(t)
    near = np.abs(q - p) <= 1e-6 * np.maximum(p, q)
    exact = np.where(near, d * (0.5 * (p + q))**2.5,
                     d * (q**3.5 - p**3.5) / (3.5 * np.where(near, 1.0, q - p)))
    gsi = float(np.sum(exact))
    close(end["GSI"], gsi, 1e-9 * gsi, "GSI")
    # The 3 ms clip: bisection on the cumulative measure.
    lo, hi = 0.0, float(np.max(np.abs(a_g)))
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if pw_linear_measure(a_g, t, mid) >= 0.003 else (lo, mid)
    close(end["clip3ms_g"], lo, 1e-9 * lo, "clip3ms_g")
    close(end["a_peak_g"], float(np.max(np.abs(a_g))), 1e-12, "a_peak_g")
    print(f"barrier, defaults: peak {end['a_peak_g']:.2f} g at {end['t_peak'] * 1e3:.1f} ms, "
          f"3 ms clip {end['clip3ms_g']:.2f} g, HIC15 {end['HIC15']:.1f}, HIC36 {end['HIC36']:.1f}, "
          f"GSI {end['GSI']:.1f}, x_max {end['x_max']:.4f} m (closed form {x_max:.4f}), "
          f"x_perm {end['x_perm']:.4f} m, restitution {end['restitution']:.4f}")


def check_rejects(fmu):
    """A missing or malformed record_file fails initialisation with the FMU's message."""
    with tempfile.TemporaryDirectory() as d:
        bad = os.path.join(d, "bad.csv")
        with open(bad, "w") as f:
            f.write("time,displacement\n0,0\n0.008,0.0025\n0.016,two\n")
        missing = os.path.join(d, "missing.csv")
        cases = [
            ({"record_file": missing}, f"record_file: {missing}: cannot read"),
            ({"record_file": bad}, f"record_file: {bad}, line 4, column 2: \"two\" is not a finite number"),
            ({"cfc_filter": True}, "CFC 60 needs a sample rate of at least 600 Hz; the record has 125 Hz"),
        ]
        assert_refused(fmu, cases)


def check_terminated_calls(fmu):
    """The calls around the record's end, one by one through FMPy's FMU2Slave, as
    FMI 2.0 sections 4.2.3 and 4.2.4 have them: the step past the end is fmi2Discard;
    fmi2Terminated is then true and fmi2LastSuccessfulTime the end (0.16 s); the
    outputs can still be read (state stepFailed); another step is fmi2Error (allowed
    in stepComplete only); fmi2Terminate and fmi2FreeInstance are fine."""
    import contextlib
    import io

    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave, fmi2Discard, fmi2Error, fmi2LastSuccessfulTime, fmi2Terminated

    md = fmpy.read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(fmu),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ends")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        t = 0.0
        for _ in range(20):
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=0.008)
            t += 0.008
        try:
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=0.008)
            raise AssertionError("the step past the record's end was accepted")
        except FMICallException as e:
            assert e.status == fmi2Discard, f"status {e.status}, not fmi2Discard"
        assert slave.getBooleanStatus(fmi2Terminated), "fmi2Terminated is false"
        close(slave.getRealStatus(fmi2LastSuccessfulTime), 0.16, 1e-15, "fmi2LastSuccessfulTime")
        close(slave.getReal([vr["x_perm"]])[0], 0.0758, 1e-12, "x_perm after the end")
        try:
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=0.008)
            raise AssertionError("a step after the end was accepted")
        except FMICallException as e:
            assert e.status == fmi2Error, f"status {e.status}, not fmi2Error"
        slave.terminate()
        assert slave.getBooleanStatus(fmi2Terminated), "fmi2Terminated is false after fmi2Terminate"
        slave.freeInstance()
    log = out.getvalue()
    assert "table1.csv ends at 0.16 s" in log, log
    assert "illegal call sequence" in log, log
    print("Crash past its record through FMU2Slave: fmi2Discard, fmi2Terminated, last successful time 0.16 s")


if __name__ == "__main__":
    globals()["check_" + sys.argv[1]](sys.argv[2])
