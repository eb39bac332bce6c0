"""Checks of Engine.fmu through FMPy (PyPI), against the closed forms of paper 1.

Run by tests/tests/engine_fmpy.rs as `python engine_fmpy.py <check> <Engine.fmu>`;
each check raises AssertionError with the numbers when it fails. The expected values
are computed here from the paper's formulas (MODELS.md section 1), independently of
the Rust code.
"""
import math
import sys

import numpy as np
import fmpy
from fmpy.validation import validate_fmu

RPM = math.pi / 30.0


def coefficients(p_emax, n_p, e_n):
    """a, b, c of T_full = a w^2 + b w + c (MODELS.md section 1)."""
    w_p = n_p * RPM
    t_p = p_emax / w_p
    a = -t_p / (2 * w_p**2 * (1 - e_n))
    b = -2 * a * e_n * w_p
    c = t_p * (3 - 4 * e_n) / (2 * (1 - e_n))
    return a, b, c, t_p


def steady_speed(k_th, p_emax=60e3, n_p=6000, e_n=0.6, k=2.5e-4):
    """Bench equilibrium K (a w^2 + b w + c) = k w^2, by the quadratic formula."""
    a, b, c, _ = coefficients(p_emax, n_p, e_n)
    A, B, C = k_th * a - k, k_th * b, k_th * c
    return (-B - math.sqrt(B * B - 4 * A * C)) / (2 * A)


def close(actual, expected, rel, what):
    assert abs(actual - expected) <= rel * abs(expected), \
        f"{what}: got {actual!r}, expected {expected!r} (relative tolerance {rel})"


def check_validate(fmu):
    problems = validate_fmu(fmu)
    assert problems == [], f"FMPy validate_fmu found problems: {problems}"
    print("No problems found")


def check_defaults(fmu):
    # The default experiment is the bench run with the 20 -> 60 % throttle step.
    r = fmpy.simulate_fmu(fmu)
    md = fmpy.read_model_description(fmu)
    de = md.defaultExperiment
    # FMPy accumulates the time, so the last point is the stop time up to rounding.
    assert r["time"][0] == float(de.startTime), "default experiment start"
    close(r["time"][-1], float(de.stopTime), 1e-12, "default experiment stop")
    before = r["torque"][r["time"] < 2.0]
    after = r["throttle_position"][-1]
    # Before the step the bench sits in its steady state: the torque does not move
    # (bit-identical steps from an equilibrium up to rounding: 1e-12).
    assert np.ptp(before) <= 1e-12 * before[0], f"torque moved before the step: {np.ptp(before)}"
    close(after, 0.6, 1e-15, "throttle position after the step")
    print(f"default run: n {r['n'][0]:.1f} -> {r['n'][-1]:.1f} rpm")

    # Start values for the paper's three parameters are taken and change the result.
    r2 = fmpy.simulate_fmu(fmu, start_values={"P_emax": 45e3, "n_P": 5500.0, "e_n": 0.5})
    a, b, c, t_p = coefficients(45e3, 5500.0, 0.5)
    close(r2["T_emax"][-1], t_p * (3 - 0.5) / 2, 1e-12, "T_emax with start values")
    close(r2["n_T"][-1], 0.5 * 5500.0, 1e-12, "n_T with start values")
    assert r2["n"][-1] < r["n"][-1], "a weaker engine must settle slower on the same brake"
    print(f"start values: T_emax = {r2['T_emax'][-1]:.3f} N.m")


