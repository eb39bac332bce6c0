"""Checks of LateralDynamics.fmu through FMPy, against closed forms built here.

Run by tests/tests/lateral_fmpy.rs as `python lateral_fmpy.py <check> <LateralDynamics.fmu>`.
The reference model is written here from Rajamani's error-dynamics equations (eq. 2.45)
with numpy, its LQR gain comes from SciPy's solve_continuous_are, and trajectories
from scipy.linalg.expm of augmented matrices: nothing is taken from the Rust code.
Each check raises AssertionError with the numbers when it fails and prints the
figures that the closing note of issue 8 quotes.
"""
import math
import sys

import numpy as np
import fmpy
from fmu_checks import assert_refused
import scipy.linalg as sl
from scipy.integrate import solve_ivp
from fmpy.validation import validate_fmu

# The FMU's defaults (Rajamani's sedan, Bryson weights, the driver's typical values),
# read from its model description: one parameter set, kept in the Rust crate.
_START = {v.name: float(v.start) for v in fmpy.read_model_description(sys.argv[2]).modelVariables
          if v.start is not None and v.type == "Real"}
CAR = {k: _START[k] for k in ("m", "I_z", "l_f", "l_r", "C_f", "C_r")}
I_S = _START["i_s"]
Q = np.diag([_START[f"Q_{i}"] for i in range(1, 5)])
R = _START["R"]
DRIVER = {k: _START[k] for k in ("tau", "T_N", "T_L", "T_I", "K_D")}
# The lateral acceleration to which a linear tyre model holds (the Bryson weights'
# delta_max is the wheel angle of a steady turn at this acceleration, 20 m/s).
LINEAR_LIMIT = 4.0


def model(v, m=CAR["m"], I_z=CAR["I_z"], l_f=CAR["l_f"], l_r=CAR["l_r"], C_f=CAR["C_f"], C_r=CAR["C_r"]):
    """A, B of Rajamani eq. 2.45 (C per tyre), input the front-wheel angle."""
    cf, cr = 2 * C_f, 2 * C_r
    A = np.array([
        [0, 1, 0, 0],
        [0, -(cf + cr) / (m * v), (cf + cr) / m, (-cf * l_f + cr * l_r) / (m * v)],
        [0, 0, 0, 1],
        [0, -(cf * l_f - cr * l_r) / (I_z * v), (cf * l_f - cr * l_r) / I_z, -(cf * l_f**2 + cr * l_r**2) / (I_z * v)],
    ])
    B = np.array([[0.0], [cf / m], [0.0], [cf * l_f / I_z]])
    return A, B


def lqr(v, q=Q, r=R):
    A, B = model(v)
    P = sl.solve_continuous_are(A, B, q, np.array([[r]]))
    return (B.T @ P / r)[0]


def simulate(fmu, **kw):
    kw.setdefault("output", ["latdev", "latvel", "latac", "yawan", "yawvel", "yawac", "delta", "beta",
                             "beta_driver", "path_error", "K_1", "K_2", "K_3", "K_4", "P_converged"])
    return fmpy.simulate_fmu(fmu, **kw)


def states(r):
    return np.column_stack([r["latdev"], r["latvel"], r["yawan"], r["yawvel"]])


def propagate(M, z0, t):
    """z(t) = expm(M t) z0 at the times t (an autonomous augmented system)."""
    return np.array([sl.expm(M * ti) @ z0 for ti in t])


def worst(a, b):
    return float(np.max(np.abs(a - b)))


def settling(t, y, band):
    """Last time |y| is outside the band (0 if never)."""
    out = np.nonzero(np.abs(y) > band)[0]
    return float(t[out[-1] + 1]) if len(out) and out[-1] + 1 < len(t) else (0.0 if not len(out) else math.inf)


def check_validate(fmu):
    problems = validate_fmu(fmu)
    assert problems == [], f"FMPy validate_fmu found problems: {problems}"
    print("No problems found")


