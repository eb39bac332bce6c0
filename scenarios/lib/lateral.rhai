// Paper 2 (Jankovic et al., "Vehicle steering control", MVM 36(1), 2010): the
// LateralDynamics FMU set up for the paper's cases, and the closed forms its runs are
// checked against, worked out here from the model's equations (not read from the FMU):
//
//   the single-track model in path-error coordinates, state [y, ydot, eps, epsdot],
//   front-wheel angle delta = beta / i_s (Rajamani, Vehicle Dynamics and Control,
//   2nd ed., eq. 2.45; C_f, C_r per tyre, so each axle has 2C):
//     yddot   = a22 ydot + a23 eps + a24 epsdot + b2 delta
//     epsddot = a42 ydot + a43 eps + a44 epsdot + b4 delta
//
// In Laplace form (zero initial state) M(s) [Y; E] = [b2; b4] delta(s) with
//   M(s) = [s^2 - a22 s, -(a23 + a24 s); -a42 s, s^2 - a43 - a44 s],
// and det M(s) = s^2 Q(s): the double zero eigenvalue of path-error coordinates (a
// lateral offset and a constant heading error stay; the second because V a42 = -a43)
// times the handling modes Q(s) = s^2 + q1 s + q0,
//   q1 = -(a22 + a44),  q0 = a22 a44 - a43 - a42 a24.
// So Y(s) = N(s) U(s) / (s^2 Q(s)), and once the handling modes have died out,
//   y(t) -> slope t + offset,  slope = G(0) U(0),  offset = G'(0) U(0) + G(0) U'(0)
// with G = N/Q: the residues of the double pole at 0 (U analytic there). This is why
// a fixed steering wheel lets every disturbance grow without bound (Figs. 4-13).
//
// Complex numbers are [re, im].

// Rajamani's example sedan (ch. 3, the lateral-control examples; the FMU's documented
// parameter set) and the steering ratio 16 (typical value: passenger-car overall
// steering ratios lie between about 14 and 20). Every scenario sets these on the FMU,
// so its closed forms and its runs describe the same car whatever the defaults become.
fn sedan() {
    #{ m: 1573.0, I_z: 2873.0, l_f: 1.1, l_r: 1.58, C_f: 80000.0, C_r: 80000.0, i_s: 16.0 }
}

// Paper 2's speeds [m/s]: 20 m/s (Figs. 4-7, 10-25) and 5 m/s (Figs. 8-9: the caption
// says 5 m/s, the text 10 km/h; the captions are followed).
export const V_HIGH = 20.0;
export const V_LOW = 5.0;

// The LQR weights of the FMU's documented set (Bryson's rule: Q_i = 1/x_i,max^2,
// R = 1/delta_max^2 with y 1 m, ydot 2 m/s, eps 0.2 rad, epsdot 0.5 rad/s, delta
// 0.1 rad); the paper gives none.
fn bryson() { #{ Q_1: 1.0, Q_2: 0.25, Q_3: 25.0, Q_4: 4.0, R: 100.0 } }

// The FMU for car `p` at speed `v_x` [m/s] with `controller` (0 fixed wheel, 1 driver,
// 2 LQR, 3 both), no disturbance: the scenario adds its own. 0.01 s steps (the FMU
// steps exactly; the step is only the output grid).
fn vehicle(p, v_x, controller) {
    let sys = system();
    sys.add("car", "LateralDynamics");
    for k in p.keys() { sys.set(k, p[k]); }
    sys.set("V_x", v_x);
    sys.set("controller", controller);
    sys.set("y_0", 0.0);
    sys.set("vy_0", 0.0);
    sys.step_size = 0.01;
    sys
}

// The coefficients of eq. 2.45 for car p at speed v [m/s].
fn coefficients(p, v) {
    let cf2 = 2.0 * p.C_f;
    let cr2 = 2.0 * p.C_r;
    let c = #{
        V: v, i_s: p.i_s,
        a22: -(cf2 + cr2) / (p.m * v),
        a23: (cf2 + cr2) / p.m,
        a24: (-cf2 * p.l_f + cr2 * p.l_r) / (p.m * v),
        a42: -(cf2 * p.l_f - cr2 * p.l_r) / (p.I_z * v),
        a43: (cf2 * p.l_f - cr2 * p.l_r) / p.I_z,
        a44: -(cf2 * p.l_f * p.l_f + cr2 * p.l_r * p.l_r) / (p.I_z * v),
        b2: cf2 / p.m,
        b4: cf2 * p.l_f / p.I_z
    };
    c.q1 = -(c.a22 + c.a44);
    c.q0 = c.a22 * c.a44 - c.a43 - c.a42 * c.a24;
    c
}

// The handling modes are stable when Q(s) is Hurwitz: q0 > 0 and q1 > 0.
fn handling_stable(c) { c.q0 > 0.0 && c.q1 > 0.0 }

// The slowest handling mode's decay rate [1/s]: the real part of Q's roots closest
// to zero (complex pair: q1/2).
fn handling_decay(c) {
    let disc = c.q1 * c.q1 - 4.0 * c.q0;
    if disc < 0.0 { c.q1 / 2.0 } else { (c.q1 - sqrt(disc)) / 2.0 }
}

