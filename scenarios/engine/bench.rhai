// The Engine on the hydraulic-brake test bench (paper 1, Figs. 10-11): throttle step
// 20 % -> 60 % at t = 2 s, here made by a time event instead of the FMU's own program,
// and the speed's crossing of 4000 rpm located by a condition event.
let sys = system();
sys.add("engine", "Engine");
sys.stop_time = 12.0;
sys.step_size = 0.01;

// The FMU's own program: demand 0.2 + 0.4 from t = 2 s.
let programmed = sys.run();
// The same step by an event, the program switched off.
let evented = sys;
evented.set("bench_step_height", 0.0);
evented.at("throttle step", 2.0, set("throttle", 0.6));
evented.when("4000 rpm", signal("n") >= 4000.0, []);
let run = evented.run();

// Same inputs at the same communication points: the same numbers (1e-12 relative,
// rounding only).
let worst = 0.0;
let a = programmed.series("n");
let b = run.series("n");
for i in 0..a.len() { worst = max(worst, abs(a[i] - b[i]) / a[i]); }
check("a time event steps the throttle as the FMU's program does", worst <= 1e-12,
      #{ largest_relative_difference: worst });

// The steady state at 60 %: K T_full(w) = k w^2 with T_full = a w^2 + b w + c
// (MODELS.md section 1; P_emax 60 kW at 6000 rpm, e_n 0.6, k 2.5e-4), the larger root
// of (K a - k) w^2 + K b w + K c = 0. After 10 s (14 time constants of some 0.7 s)
// the bench is there to 1e-6.
let w_p = 6000.0 * PI() / 30.0;
let t_p = 60e3 / w_p;
let e_n = 0.6;
let qa = -t_p / (2.0 * w_p * w_p * (1.0 - e_n));
let qb = -2.0 * qa * e_n * w_p;
let qc = t_p * (3.0 - 4.0 * e_n) / (2.0 * (1.0 - e_n));
let K = 0.6;
let k = 2.5e-4;
let A = K * qa - k;
let w = (-K * qb - sqrt(K * qb * K * qb - 4.0 * A * K * qc)) / (2.0 * A);
check_rel("steady speed at 60 % throttle", run.final("crank_speed"), w, 1e-6);
report("n_steady_60", w * 30.0 / PI(), "rpm");

// The condition event's crossing, located within its 10 ms step by interpolation,
// against the crossing in a run at 0.1 ms: they agree to 0.1 ms (the linear
// interpolation's error is about h^2/8 |n''/n'|, some 1e-5 s here).
let fired = run.events.filter(|e| e.name == "4000 rpm");
check("the 4000 rpm event fired once", fired.len() == 1, #{ fired: fired.len() });
let fine = evented;
fine.step_size = 1e-4;
let t_fine = fine.run().first(signal("n") >= 4000.0);
check_near("the event's crossing time", fired[0].time, t_fine, 1e-4);
check("the event acted at the communication point after the crossing",
      fired[0].at >= fired[0].time && fired[0].at - fired[0].time < 0.01 + 1e-12,
      #{ crossing: fired[0].time, acted: fired[0].at, step: 0.01 });
report("t_4000rpm", fired[0].time, "s");

let p = plot("bench", "Engine on the test bench: throttle step 20 % to 60 % at 2 s");
p.axes("t [s]", "n [rpm]");
p.line("n", run.times, run.series("n"));
p.vline("4000 rpm reached", fired[0].time);
p.save();
run.write_csv("bench.csv");