def check_gains(fmu):
    """K_1..K_4 against SciPy at several speeds, 1e-9 relative (the Rust solver's
    residual is at rounding level, SciPy's QZ method too; 1e-9 leaves room for the
    conditioning of the slowest speed)."""
    for v, q, rr in [(5.0, Q, R), (10.0, Q, R), (20.0, Q, R), (30.0, Q, R), (40.0, Q, R),
                     (1.0, Q, R), (100.0, Q, R),
                     # The corners of the weight ranges: Q_i/R at its bound 1e6, and small.
                     (20.0, np.diag([1e6, 1e6, 1e6, 1e6]), 1.0), (1.0, np.diag([1e6, 0, 0, 0]), 1.0),
                     (100.0, np.diag([1e-6, 0, 0, 0]), 1.0)]:
        sv = {"V_x": v, "R": rr, **{f"Q_{i + 1}": q[i, i] for i in range(4)}}
        r = simulate(fmu, stop_time=0.01, start_values=sv)
        got = np.array([r[f"K_{i}"][0] for i in range(1, 5)])
        want = lqr(v, q, rr)
        err = np.linalg.norm(got - want) / np.linalg.norm(want)
        assert err <= 1e-9, f"V_x = {v}: K = {got}, SciPy {want}, relative error {err:.2e}"
        assert r["P_converged"][0] == 1
        print(f"V_x = {v:4.0f} m/s, Q = diag({', '.join(f'{x:g}' for x in np.diag(q))}), R = {rr:g}: K = [{got[0]:.6g} rad/m, {got[1]:.6g} rad.s/m, "
              f"{got[2]:.6g}, {got[3]:.6g} s], SciPy relative difference {err:.1e}")


def check_defaults(fmu):
    """The default experiment (paper Figs. 14-19): LQR, 1 m initial displacement at
    20 m/s, against expm((A - B K) t) x0 with SciPy's K. FMPy runs it with no options."""
    r = fmpy.simulate_fmu(fmu)
    md = fmpy.read_model_description(fmu)
    assert abs(r["time"][-1] - float(md.defaultExperiment.stopTime)) < 1e-9
    A, B = model(20.0)
    K = lqr(20.0)
    x = propagate(A - B @ K[None, :], np.array([1.0, 0, 0, 0]), r["time"])
    err = worst(states(r), x)
    # Exact stepping on both sides; what differs is rounding and the two Riccati
    # solvers (1e-9 relative in K): 1e-8 m.
    assert err <= 1e-8, f"default run differs from the closed form by {err:.2e}"
    assert abs(r["latdev"][-1]) < 1e-3, "back on the path after 10 s"
    print(f"default experiment: y(0) = {r['latdev'][0]} m -> y(10 s) = {r['latdev'][-1]:.2e} m, "
          f"closed form within {err:.1e}")


def check_fixed_wheel(fmu):
    """Paper Figs. 4-7: wheel fixed, 5 m/s initial lateral velocity at 20 m/s: y grows
    without bound (linearly: the heading error settles, the path-error model's double
    zero eigenvalue). Against expm(A t) x0."""
    A, _ = model(20.0)
    zeros = np.sum(np.abs(np.linalg.eigvals(A)) < 1e-6)
    assert zeros == 2, f"the open-loop A must have two zero eigenvalues: {np.linalg.eigvals(A)}"
    r = simulate(fmu, stop_time=30.0, start_values={"controller": 0, "y_0": 0.0, "vy_0": 5.0})
    x = propagate(A, np.array([0.0, 5.0, 0, 0]), r["time"])
    err = worst(states(r), x) / np.max(np.abs(x))
    assert err <= 1e-12, f"fixed wheel differs from expm(A t) x0 by {err:.2e} relative"
    y = r["latdev"]
    t = r["time"]
    slope = np.polyfit(t[t > 10], y[t > 10], 1)[0]
    # The drift rate, in closed form: the body-fixed (v_y, r) system settles at
    # w_inf = 0 and the heading at eps_inf = [-A2^-1 w0]_r, so y runs off at V eps_inf.
    # 1e-9: the handling modes (Re about -10 1/s) are gone after 10 s.
    A2 = np.array([[A[1, 1], A[1, 3] - 20.0], [A[3, 1], A[3, 3]]])
    eps_inf = (-np.linalg.solve(A2, [5.0, 0.0]))[1]
    assert abs(slope - 20.0 * eps_inf) <= 1e-9 * abs(20.0 * eps_inf), f"drift {slope} vs {20.0 * eps_inf}"
    assert abs(y[-1]) > 10, "must run off"
    print(f"fixed wheel, vy_0 = 5 m/s at 20 m/s: y(10 s) = {y[t == 10][0]:.2f} m, y(30 s) = {y[-1]:.2f} m, "
          f"drifting at {slope:.3f} m/s, heading error {r['yawan'][-1]:.4f} rad; closed form within {err:.0e}")
    # Fig. 8: 3 m/s at 5 m/s forward speed (the caption's speed).
    A5, _ = model(5.0)
    r = simulate(fmu, stop_time=30.0, start_values={"controller": 0, "y_0": 0.0, "vy_0": 3.0, "V_x": 5.0})
    x = propagate(A5, np.array([0.0, 3.0, 0, 0]), r["time"])
    err = worst(states(r), x) / np.max(np.abs(x))
    assert err <= 1e-12, f"Fig. 8 case differs by {err:.2e}"
    print(f"fixed wheel, vy_0 = 3 m/s at 5 m/s (Fig. 8): y(30 s) = {r['latdev'][-1]:.2f} m")


