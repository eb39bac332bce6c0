// Paper 3 (MVM 36(1), 2010, "Measurement of deceleration on the accelerator pedal
// connection"): its printed Table 1, the Crash FMU set up for the barrier impact, and
// the closed forms the runs are checked against, worked out here from the mechanics
// (not read from the FMU or its crate).

// Standard gravity [m/s2] (3rd CGPM, 1901): the FMU's default g.
export const G = 9.80665;

// ECE Regulation No. 33 frontal impact speed [m/s] (paper 3, Fig. 4).
export const V_ECE = 13.42;

// 50 km/h [m/s], the speed of paper 3's Figs. 8-9.
export const V_50 = 50.0 / 3.6;

// The Head Injury Criterion limit of 49 CFR 571.208 (FMVSS 208) S6.2(b): HIC15 shall
// not exceed 700. Applied here to the compartment's pulse: the HIC of a head that
// moved with the cabin.
export const HIC15_LIMIT = 700.0;

// Paper 3, Table 1, as printed: t [ms], x [mm], v [m/s], a [g].
fn table1() {
    #{
        t: [0, 8, 16, 24, 32, 40, 48, 56, 64, 72, 80, 88, 96, 104, 112, 120, 128, 136, 144, 152, 160],
        x: [0.0, 2.5, 2.0, 14.1, 22.4, 29.3, 43.0, 62.5, 97.4, 109.1, 112.6, 109.7, 102.2, 95.6,
            90.3, 87.0, 84.9, 83.2, 79.4, 77.3, 75.8],
        v: [0.32, -0.07, 1.52, 1.04, 0.86, 1.72, 2.45, 4.36, 1.45, 0.45, -0.37, -0.93, -0.83,
            -0.66, -0.42, -0.26, -0.21, -0.49, -0.25, -0.19, -0.13],
        a: [-4.9, 19.9, -6.0, -2.3, 10.7, 9.1, 24.0, -36.4, -12.6, -10.1, -7.1, 1.3, 2.1, 3.1,
            2.0, 0.6, -3.5, 2.9, 0.7, 0.8, 5.0]
    }
}

// The linear stiffness [N/m] that stops mass m [kg] from v0 [m/s] at a peak of
// `peak_g` g: the pulse of a mass on a linear spring is A sin(w t) with A = v0 w,
// w = sqrt(k/m), so k = m (peak_g G / v0)^2.
fn stiffness_for(m, v0, peak_g) {
    let w = peak_g * global::G / v0;
    m * w * w
}

// The three loading points of a straight line of stiffness k [N/m] through 0.2, 0.4
// and 0.6 m (the FMU continues beyond with the last slope).
fn line_points(k) {
    #{ x_load1: 0.2, F_load1: 0.2 * k, x_load2: 0.4, F_load2: 0.4 * k, x_load3: 0.6, F_load3: 0.6 * k }
}

// Unloading 100 times stiffer than loading: restitution sqrt(1/100) = 0.1 on a linear
// structure, "approximately 0.1" for medium and high speed collisions (SAE 931842).
export const UNLOAD_RATIO = 100.0;

// The engine block of the two-mass cars (the FMU's documented sets, crash::sets):
// 200 kg (typical value: 20 % of a 1000 kg car, a cast-iron 1.3-1.6 l four-cylinder with
// its gearbox) on mounts of 10 Hz with the body held and damping ratio 0.2 (typical
// values of rubber mounts); a front engine reaches the barrier after 0.4 m of body
// crush and then crushes 200 kN/m (F_ENGINE at 0.1 m: radiator, fan, cross member).
export const F_ENGINE = 20e3;
fn engine(m_engine, front) {
    #{ m_engine: m_engine, engine_front: front, omega_mount: 2.0 * PI() * 10.0, zeta_mount: 0.2,
       gap_engine: 0.4, F_engine: global::F_ENGINE, x_engine: 0.1 }
}