def check_fig9(fmu):
    """Paper Fig. 9: P_emax = 60 kW, n_P = 6000 rpm, e_n = 0.1 ... 0.75, full throttle.

    The engine is driven by a speed ramp (0 to 680 rad/s over 6.8 s, step 1 ms, i.e.
    0.1 rad/s = 0.95 rpm between samples); n_idle = 0 and the droop above the ramp
    (n_max = 7000 rpm) show the bare polynomial.
    """
    t = np.array([0.0, 6.8])
    ramp = np.array(list(zip(t, [0.0, 680.0], [1.0, 1.0])),
                    dtype=[("time", np.float64), ("speed", np.float64), ("throttle", np.float64)])
    for e_n in [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75]:
        r = fmpy.simulate_fmu(
            fmu, stop_time=6.8, step_size=1e-3, output_interval=1e-3, input=ramp,
            start_values={"bench": False, "n_idle": 0.0, "e_n": e_n, "n_max": 7000.0},
            output=["crank_speed", "torque", "power", "T_emax", "e_T", "n_T"])
        a, b, c, t_p = coefficients(60e3, 6000.0, e_n)
        w = r["crank_speed"]
        # Torque curve = closed form at the reported speed; rounding only (1e-12).
        expected = a * w**2 + b * w + c
        err = np.max(np.abs(r["torque"] - expected)) / t_p
        assert err <= 1e-12, f"e_n={e_n}: torque differs from the closed form by {err} T_P"
        # Maximum torque on the curve: at n_T = e_n n_P (within the 0.95 rpm sampling)
        # and equal to T_emax = T_P (3 - e_n)/2; the curve is flat at its top, so the
        # sampled maximum is within a |w - w_T|^2 term, < 1e-7 relative here.
        i = int(np.argmax(r["torque"]))
        n_peak = w[i] / RPM
        assert abs(n_peak - e_n * 6000.0) <= 1.0, f"e_n={e_n}: torque peak at {n_peak} rpm"
        close(r["torque"][i], t_p * (3 - e_n) / 2, 1e-7, f"e_n={e_n}: sampled torque maximum")
        close(r["T_emax"][-1], t_p * (3 - e_n) / 2, 1e-12, f"e_n={e_n}: T_emax output")
        # Maximum power on the curve: P_emax at n_P.
        j = int(np.argmax(r["power"]))
        assert abs(w[j] / RPM - 6000.0) <= 1.0, f"e_n={e_n}: power peak at {w[j] / RPM} rpm"
        close(r["power"][j], 60e3, 1e-7, f"e_n={e_n}: sampled power maximum")
        # e_T from the curve itself, and the output, against 1.5 - 0.5 e_n (eq. 8).
        t_at_np = a * (6000 * RPM) ** 2 + b * 6000 * RPM + c
        close(r["torque"][i] / t_at_np, 1.5 - 0.5 * e_n, 1e-7, f"e_n={e_n}: e_T from the curve")
        close(r["e_T"][-1], 1.5 - 0.5 * e_n, 1e-15, f"e_n={e_n}: e_T output")
        print(f"e_n={e_n:4}: T_emax={r['torque'][i]:7.3f} N.m at {n_peak:6.1f} rpm, "
              f"P_max={r['power'][j] / 1e3:6.3f} kW at {w[j] / RPM:6.1f} rpm, e_T={r['e_T'][-1]:.3f}")


def check_bench(fmu):
    """Paper Figs. 10-11: throttle step 20 % -> 60 % against the brake T = k w^2.

    30 s: the speed error decays like exp(-t / tau) with tau about 1 s here, so at 30 s
    it is far below the 1e-10 relative tolerance, which then measures the RK4
    integration (h_max = 1 ms) and rounding, not the transient.
    """
    r = fmpy.simulate_fmu(fmu, stop_time=30.0, output=["crank_speed", "torque", "load_torque"])
    w0, w1 = steady_speed(0.2), steady_speed(0.6)
    close(r["crank_speed"][0], w0, 1e-12, "bench speed before the step (20 %)")
    close(r["crank_speed"][-1], w1, 1e-10, "bench speed after the step (60 %)")
    close(r["torque"][-1], r["load_torque"][-1], 1e-9, "engine torque = brake torque at the end")
    print(f"bench: {w0 / RPM:.2f} rpm at 20 % -> {r['crank_speed'][-1] / RPM:.2f} rpm at 60 % "
          f"(closed form {w1 / RPM:.2f} rpm)")


def check_steady_curves(fmu):
    """Paper Fig. 11's steady characteristics at 20, 40, 60, 80 and 100 % throttle:
    the bench starts in its steady state, which must be the closed-form balance."""
    for k_th in [0.2, 0.4, 0.6, 0.8, 1.0]:
        r = fmpy.simulate_fmu(fmu, stop_time=0.1, start_values={"throttle": k_th, "bench_step_height": 0.0},
                              output=["crank_speed", "torque"])
        w = steady_speed(k_th)
        close(r["crank_speed"][0], w, 1e-12, f"steady speed at {k_th:.0%}")
        close(r["crank_speed"][-1], w, 1e-12, f"speed stays steady at {k_th:.0%}")
        print(f"{k_th:4.0%}: {w / RPM:7.2f} rpm, {r['torque'][0]:6.2f} N.m")


def check_rejects(fmu):
    """Out-of-range parameters fail at the call that sets them, with the FMU's message."""
    import io
    import contextlib
    cases = [({"e_n": 0.8}, "e_n = 0.8 is out of range: allowed (0, 0.75]"),
             ({"e_n": 0.0}, "e_n = 0 is out of range: allowed (0, 0.75]"),
             ({"P_emax": 0.0}, "P_emax = 0 is out of range"),
             ({"n_P": -100.0}, "n_P = -100 is out of range"),
             ({"n_idle": 2000.0, "n_max": 1500.0}, "n_idle = 2000 rpm must be below n_max - n_droop = 1500 - 100 rpm"),
             ({"J_e": 1e-3, "h_max": 0.05}, "h_max = 0.05 s is too large for J_e = 0.001 kg.m2")]
    for start, message in cases:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            try:
                fmpy.simulate_fmu(fmu, stop_time=0.1, start_values=start)
                raised = None
            except Exception as e:  # FMPy raises FMICallException
                raised = e
        assert raised is not None, f"{start} was accepted"
        assert message in out.getvalue(), f"{start}: FMU log lacks {message!r}:\n{out.getvalue()}"
        print(f"{start}: rejected ({message})")


if __name__ == "__main__":
    globals()["check_" + sys.argv[1]](sys.argv[2])