def augmented(A, B, columns):
    """[[A, B c_1, B c_2, ...], [0, D]]: the vehicle driven by extra autonomous states."""
    n, k = A.shape[0], len(columns)
    M = np.zeros((n + k, n + k))
    M[:n, :n] = A
    for j, c in enumerate(columns):
        M[:n, n + j] = B[:, 0] * c
    return M


def check_sine(fmu):
    """Paper Fig. 9: the wheel turned as 0.1 rad sin(2 pi 0.1 t) on top of the Fig. 8
    disturbance (3 m/s at 5 m/s): against the vehicle driven by an exact oscillator."""
    v, amp, f = 5.0, 0.1, 0.1
    A, B = model(v)
    w = 2 * math.pi * f
    M = augmented(A, B, [1.0 / I_S, 0.0])
    M[4, 5], M[5, 4] = w, -w  # s' = w c, c' = -w s, s(0) = 0, c(0) = amp
    r = simulate(fmu, stop_time=30.0, start_values={"controller": 0, "y_0": 0.0, "vy_0": 3.0, "V_x": v,
                                                    "sine_amplitude": amp, "sine_frequency": f})
    z = propagate(M, np.array([0.0, 3.0, 0, 0, 0.0, amp]), r["time"])
    err = worst(states(r), z[:, :4]) / np.max(np.abs(z[:, :4]))
    assert err <= 1e-11, f"sine case differs by {err:.2e} relative"
    print(f"sine steering 0.1 rad, 0.1 Hz, vy_0 = 3 m/s at 5 m/s (Fig. 9): y(30 s) = {r['latdev'][-1]:.2f} m, "
          f"closed form within {err:.0e}")


def check_impulse(fmu):
    """Paper Figs. 10-13: a steering impulse at 20 m/s, wheel otherwise fixed: 0.5 rad
    at the steering wheel for 0.1 s from t = 0.5 s. Against the exact solution of a
    pulse (constant input state switched on and off)."""
    A, B = model(20.0)
    amp, t0, d = 0.5, 0.5, 0.1
    r = simulate(fmu, stop_time=10.0, start_values={"controller": 0, "y_0": 0.0, "impulse_angle": amp,
                                                    "impulse_time": t0, "impulse_duration": d})
    M = augmented(A, B, [1.0 / I_S])
    on = sl.expm(M * d) @ np.array([0, 0, 0, 0, amp])
    ref = []
    for t in r["time"]:
        if t <= t0:
            ref.append(np.zeros(4))
        elif t <= t0 + d:
            ref.append((sl.expm(M * (t - t0)) @ np.array([0, 0, 0, 0, amp]))[:4])
        else:
            ref.append(sl.expm(A * (t - t0 - d)) @ on[:4])
    ref = np.array(ref)
    err = worst(states(r), ref) / np.max(np.abs(ref))
    assert err <= 1e-11, f"impulse case differs by {err:.2e} relative"
    after = r["time"] > t0 + d
    assert np.all(r["beta"][after] == 0.0) and np.max(r["beta"]) == amp
    print(f"steering impulse 0.5 rad x 0.1 s at 20 m/s: heading error settles at {r['yawan'][-1]:.4f} rad, "
          f"y(10 s) = {r['latdev'][-1]:.3f} m and growing; closed form within {err:.0e}")


