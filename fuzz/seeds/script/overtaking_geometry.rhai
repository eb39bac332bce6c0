// Tests of scenarios/lib/overtaking.rhai against closed forms worked by hand from
// paper 1, section 2 (no simulation). Tolerances: 1e-9 relative, far above the
// rounding of a few float operations and far below any figure the paper prints.
import "overtaking" as ot;

let road = ot::two_way(ot::florida_set());

// The safe following distance as the paper prints it, speeds in km/h:
// x_1o = (v_1^2 - v_2^2) / (2 g 3.6^2 (phi + f)) = 1700 / (2 * 9.81 * 12.96 * 0.768).
let x_1o_paper = (90.0 * 90.0 - 80.0 * 80.0) / (2.0 * 9.81 * 3.6 * 3.6 * (0.75 + 0.018));
check_rel("x_1o is the paper's formula in km/h", road.x_1o, x_1o_paper, 1e-9);
check_rel("x_1o = 8.7053 m for 90 and 80 km/h", road.x_1o, 8.705299088, 1e-9);
check_near("x_1o = 10 m at equal speeds", ot::following_distance(20.0, 20.0, 0.75, 0.018), 10.0, 0.0);

// The fronts of vehicles 2 and 3 meet after closing x_3o - L_2 = 146 m at
// 160 km/h = 400/9 m/s: t_b = 146 * 9 / 400 = 3.285 s exactly.
check_rel("t_b = 3.285 s (two-way)", road.t_b, 3.285, 1e-12);
// S_b = x_1o + L_2 + v_2 t_b = x_1o + 4 + (200/9) * 3.285 = x_1o + 77.
check_rel("S_b = x_1o + 77 m", road.S_b, road.x_1o + 77.0, 1e-12);
check_rel("S_2(t_b) = S_b", ot::S_2(road, road.t_b), road.S_b, 1e-12);
check_rel("S_3(t_b) = S_b", ot::S_3(road, road.t_b), road.S_b, 1e-12);
check_near("S_3(0) = x_1o + x_3o", ot::S_3(road, 0.0), road.x_1o + 150.0, 1e-12);

// At constant speed vehicle 1 covers 25 * 3.285 = 82.125 m: 3.58 m short.
check_rel("S_1 at constant speed = 82.125 m", road.S_1_constant, 82.125, 1e-12);
check("constant speed is not safe", !ot::basic_safe(road, road.S_1_constant));
// The constant acceleration a_needed makes v t_b + a t_b^2 / 2 = S_b exactly.
let s_a = road.v_1o * road.t_b + 0.5 * road.a_needed * road.t_b * road.t_b;
check_near("a_needed closes the gap", ot::basic_margin(road, s_a), 0.0, 1e-9);
check_rel("a_needed = 2 (S_b - 82.125) / 3.285^2", road.a_needed,
          2.0 * (road.S_b - 82.125) / (3.285 * 3.285), 1e-12);

// The strict criterion asks for L_1 + return_gap more.
let strict = ot::two_way(ot::florida_set() + #{ return_gap: 2.0 });
check_near("strict margin = basic - L_1 - gap", ot::strict_margin(strict, 100.0),
           ot::basic_margin(strict, 100.0) - 6.0, 1e-12);
check("safe by the basic criterion, not by the strict one",
      ot::basic_safe(strict, strict.S_b + 1.0) && !ot::strict_safe(strict, strict.S_b + 1.0));

// One-way road: vehicle 3 at 60 km/h ahead; vehicle 2 closes 146 m at 20 km/h:
// t_b = 146 * 3.6 / 20 = 26.28 s.
let one = ot::one_way(ot::florida_set() + #{ v_3: ot::kmh(60.0) });
check_rel("t_b = 26.28 s (one-way)", one.t_b, 26.28, 1e-12);
check_rel("one-way S_3(t_b) = S_b", ot::S_3(one, one.t_b), one.S_b, 1e-12);
let refused = false;
try { ot::one_way(ot::florida_set()); } catch (e) { refused = `${e}`.contains("v_2 > v_3"); }
check("one-way without a slower vehicle 3 is refused", refused);
let slower = false;
try { ot::following_distance(20.0, 25.0, 0.75, 0.018); } catch { slower = true; }
check("an overtaking vehicle slower than vehicle 2 is refused", slower);

report("x_1o", road.x_1o, "m");
report("t_b", road.t_b, "s");
report("S_b", road.S_b, "m");
report("a_needed", road.a_needed, "m/s2");