// y -> slope t + offset for Y(s) = N(s) U(s) / (s^2 Q(s)), from N(0), N'(0), U(0),
// U'(0) (see the top of this file).
fn ramp(c, n0, n1, u0, u1) {
    let g0 = n0 / c.q0;
    let g1 = (n1 * c.q0 - n0 * c.q1) / (c.q0 * c.q0);
    #{ slope: g0 * u0, offset: g1 * u0 + g0 * u1 }
}

// An initial lateral velocity vy [m/s] (y, eps, epsdot zero at t = 0): the right-hand
// side is [vy; 0] (from s^2 Y - ydot(0)), so N(s) = vy (s^2 - a44 s - a43), U = 1.
// The heading settles at eps -> a42 vy / q0 (E(s) = a42 vy / (s Q(s))).
fn initial_velocity(c, vy) {
    let r = ramp(c, -vy * c.a43, -vy * c.a44, 1.0, 0.0);
    r.eps = c.a42 * vy / c.q0;
    r
}

// A front-wheel angle delta(s) = U(s), with U(0) = u0 and U'(0) = u1 (the front-wheel
// angle's integral and minus its first moment): N(s) = b2 (s^2 - a44 s - a43) + b4 (a23 + a24 s).
fn steering(c, u0, u1) {
    let r = ramp(c, c.b4 * c.a23 - c.b2 * c.a43, c.b4 * c.a24 - c.b2 * c.a44, u0, u1);
    // E(s) = U(s) (b4 s - a22 b4 + a42 b2) / (s Q(s)).
    r.eps = (c.a42 * c.b2 - c.a22 * c.b4) / c.q0 * u0;
    r
}