def damping(Acl):
    """Damping ratio of the least damped closed-loop oscillatory pair (1 if none)."""
    eig = np.linalg.eigvals(Acl)
    osc = eig[np.abs(eig.imag) > 1e-9]
    return float(np.min(-osc.real / np.abs(osc))) if len(osc) else 1.0


def check_lqr_cases(fmu):
    """Paper Figs. 14-25: with the LQR, 1 m initial displacement and 5 m/s initial
    lateral velocity both return to the path. Closed loop against expm with SciPy's
    gain; settling time (2 % band), overshoot and peak lateral acceleration reported.
    'Well damped' (the paper's words) is checked as: every closed-loop pair has a
    damping ratio of at least 1/sqrt(2) (the usual meaning: a second-order step response
    overshoots by 4.3 % at most), the overshoot below 5 % (that bound with the other
    modes' share), and settled no later than the typical driver settles the same
    disturbance (an assisting controller must not be slower than the driver it helps).
    Peak |latac| against the linear tyre limit: the 1 m case must stay inside it; the
    5 m/s case is reported only: it starts far outside (a 14 deg sideslip at 20 m/s:
    the disturbance alone asks |latac(0)| = 51 m/s2 of the tyres with the wheel
    straight), where no controller can keep a linear model valid."""
    A, B = model(20.0)
    K = lqr(20.0)
    Acl = A - B @ K[None, :]
    zeta = damping(Acl)
    assert zeta >= 1 / math.sqrt(2), f"least damped closed-loop pair zeta = {zeta:.3f}"
    for name, y0, vy0 in [("y_0 = 1 m", 1.0, 0.0), ("vy_0 = 5 m/s", 0.0, 5.0)]:
        r = simulate(fmu, stop_time=10.0, step_size=1e-3, output_interval=1e-3,
                     start_values={"controller": 2, "y_0": y0, "vy_0": vy0})
        x = propagate(Acl, np.array([y0, vy0, 0, 0]), r["time"])
        err = worst(states(r), x)
        assert err <= 1e-8, f"{name}: differs from the closed form by {err:.2e}"
        t, y = r["time"], r["latdev"]
        peak = float(np.max(np.abs(y)))
        ts = settling(t, y, 0.02 * peak)
        # Overshoot: the excursion to the other side of the path, relative to the peak.
        sign = np.sign(y[np.argmax(np.abs(y))])
        over = max(0.0, float(np.max(-sign * y))) / peak
        d = simulate(fmu, stop_time=30.0, step_size=1e-3, output_interval=1e-3,
                     start_values={"controller": 1, "y_0": y0, "vy_0": vy0})
        ts_driver = settling(d["time"], d["latdev"], 0.02 * float(np.max(np.abs(d["latdev"]))))
        latac = float(np.max(np.abs(r["latac"])))
        own = abs(A[1, 1] * vy0)
        print(f"LQR, {name} at 20 m/s: peak |y| {peak:.3f} m, settling (2 %) {ts:.2f} s (typical driver {ts_driver:.2f} s), "
              f"overshoot {over:.2%}, least closed-loop damping {zeta:.3f}, largest |delta| {np.max(np.abs(r['delta'])):.4f} rad, "
              f"largest |latac| {latac:.2f} m/s2 (linear limit {LINEAR_LIMIT} m/s2; the disturbance alone {own:.1f} m/s2)")
        assert abs(y[-1]) < 1e-3 * peak and abs(r["latvel"][-1]) < 1e-3, f"{name}: not back on the path"
        assert over < 0.05 and ts <= ts_driver, f"{name}: overshoot {over:.1%}, settling {ts} s vs driver {ts_driver} s"
        if vy0 == 0.0:
            assert latac <= LINEAR_LIMIT, f"{name}: |latac| {latac} beyond the linear limit"


