// Paper 3, Table 1: the measured displacement of the bulkhead at the pedal joint
// (point "A", every 8 ms) played back by the Crash FMU (mode 0, its packed record),
// its speed and acceleration by the paper's forward differences, against the printed
// columns. The printed g column divides by 10 m/s2, not by standard gravity: the FMU's
// g is set to 10 here, and the run with 9.80665 is shown to fit worse.
import "crash" as cr;

let table = cr::table1();
let sys = system();
sys.add("crash", "Crash");
sys.set("mode", 0);
sys.set("record_file", "");
sys.set("cfc_filter", false);
sys.start_time = 0.0;
sys.stop_time = 0.16;
sys.step_size = 0.008;
sys.set("g", 10.0);
let r = sys.run();
let standard = sys.run(#{ g: cr::G });

// Row by row: x is the printed column (converted to m, exact to 1e-12); v_i needs
// x_{i+1} (rows 1-20) and a_i needs v_{i+1} (rows 1-19): the paper's last rows cannot
// be derived from its displacement column (they need samples after 160 ms).
let worst_x = 0.0;
let worst_v = 0.0;
let worst_a = 0.0;
let worst_a_standard = 0.0;
let rows = [];
for i in 0..21 {
    let t = table.t[i] / 1000.0;
    let row = #{ t_ms: table.t[i], x_mm: r.at("x", t) * 1000.0, x_printed: table.x[i],
                 v: r.at("v", t), v_printed: table.v[i], a_g: r.at("a_g", t), a_printed: table.a[i],
                 a_g_standard: standard.at("a_g", t) };
    worst_x = max(worst_x, abs(row.x_mm - row.x_printed));
    if i < 20 { worst_v = max(worst_v, abs(row.v - row.v_printed)); }
    if i < 19 {
        worst_a = max(worst_a, abs(row.a_g - row.a_printed));
        worst_a_standard = max(worst_a_standard, abs(row.a_g_standard - row.a_printed));
    }
    rows.push(row);
}
table(rows, ["t_ms", "x_mm", "x_printed", "v", "v_printed", "a_g", "a_printed", "a_g_standard"]);
write_csv("table1.csv", rows, ["t_ms", "x_mm", "x_printed", "v", "v_printed", "a_g", "a_printed", "a_g_standard"]);
check("x is the printed displacement column (1e-12 mm)", worst_x <= 1e-12, #{ worst_mm: worst_x });
// The issue's bound: 0.015 m/s (row 18 differs by exactly that in decimal:
// (79.4 - 83.2)/8 = -0.475 against the printed -0.49; 1e-12 for the binary rounding).
check("speeds within 0.015 m/s of the printed ones (rows 1-20)", worst_v <= 0.015 + 1e-12,
      #{ worst_m_s: worst_v });
// The printed accelerations come from the printed (rounded) speeds: 0.015 m/s of speed
// error over 8 ms, twice, is 3.75 m/s2 = 0.375 g, plus 0.05 g of printing: 0.425 g.
check("accelerations within 0.425 g of the printed ones with g = 10 (rows 1-19)", worst_a <= 0.425,
      #{ worst_g: worst_a });
check("with g = 9.80665 the printed g column is out of that bound: it divides by 10",
      worst_a_standard > 0.425 && worst_a < worst_a_standard,
      #{ worst_g_10: worst_a, worst_g_standard: worst_a_standard });
report("worst_speed_difference", worst_v, "m/s");
report("worst_acceleration_difference_g10", worst_a, "g");
report("worst_acceleration_difference_g_standard", worst_a_standard, "g");

// The paper's reading of the record: the maximum 112.6 mm at 80 ms; the spring-back
// to about 75 mm (75.8 mm at 160 ms); the acceleration changes sign near the maximum
// (the snap-through), against the design criterion that it keep one sign.
check_near("x_max = 112.6 mm", r.final("x_max") * 1000.0, 112.6, 1e-9);
check_near("t_x_max = 80 ms", r.final("t_x_max"), 0.080, 1e-12);
check_near("x_perm: about 75 mm (the last sample, 75.8 mm)", r.final("x_perm") * 1000.0, 75.8, 1e-9);
check("the acceleration changes sign", r.final("one_sign") == 0.0,
      #{ one_sign: r.final("one_sign"), a_max_g: r.max("a_g"), a_min_g: r.min("a_g") });
// The peak in the printed column is -36.4 g at 56 ms; derived: within the 0.425 g.
check_near("the peak, |a| at 56 ms, against the printed 36.4 g", r.final("a_peak_g"), 36.4, 0.425);
check_near("t_peak = 56 ms", r.final("t_peak"), 0.056, 1e-12);
report("a_peak_g10", r.final("a_peak_g"), "g");

let ts = r.times.map(|t| t * 1000.0);
let printed_t = table.t;
let p = plot("table1_x", "Paper 3, Table 1: displacement of point A");
p.axes("t [ms]", "x [mm]");
p.line("Crash FMU playback", ts, r.series("x").map(|x| x * 1000.0));
p.points("printed", printed_t, table.x);
p.save();
let q = plot("table1_v", "Paper 3, Table 1: speed by forward differences");
q.axes("t [ms]", "v [m/s]");
q.line("Crash FMU", ts, r.series("v"));
q.points("printed", printed_t, table.v);
q.save();
let s = plot("table1_a_g", "Paper 3, Table 1 and Fig. 3: acceleration by forward differences");
s.axes("t [ms]", "a [g]");
s.line("Crash FMU, g = 10", ts, r.series("a_g"));
s.line("Crash FMU, g = 9.80665", ts, standard.series("a_g"));
s.points("printed", printed_t, table.a);
s.save();
