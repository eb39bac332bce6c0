// Overtaking on a road, paper 1 (Radonjic & Jankovic, MVM 36(1), 2010), section 2 and
// Figs. 1-3: where the vehicles are, when the manoeuvre must be over, and whether it
// was safe. SI units throughout (m, s, m/s); kmh() converts.
//
// Distances run along the road from the front of vehicle 1 at t = 0. Vehicle 1
// overtakes vehicle 2; vehicle 3 comes the other way (two-way road) or runs ahead
// in the same direction (one-way road). Vehicles 2 and 3 keep their speeds.
//   x_1o  gap from the front of vehicle 1 to the rear of vehicle 2 (the paper: the
//         safe following distance, see following_distance)
//   x_3o  gap from the front of vehicle 3 to the rear of vehicle 2
//   L_1, L_2  lengths of vehicles 1 and 2
// So the front of vehicle 2 is at S_2(t) = x_1o + L_2 + v_2 t, the front of vehicle 3
// at S_3(t) = x_1o + x_3o - v_3 t (two-way; + v_3 t one-way). t_b is when they meet
// (the paper's point b, S_2 = S_3 = S_b):
//   two-way  t_b = (x_3o - L_2) / (v_2 + v_3)
//   one-way  t_b = (x_3o - L_2) / (v_2 - v_3)   (only if v_2 > v_3)
//   S_b = x_1o + L_2 + v_2 t_b
// Basic criterion (the paper's): S_1(t_b) >= S_b, vehicle 1 level with the front of
// vehicle 2 when vehicle 3 gets there. Strict criterion: the rear of vehicle 1 ahead
// of the front of vehicle 2, plus a return gap, by t_b:
//   S_1(t_b) - L_1 >= S_b + return_gap
// (with v_1 >= v_2 all along, vehicle 1 gains on vehicle 2 all the time, so "by t_b"
// is "at t_b"; pass_time() finds the moment itself in a run).

// Standard gravity as vehicle-dynamics texts round it [m/s2] (9.80665 would move
// x_1o by 0.04 %).
const G = 9.81;
// The paper's x_1o when v_1 = v_2 [m].
const X_1O_EQUAL_SPEEDS = 10.0;

// G for other modules (a module's constants are not visible inside another's
// functions) [m/s2].
fn gravity() { global::G }

// km/h to m/s.
fn kmh(v) { v / 3.6 }

// The paper's safe following distance [m] (after its ref. [4]):
// x_1o = (v_1^2 - v_2^2) / (2 g 3.6^2 (phi + f)) with speeds in km/h, that is
// (v_1^2 - v_2^2) / (2 g (phi + f)) in m/s; 10 m when v_1 = v_2.
fn following_distance(v_1, v_2, phi, f) {
    if v_1 < v_2 {
        throw `the overtaking vehicle (v_1 = ${v_1} m/s) must not be slower than vehicle 2 (v_2 = ${v_2} m/s)`;
    }
    if phi + f <= 0.0 {
        throw `phi + f = ${phi + f} must be positive`;
    }
    if v_1 == v_2 {
        return global::X_1O_EQUAL_SPEEDS;
    }
    (v_1 * v_1 - v_2 * v_2) / (2.0 * global::G * (phi + f))
}

// The published experiment (paper 1, section 5): the Florida set. The vehicle's
// initial speed v_1o = 90 km/h, the adhesion and the rolling resistance are the
// Driveline FMU's defaults (fmu/driveline/src/florida.rs: V_0, PHI, F_0).
fn florida_set() {
    #{ L_1: 4.0, L_2: 4.0, x_3o: 150.0, v_1o: fmu_default("Driveline", "v_0"), v_2: kmh(80.0),
       v_3: kmh(80.0), phi: fmu_default("Driveline", "phi"), f_0: fmu_default("Driveline", "f_0") }
}

// Two-way road: vehicle 3 comes the other way. `p` has L_1, L_2, x_3o, v_1o, v_2, v_3,
// phi, f_0, and may have x_1o (else the safe following distance) and return_gap
// (else 0). Returns them with x_1o, t_b, S_b, S_1_constant (the distance of vehicle 1
// by t_b at constant speed) and a_needed (the constant acceleration that makes
// S_1(t_b) = S_b).
fn two_way(p) { road(p, true) }

// One-way road: vehicle 3 runs ahead in the same direction (slower than vehicle 2).
fn one_way(p) { road(p, false) }

private fn road(p, two_way) {
    for key in ["L_1", "L_2", "x_3o", "v_1o", "v_2", "v_3", "phi", "f_0"] {
        if !(key in p) { throw `the road needs ${key}`; }
    }
    let g = #{ L_1: p.L_1, L_2: p.L_2, x_3o: p.x_3o, v_1o: p.v_1o, v_2: p.v_2, v_3: p.v_3,
               phi: p.phi, f_0: p.f_0, two_way: two_way };
    g.x_1o = if "x_1o" in p { p.x_1o } else { following_distance(p.v_1o, p.v_2, p.phi, p.f_0) };
    g.return_gap = if "return_gap" in p { p.return_gap } else { 0.0 };
    let closing = if two_way { p.v_2 + p.v_3 } else { p.v_2 - p.v_3 };
    if closing <= 0.0 {
        throw `on a one-way road the fronts of vehicles 2 and 3 meet only if v_2 > v_3 (v_2 = ${p.v_2}, v_3 = ${p.v_3} m/s)`;
    }
    if p.x_3o <= p.L_2 {
        throw `x_3o = ${p.x_3o} m must be longer than vehicle 2 (L_2 = ${p.L_2} m)`;
    }
    g.t_b = (p.x_3o - p.L_2) / closing;
    g.S_b = g.x_1o + p.L_2 + p.v_2 * g.t_b;
    g.S_1_constant = p.v_1o * g.t_b;
    g.a_needed = 2.0 * (g.S_b - g.S_1_constant) / (g.t_b * g.t_b);
    g
}

// The front of vehicle 2 at time t [m].
fn S_2(g, t) { g.x_1o + g.L_2 + g.v_2 * t }

// The front of vehicle 3 at time t [m].
fn S_3(g, t) {
    let direction = if g.two_way { -1.0 } else { 1.0 };
    g.x_1o + g.x_3o + direction * g.v_3 * t
}

// The basic criterion's margin S_1(t_b) - S_b [m] (>= 0: safe), from the distance
// vehicle 1 covered by t_b.
fn basic_margin(g, S_1_tb) { S_1_tb - g.S_b }

fn basic_safe(g, S_1_tb) { basic_margin(g, S_1_tb) >= 0.0 }

// The strict criterion's margin S_1(t_b) - L_1 - return_gap - S_b [m] (>= 0: safe).
fn strict_margin(g, S_1_tb) { S_1_tb - g.L_1 - g.return_gap - g.S_b }

fn strict_safe(g, S_1_tb) { strict_margin(g, S_1_tb) >= 0.0 }

// When the rear of vehicle 1 gets ahead of the front of vehicle 2 plus the return gap
// in `run`, whose variable `s` is vehicle 1's distance: the first t with
// S_1(t) - L_1 >= S_2(t) + return_gap; () if it never does.
fn pass_time(g, run, s) {
    run.first(signal(s) - g.v_2 * time() >= g.x_1o + g.L_2 + g.L_1 + g.return_gap)
}