def check_lane_change(fmu):
    """A 3.5 m lane change by y_ref with the LQR at 20 m/s: a step at 1 s, and a 3 s
    ramp (y_ref and its rate y_ref_rate set at each communication point; the FMU holds
    the ramp over each step). Against the closed loop
    x' = (A - B K) x + B K x_ref, x_ref = [y_ref, rate, rate/V, 0], with the ramp as an
    exact autonomous state. Peak |latac| against the linear limit: the ramp (the
    physical lane change, 1.17 m/s sideways) must stay inside it; the step (a 3.5 m jump
    of the path, 3.5 times the Bryson y_max) is reported, not held to it."""
    A, B = model(20.0)
    K = lqr(20.0)
    Acl = A - B @ K[None, :]
    h = 0.01
    rate = 3.5 / 3.0
    for name, ref, dref in [("step at 1 s", lambda t: 3.5 if t >= 1.0 else 0.0, lambda t: 0.0),
                            ("ramp 1-4 s", lambda t: 3.5 * min(max((t - 1.0) / 3.0, 0.0), 1.0),
                             lambda t: rate if 1.0 <= t < 4.0 - 1e-9 else 0.0)]:
        t = np.arange(0, 10.0 + h / 2, h)
        inp = np.array([(ti, 0.0, ref(ti), dref(ti)) for ti in t],
                       dtype=[("time", np.float64), ("steer", np.float64), ("y_ref", np.float64),
                              ("y_ref_rate", np.float64)])
        r = simulate(fmu, stop_time=10.0, step_size=h, input=inp, start_values={"controller": 2, "y_0": 0.0},
                     output=["latdev", "latvel", "yawan", "yawvel", "latac", "beta", "path_error", "y_ref",
                             "y_ref_rate"])
        # The reference holds the inputs FMPy applied over each step: it sets them at
        # the step's start and records them with the outputs at the step's end.
        # State [x, y_ref, rate]: y_ref' = rate, rate' = 0.
        M = np.zeros((6, 6))
        M[:4, :4] = Acl
        M[:4, 4] = B[:, 0] * K[0]
        M[:4, 5] = B[:, 0] * (K[1] + K[2] / 20.0)
        M[4, 5] = 1.0
        Phi = sl.expm(M * h)
        x = np.zeros(4)
        ref_x = [x]
        for held, held_rate in zip(r["y_ref"][1:], r["y_ref_rate"][1:]):
            x = (Phi @ np.concatenate([x, [held, held_rate]]))[:4]
            ref_x.append(x)
        err = worst(states(r), np.array(ref_x))
        y = r["latdev"]
        over = max(0.0, float(np.max(y)) - 3.5)
        ts = settling(r["time"], y - 3.5, 0.02 * 3.5)
        path = float(np.max(np.abs(y - np.array([ref(ti) for ti in r["time"]]))))
        latac = float(np.max(np.abs(r["latac"])))
        print(f"lane change 3.5 m ({name}): y(10 s) = {y[-1]:.5f} m, overshoot {over * 1000:.1f} mm, "
              f"settled (2 %) {ts - 1.0:.2f} s after it began, largest path error {path:.3f} m, "
              f"largest |latac| {latac:.2f} m/s2 (linear limit {LINEAR_LIMIT}), "
              f"largest |beta| {np.max(np.abs(r['beta'])):.3f} rad; closed form within {err:.1e}")
        assert err <= 1e-8, f"{name}: differs from the closed form by {err:.2e}"
        assert abs(y[-1] - 3.5) < 1e-3 and abs(r["path_error"][-1]) < 1e-3
        if name.startswith("ramp"):
            assert latac <= LINEAR_LIMIT, f"{name}: |latac| {latac} beyond the linear limit"