// The Crash FMU in mode 1: a body of mass m [kg] at v0 [m/s] on a straight structure
// of stiffness k [N/m], unloading UNLOAD_RATIO times stiffer, damping ratio zeta, no
// engine block (add engine(...) with sys.set). RK4 at h_max = 0.1 ms and one
// communication step per 0.1 ms: the run's rows are the criteria's 10 kHz samples.
fn barrier(m, v0, k, zeta, duration) {
    let sys = system();
    sys.add("crash", "Crash");
    sys.set("mode", 1);
    sys.set("m", m);
    sys.set("v0", v0);
    let pts = line_points(k);
    for key in pts.keys() { sys.set(key, pts[key]); }
    sys.set("unload_ratio", global::UNLOAD_RATIO);
    sys.set("zeta", zeta);
    sys.set("m_engine", 0.0);
    sys.set("h_max", 1e-4);
    sys.set("g", global::G);
    sys.start_time = 0.0;
    sys.stop_time = duration;
    sys.step_size = 1e-4;
    sys
}

// The same with an engine block of m_engine [kg] (front or rear) on a body of m [kg].
fn two_mass(m, m_engine, front, v0, k, duration) {
    let sys = barrier(m, v0, k, 0.0, duration);
    let e = engine(m_engine, front);
    for key in e.keys() { sys.set(key, e[key]); }
    sys
}

// The 1000 kg two-mass car: an 800 kg body of stiffness k [N/m] with a 200 kg engine
// block, front or rear, at v0 [m/s], for 0.25 s.
fn car_1000(front, v0, k) { two_mass(800.0, 200.0, front, v0, k, 0.25) }

// That car designed for a peak of target_g g at v0 [m/s]: the body's stiffness by
// bisection on runs, to a bracket of 100 N/m in 0.1-3 MN/m, as the boundary
// `k_front_engine` or `k_rear_engine`.
fn design_two_mass(front, v0, target_g) {
    let name = if front { "k_front_engine" } else { "k_rear_engine" };
    boundary(name, 1e5, 3e6, 100.0, |k| car_1000(front, v0, k).run().final("a_peak_g") - target_g)
}

// The undamped mass on a linear structure, loading k and unloading ratio * k, in closed
// form: the pulse is A sin(w t) up to the crest t_c = pi/(2w), A = v0 w, then
// A cos(w_u (t - t_c)) down to the set, w_u = sqrt(ratio) w; it leaves at -e v0.
// Returns the pulse's criteria (A in g, as the criteria take it).
fn linear_impact(m, v0, k, ratio) {
    let w = sqrt(k / m);
    let w_u = sqrt(ratio) * w;
    let A = v0 * w / global::G;
    let c = #{ w: w, w_u: w_u, A_g: A, t_c: PI() / (2.0 * w), t_end: PI() / (2.0 * w) + PI() / (2.0 * w_u) };
    c.x_max = v0 / w;
    // The set: x_max - F(x_max)/k_u with F = k x_max.
    c.x_perm = c.x_max * (1.0 - 1.0 / ratio);
    // The spring gives back F^2/(2 k_u) = (k/k_u) of the energy: e = sqrt(1/ratio).
    c.restitution = 1.0 / sqrt(ratio);
    c.delta_v = -(1.0 + c.restitution) * v0;
    // |a| >= r A for acos(r)/w on the way up and acos(r)/w_u on the way down: 3 ms in
    // all at r = cos(3 ms / (1/w + 1/w_u)).
    c.clip3ms_g = A * cos(0.003 / (1.0 / w + 1.0 / w_u));
    // GSI = A^2.5 (1/w + 1/w_u) I, I = the integral of sin^2.5 over a quarter period.
    c.GSI = A ** 2.5 * (1.0 / w + 1.0 / w_u) * sine_power_integral(2.5);
    c.HIC15 = linear_hic(c, 0.015);
    c.HIC36 = linear_hic(c, 0.036);
    c
}