// Complex arithmetic.
fn cx(re, im) { [re, im] }
fn cadd(a, b) { [a[0] + b[0], a[1] + b[1]] }
fn csub(a, b) { [a[0] - b[0], a[1] - b[1]] }
fn cmul(a, b) { [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]] }
fn cscale(a, k) { [a[0] * k, a[1] * k] }
fn cdiv(a, b) {
    let d = b[0] * b[0] + b[1] * b[1];
    [(a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d]
}
fn cabs(a) { hypot(a[0], a[1]) }
fn carg(a) { atan(a[1], a[0]) }

// (sI - A)^-1 B at complex s: [Y, sY, E, sE] per unit front-wheel angle, by Cramer's
// rule on M(s).
fn state_response(c, s) {
    let s2 = cmul(s, s);
    let m11 = csub(s2, cscale(s, c.a22));
    let m12 = cscale(cadd(cx(c.a23, 0.0), cscale(s, c.a24)), -1.0);
    let m21 = cscale(s, -c.a42);
    let m22 = csub(csub(s2, cx(c.a43, 0.0)), cscale(s, c.a44));
    let det = csub(cmul(m11, m22), cmul(m12, m21));
    let y = cdiv(csub(cscale(m22, c.b2), cscale(m12, c.b4)), det);
    let e = cdiv(csub(cscale(m11, c.b4), cscale(m21, c.b2)), det);
    [y, cmul(s, y), e, cmul(s, e)]
}

// Y/delta at s = j omega.
fn lateral_response(c, omega) { state_response(c, cx(0.0, omega))[0] }

// The driver loop of paper eq. 8 without its delay, L(j omega): the steering-wheel
// angle -K_D (1 + T_L s) / ((1 + T_I s)(1 + T_N s)) times the lateral deviation, through
// the steering ratio to the wheels (negative feedback: 1 + L e^{-tau s} = 0 closes it).
fn driver_loop(c, d, omega) {
    let s = cx(0.0, omega);
    let one = cx(1.0, 0.0);
    let lead = cadd(one, cscale(s, d.T_L));
    let lags = cmul(cadd(one, cscale(s, d.T_I)), cadd(one, cscale(s, d.T_N)));
    cmul(cscale(cdiv(lead, lags), d.K_D / c.i_s), lateral_response(c, omega))
}

// The critical delay of the driver loop [s]: at a gain crossover |L(j w)| = 1 the
// delay's phase lag w tau uses up the phase margin phi = arg L + pi (in (0, 2 pi]) when
// tau = phi / w; the smallest over the crossovers (log scan of 0.01-100 rad/s in 4000
// steps, bisection to 1e-12 relative) is where the delay-free stable loop first loses
// stability (Nyquist). Returns #{ tau, omega, phase_margin }.
fn critical_delay(c, d) {
    let best = ();
    let gain = |w| ln(cabs(driver_loop(c, d, w)));
    let n = 4000;
    let w0 = 0.01;
    let ratio = 1e4;
    let prev_w = w0;
    let prev_g = gain.call(w0);
    for i in 1..=n {
        let w = w0 * ratio ** (i.to_float() / n.to_float());
        let g = gain.call(w);
        if (prev_g < 0.0) != (g < 0.0) {
            let lo = prev_w;
            let hi = w;
            while hi - lo > 1e-12 * hi {
                let mid = sqrt(lo * hi);
                if (gain.call(mid) < 0.0) == (prev_g < 0.0) { lo = mid; } else { hi = mid; }
            }
            let wc = sqrt(lo * hi);
            let phi = carg(driver_loop(c, d, wc)) + PI();
            while phi <= 0.0 { phi += 2.0 * PI(); }
            while phi > 2.0 * PI() { phi -= 2.0 * PI(); }
            let tau = phi / wc;
            if best == () || tau < best.tau {
                best = #{ tau: tau, omega: wc, phase_margin: phi };
            }
        }
        prev_w = w;
        prev_g = g;
    }
    best
}

// Kalman's return-difference identity of an LQR gain K (u = -K x, u the front-wheel
// angle) at s = j omega: R |1 + K (sI - A)^-1 B|^2 = R + sum_i Q_i |((sI - A)^-1 B)_i|^2.
// It holds exactly for K = R^-1 B' P with P the stabilising solution of the algebraic
// Riccati equation (and, for one input, only for an optimal gain). Returns both sides.
fn return_difference(c, k, w, omega) {
    let x = state_response(c, cx(0.0, omega));
    let loop_gain = cx(0.0, 0.0);
    for i in 0..4 { loop_gain = cadd(loop_gain, cscale(x[i], k[i])); }
    let lhs = w.R * cabs(cadd(cx(1.0, 0.0), loop_gain)) ** 2.0;
    let q = [w.Q_1, w.Q_2, w.Q_3, w.Q_4];
    let rhs = w.R;
    for i in 0..4 { rhs += q[i] * cabs(x[i]) ** 2.0; }
    #{ lhs: lhs, rhs: rhs }
}

// The LQR gain a run reports, [K_1, K_2, K_3, K_4].
fn gain(run) { [run.final("K_1"), run.final("K_2"), run.final("K_3"), run.final("K_4")] }

// The last time |series - target| exceeds `band` (0 if it never does): the settling
// time into that band.
fn settling_time(run, name, target, band) {
    let t = run.times;
    let y = run.series(name);
    let i = y.len() - 1;
    while i >= 0 && abs(y[i] - target) <= band { i -= 1; }
    if i < 0 { 0.0 } else { t[i] }
}

// The overshoot of a return from `start` to `target`: the largest excursion beyond
// the target, on the far side from the start, as a fraction of |start - target|.
fn overshoot(run, name, start, target) {
    let side = if start > target { -1.0 } else { 1.0 };
    let worst = 0.0;
    for v in run.series(name) { worst = max(worst, side * (v - target)); }
    worst / abs(start - target)
}

// The largest |value| of a series on the rows with t in [from, to].
fn peak_between(run, name, from, to) {
    let t = run.times;
    let y = run.series(name);
    let worst = 0.0;
    for i in 0..t.len() {
        if t[i] >= from && t[i] <= to { worst = max(worst, abs(y[i])); }
    }
    worst
}

// The largest |value| of a series over the whole run.
fn peak(run, name) { max(abs(run.min(name)), abs(run.max(name))) }

// The largest |difference| between a series and f(t) on the rows with t in [from, to].
fn worst_between(run, name, from, to, f) {
    let t = run.times;
    let y = run.series(name);
    let worst = 0.0;
    for i in 0..t.len() {
        if t[i] >= from && t[i] <= to { worst = max(worst, abs(y[i] - f.call(t[i]))); }
    }
    worst
}

// The same on the rows with t >= from.
fn worst_against(run, name, from, f) { worst_between(run, name, from, run.end_time, f) }

// The LQR cost J = integral of x'Qx + R delta^2 dt of a run under the weights w (a
// map with Q_1..Q_4, R), by the trapezoid rule on its rows.
fn lqr_cost(run, w) {
    let t = run.times;
    let s = [run.series("latdev"), run.series("latvel"), run.series("yawan"),
             run.series("yawvel"), run.series("delta")];
    let k = [w.Q_1, w.Q_2, w.Q_3, w.Q_4, w.R];
    let integrand = |i| {
        let sum = 0.0;
        for j in 0..5 { sum += k[j] * s[j][i] * s[j][i]; }
        sum
    };
    let total = 0.0;
    let prev = integrand.call(0);
    for i in 1..t.len() {
        let cur = integrand.call(i);
        total += 0.5 * (t[i] - t[i - 1]) * (prev + cur);
        prev = cur;
    }
    total
}

// The LQR (controller 2) on car p (with its weights) at speed v after an initial
// offset y_0 [m] and lateral velocity vy_0 [m/s], for 10 s.
fn lqr_run(p, v, y_0, vy_0) {
    let sys = vehicle(p, v, 2);
    sys.set("y_0", y_0);
    sys.set("vy_0", vy_0);
    sys.stop_time = 10.0;
    sys.run()
}

// How one-sided a series is: its smaller excursion from zero over its larger (0: it
// keeps one sign; 1: as far below zero as above).
fn two_sidedness(run, name) {
    let lo = abs(run.min(name));
    let hi = abs(run.max(name));
    if max(lo, hi) == 0.0 { 0.0 } else { min(lo, hi) / max(lo, hi) }
}