def check_yaw_response(fmu):
    """An independent textbook check of the dynamics (not the transcription of
    eq. 2.45 above): the yaw-rate response to a step of the steering wheel, wheel
    otherwise fixed, against the classical bicycle-model transfer function
    r/delta = (b1 s + b0) / (s^2 + 2 zeta w_n s + w_n^2) with (Cf = 2 C_f, Cr = 2 C_r)
    2 zeta w_n = (Cf + Cr)/(m V) + (Cf l_f^2 + Cr l_r^2)/(I_z V),
    w_n^2 = Cf Cr L^2/(m I_z V^2) + (Cr l_r - Cf l_f)/I_z, b1 = Cf l_f/I_z,
    b0 = Cf Cr L/(m I_z V), whose steady state is the understeer formula
    r/delta = V/(L + K_us V^2), K_us = m/L (l_r/Cf - l_f/Cr). Step response by
    scipy.signal from these coefficients alone."""
    from scipy import signal
    v, step = 20.0, 0.1
    m, Iz, lf, lr = CAR["m"], CAR["I_z"], CAR["l_f"], CAR["l_r"]
    cf, cr, L = 2 * CAR["C_f"], 2 * CAR["C_r"], CAR["l_f"] + CAR["l_r"]
    two_zw = (cf + cr) / (m * v) + (cf * lf**2 + cr * lr**2) / (Iz * v)
    wn2 = cf * cr * L**2 / (m * Iz * v**2) + (cr * lr - cf * lf) / Iz
    num = [cf * lf / Iz, cf * cr * L / (m * Iz * v)]
    kus = m / L * (lr / cf - lf / cr)
    assert abs(num[1] / wn2 - v / (L + kus * v**2)) <= 1e-12 * num[1] / wn2, "steady state vs understeer formula"
    r = simulate(fmu, stop_time=3.0, step_size=1e-3, output_interval=1e-3,
                 start_values={"controller": 0, "y_0": 0.0, "V_x": v, "impulse_angle": step * I_S,
                               "impulse_time": 0.0, "impulse_duration": 100.0})
    _, want = signal.step(signal.lti(num, [1.0, two_zw, wn2]), T=r["time"])
    got = r["yawvel"]
    err = worst(got, want * step) / np.max(np.abs(want * step))
    # scipy.signal.step integrates the transfer function by its own state-space
    # realisation and expm; 1e-9 relative covers both sides' rounding.
    assert err <= 1e-9, f"yaw rate differs from the textbook response by {err:.2e}"
    wn, zeta = math.sqrt(wn2), two_zw / (2 * math.sqrt(wn2))
    print(f"yaw response at 20 m/s: w_n = {wn:.3f} rad/s, zeta = {zeta:.3f}, steady yaw rate "
          f"{num[1] / wn2 * step:.4f} rad/s for delta = {step} rad; FMU within {err:.1e}")


def check_speed(fmu):
    """A speed that varies (issue 14; review A8): the LQR (use_V_x_in) holding a 1 m
    initial offset while V_x_in rises from 10 to 30 m/s and falls back (a cosine, 10 s),
    against SciPy's solve_ivp of the body-fixed model, state [y, v_y, eps, r]
    (m (v_y' + V r) = F_f + F_r, I_z r' = l_f F_f - l_r F_r, y' = v_y + V eps,
    eps' = r; F = 2 C alpha), with the exact CARE gain at each instant's speed:
    - V held over each 10 ms communication step as the FMU sees it: the FMU must agree
      to 1e-9 m (solve_ivp at rtol 1e-11, atol 1e-13; the scheduled gain's 1e-10
      relative on a 1 m response);
    - V smooth: the staircase's error is first order in the step, so 10 ms steps must
      be 10 +- 2 times further off than 1 ms steps;
    - the wrong model, eq. 2.45 with V(t) substituted (no V' eps term in y''), is
      reported against the smooth solution, to show what the body-fixed state buys."""
    m, Iz, lf, lr = CAR["m"], CAR["I_z"], CAR["l_f"], CAR["l_r"]
    cf, cr = 2 * CAR["C_f"], 2 * CAR["C_r"]
    T = 10.0
    speed = lambda t: 20.0 - 10.0 * math.cos(2 * math.pi * t / T)
    cache = {}

    def gain(v):
        if v not in cache:
            cache[v] = lqr(v)
        return cache[v]

    def body(t, z, vfun):
        y, vy, eps, r = z
        v = vfun(t)
        K = gain(v)
        x = np.array([y, vy + v * eps, eps, r])
        delta = -K @ x
        ff = cf * (delta - (vy + lf * r) / v)
        fr = cr * (-(vy - lr * r) / v)
        return [vy + v * eps, (ff + fr) / m - v * r, r, (lf * ff - lr * fr) / Iz]

    def fmu_run(h):
        t = np.arange(0, T + h / 2, h)
        inp = np.array([(ti, speed(ti)) for ti in t], dtype=[("time", np.float64), ("V_x_in", np.float64)])
        return simulate(fmu, stop_time=T, step_size=h, output_interval=h, input=inp,
                        start_values={"controller": 2, "use_V_x_in": True, "y_0": 1.0},
                        output=["latdev", "latvel", "yawan", "yawvel", "K_1"])

    def ivp(vfun, rhs=body):
        return solve_ivp(rhs, (0, T), [1.0, 0, 0, 0], args=(vfun,), rtol=1e-11, atol=1e-13,
                         method="DOP853", dense_output=True).sol

    smooth = ivp(speed)
    errors = {}
    for h in [1e-3, 1e-2]:
        r = fmu_run(h)
        errors[h] = worst(r["latdev"], smooth(r["time"])[0])
        if h == 1e-2:
            # The staircase the FMU sees, integrated step by step so that the jumps
            # fall on the steps.
            z = np.array([1.0, 0, 0, 0])
            ys = [z[0]]
            for k in range(len(r["time"]) - 1):
                v_k = speed(r["time"][k])
                sol = solve_ivp(body, (r["time"][k], r["time"][k + 1]), z, args=(lambda t, v=v_k: v,),
                                rtol=1e-11, atol=1e-13, method="DOP853")
                z = sol.y[:, -1]
                ys.append(z[0])
            staircase = worst(r["latdev"], np.array(ys))
            assert staircase <= 1e-9, f"held speed: FMU differs from solve_ivp by {staircase:.2e} m"

    def lpv(t, x, vfun):
        v = vfun(t)
        A, B = model(v)
        return A @ x - B[:, 0] * (gain(v) @ x)

    wrong = worst(ivp(speed, rhs=lpv)(r["time"])[0], smooth(r["time"])[0])
    ratio = errors[1e-2] / errors[1e-3]
    print(f"speed 10 -> 30 -> 10 m/s with the LQR, 1 m offset: FMU with the speed held over 10 ms steps within "
          f"{staircase:.1e} m of solve_ivp; against the smooth speed {errors[1e-3]:.2e} m (1 ms steps), "
          f"{errors[1e-2]:.2e} m (10 ms), ratio {ratio:.1f}; eq. 2.45 with V(t) substituted (no V' eps) is "
          f"{wrong:.2e} m off")
    assert 8.0 <= ratio <= 12.0, f"first order in the step: ratio {ratio}"
    assert wrong > 10 * errors[1e-3], "the V' eps term must matter more than the 1 ms staircase"