// The integral of sin(u)^n over [0, pi/2], by Simpson's rule on 20000 intervals (the
// integrand's u^n start makes the error fall as h^(n+1); 1e-14 here).
fn sine_power_integral(n) {
    let m = 20000;
    let h = PI() / 2.0 / m.to_float();
    let sum = 0.0;
    for i in 0..=m {
        let weight = if i == 0 || i == m { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
        sum += weight * sin(i.to_float() * h) ** n;
    }
    sum * h / 3.0
}

// The pulse |a(t)| in g of linear_impact c.
fn linear_pulse(c, t) {
    if t <= 0.0 || t >= c.t_end { 0.0 }
    else if t <= c.t_c { c.A_g * sin(c.w * t) }
    else { c.A_g * cos(c.w_u * (t - c.t_c)) }
}

// Its integral from 0 to t [g s].
fn linear_area(c, t) {
    if t <= 0.0 { 0.0 }
    else if t <= c.t_c { c.A_g / c.w * (1.0 - cos(c.w * t)) }
    else { c.A_g / c.w + c.A_g / c.w_u * sin(c.w_u * (min(t, c.t_end) - c.t_c)) }
}

// HIC over windows up to W of the linear pulse: for a fixed length the best window has
// equal heights at its ends (rising side at t2 - W, falling side at t2: one root,
// found by bisection to 1e-15 s), and the HIC of that window is (area)^2.5 / W^1.5.
// Taking the longest window is right while the pulse at the window's ends exceeds
// 0.6 times its mean over it (the derivative of HIC in the length); hic_window gives
// both (end_height, mean).
fn linear_hic(c, W) { hic_window(c, W).hic }

fn hic_window(c, W) {
    let lo = c.t_c;
    let hi = c.t_end;
    while hi - lo > 1e-15 {
        let mid = 0.5 * (lo + hi);
        if linear_pulse(c, mid - W) < linear_pulse(c, mid) { lo = mid; } else { hi = mid; }
    }
    let t2 = 0.5 * (lo + hi);
    let area = linear_area(c, t2) - linear_area(c, t2 - W);
    #{ hic: area ** 2.5 / W ** 1.5, t1: t2 - W, t2: t2, end_height: linear_pulse(c, t2), mean: area / W }
}

// The peak deceleration [m/s2] of a mass on a linear spring k with a dashpot of
// damping ratio zeta (c = 2 zeta sqrt(k m)) from v0, in closed form (the Kelvin
// model): x = v0/w_d e^{-zeta w t} sin(w_d t), a = -(2 zeta w v + w^2 x), while the
// structure loads (v > 0); the peak lies before the crest, where v = -2 zeta a / w > 0.
// Maximised by golden-section search on [0, t_crest] to 1e-13 s.
fn kelvin_peak(m, v0, k, zeta) {
    let w = sqrt(k / m);
    let wd = w * sqrt(1.0 - zeta * zeta);
    let decel = |t| {
        let e = exp(-zeta * w * t);
        let x = v0 / wd * e * sin(wd * t);
        let v = v0 * e * (cos(wd * t) - zeta * w / wd * sin(wd * t));
        2.0 * zeta * w * v + w * w * x
    };
    let lo = 0.0;
    let hi = atan(wd, zeta * w) / wd;
    let g = (sqrt(5.0) - 1.0) / 2.0;
    while hi - lo > 1e-13 {
        let a = hi - g * (hi - lo);
        let b = lo + g * (hi - lo);
        if decel.call(a) < decel.call(b) { lo = a; } else { hi = b; }
    }
    let t = 0.5 * (lo + hi);
    #{ peak: decel.call(t), t_peak: t }
}

// The largest |value| of an array.
fn largest(xs) {
    let m = 0.0;
    for x in xs { m = max(m, abs(x)); }
    m
}