def open_loop(v, w, k_d=DRIVER["K_D"], t_l=DRIVER["T_L"], t_i=DRIVER["T_I"], t_n=DRIVER["T_N"]):
    """The driver loop L(jw) = K_D (1 + T_L s) / ((1 + T_I s)(1 + T_N s)) G_y(s) / i_s,
    G_y = [1 0 0 0] (sI - A)^-1 B, without the delay."""
    A, B = model(v)
    s = 1j * w
    g = np.array([(np.linalg.solve(si * np.eye(4) - A, B[:, 0]))[0] for si in np.atleast_1d(s)])
    return k_d * (1 + t_l * s) / ((1 + t_i * s) * (1 + t_n * s)) * g / I_S


def critical_delay(v):
    """Phase-margin closed form: the loop 1 + L(s) e^{-tau s} = 0 first reaches the
    imaginary axis at a gain crossover w_c when tau = phase margin / w_c."""
    w = np.logspace(-3, 3, 200001)
    L = open_loop(v, w)
    mag = np.abs(L)
    taus = []
    for i in np.nonzero(np.diff(np.sign(mag - 1)))[0]:
        lo, hi = w[i], w[i + 1]
        for _ in range(100):
            mid = math.sqrt(lo * hi)
            if (abs(open_loop(v, mid)[0]) - 1) * (mag[i] - 1) > 0:
                lo = mid
            else:
                hi = mid
        wc = math.sqrt(lo * hi)
        pm = (np.angle(open_loop(v, wc)[0]) + math.pi) % (2 * math.pi)
        taus.append((pm / wc, wc, pm))
    return min(taus)


def growth(t, y, t_from):
    """Growth rate of the oscillation from its extrema after t_from (log-linear fit)."""
    i = np.nonzero((np.diff(np.sign(np.diff(y))) != 0) & (t[1:-1] >= t_from))[0] + 1
    return np.polyfit(t[i], np.log(np.abs(y[i])), 1)[0]


def root_near(v, tau, s0):
    """The root of 1 + L(s) e^{-tau s} = 0 near s0, by Newton's method with a
    central-difference derivative (the closed loop of the true delay, in numpy)."""
    f = lambda s: 1 + open_loop(v, s / 1j)[0] * np.exp(-tau * s)
    s = s0
    for _ in range(50):
        d = 1e-6 * max(1.0, abs(s))
        step = f(s) / ((f(s + d) - f(s - d)) / (2 * d))
        s -= step
        if abs(step) < 1e-13 * abs(s):
            break
    return s


def check_driver(fmu):
    """The driver (paper eq. 8 with a true delay) at 20 m/s closes the loop stably
    with its typical 0.2 s delay and goes unstable beyond the critical delay, which is
    found here by the phase-margin closed form (numpy, independent of the Rust
    bisection) and shown by FMPy runs of the true delay at 0.99 and 1.01 of it, 300 s
    long: there the rightmost root of the delay equation (numpy, by Newton from
    j w_c) moves only +-1.3e-3 1/s off the axis, and the simulated growth rate (from
    the extrema after 60 s, when the other modes are down by e^-60) must have its sign
    and match it to 1e-4 1/s (the fit's resolution over 240 s of a 1 ms delay line's
    hold error near 1e-7)."""
    tau_c, wc, pm = critical_delay(20.0)
    print(f"driver at 20 m/s: crossover {wc:.4f} rad/s, phase margin {math.degrees(pm):.2f} deg without delay, "
          f"critical delay {tau_c:.10f} s")
    r = simulate(fmu, stop_time=60.0, start_values={"controller": 1, "y_0": 1.0})
    typical = growth(r["time"], r["latdev"], 20.0)
    print(f"  tau = {DRIVER['tau']} s (typical): oscillation decays at {typical:+.4f} 1/s")
    assert typical < -0.1, "the typical driver must close the loop stably"
    for f in [0.99, 1.01]:
        tau = f * tau_c
        root = root_near(20.0, tau, 1j * wc)
        r = simulate(fmu, stop_time=300.0, start_values={"controller": 1, "y_0": 1.0, "tau": tau})
        rate = growth(r["time"], r["latdev"], 60.0)
        print(f"  tau = {tau:.6f} s ({f} tau_c): oscillation grows at {rate:+.6f} 1/s, the delay equation's root "
              f"{root.real:+.6f}{root.imag:+.4f}i, |y(300 s)| = {abs(r['latdev'][-1]):.3e} m")
        assert (rate > 0) == (f > 1) and (root.real > 0) == (f > 1), f"stability must change at tau_c: {rate}, {root}"
        assert abs(rate - root.real) <= 1e-4, f"growth {rate} vs root {root.real}"
    # tests/tests/lateral_fmpy.rs compares the critical delay printed above with the
    # Rust bisection on the Pade model (lateral::control::critical_delay).
    for v in [10.0, 30.0]:
        print(f"  critical driver delay at {v:.0f} m/s: {critical_delay(v)[0]:.5f} s")


def check_rejects(fmu):
    """Bad parameters fail at initialisation with the FMU's message naming them."""
    cases = [({"V_x": 0.0}, "V_x = 0 is out of range"),
             ({"V_x": 0.5}, "V_x = 0.5 is out of range"),
             ({"Q_1": 1e7, "R": 1.0}, "Q_1/R = 1e7/1e0 = 1e7 is above 1e6"),
             ({"use_V_x_in": True, "finite_horizon": True}, "finite_horizon needs the speed over the whole horizon"),
             ({"V_x": -10.0}, "V_x = -10 is out of range"),
             ({"R": 0.0}, "R = 0 is out of range"),
             ({"Q_3": -1.0}, "Q_3 = -1 is out of range"),
             ({"C_f": 0.0}, "C_f = 0 is out of range"),
             ({"C_r": -1.0}, "C_r = -1 is out of range"),
             ({"m": 0.0}, "m = 0 is out of range"),
             ({"Q_1": 0.0}, "Q_1 = 0 leaves the lateral deviation y unweighted"),
             ({"finite_horizon": True, "t_f": 0.0}, "t_f = 0 s must be after the start time")]
    assert_refused(fmu, cases, stop_time=0.1)


if __name__ == "__main__":
    globals()["check_" + sys.argv[1]](sys.argv[2])
