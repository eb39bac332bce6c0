// The SAE J211-1 / ISO 6487 route against the paper's raw double differentiation, on a
// synthetic displacement record with measurement noise (the issue: the filtered route
// recovers the true peak within 5 % where raw double differentiation does not).
//
// The record: a point at rest, driven by a half-sine pulse of A = 30 g for T = 80 ms
// (a vehicle-like pulse, paper 3 Fig. 4) from t_0 = 0.1 s, then coasting; 0.5 s at
// 1 kHz (a displacement channel sampled as a high-speed film is; J211's CFC 60, its
// class for vehicle structural accelerations, needs 600 Hz). Its displacement is the
// closed form x = (A T/pi) (s - (T/pi) sin(pi s/T)), s = t - t_0, during the pulse.
// Noise: uniform within +-20 um (typical value: the resolution of a displacement
// transducer or film reading), from a fixed linear congruential sequence (Numerical
// Recipes' ranqd1 constants), so the run is the same every time.
import "crash" as cr;

let A = 30.0 * cr::G;
let T = 0.08;
let t0 = 0.1;
let v_end = 2.0 * A * T / PI();
let x_true = |t| {
    let s = t - t0;
    if s <= 0.0 { 0.0 }
    else if s <= T { A * T / PI() * (s - T / PI() * sin(PI() * s / T)) }
    else { A * T * T / PI() + v_end * (s - T) }
};
let a_true = |t| {
    let s = t - t0;
    if s <= 0.0 || s >= T { 0.0 } else { A * sin(PI() * s / T) }
};
let dt = 1e-3;
let t = linspace(0.0, 0.5, 501);
let clean = t.map(|s| x_true.call(s));
let half_width = 20e-6;
let seed = 12345;
let noisy = [];
for x in clean {
    seed = (1664525 * seed + 1013904223) % 4294967296;
    noisy.push(x + half_width * (2.0 * seed.to_float() / 4294967296.0 - 1.0));
}

let peak_true = A / cr::G;
let raw_clean = pulse_criteria(t, forward_differences(t, clean).a);
let raw = forward_differences(t, noisy);
let raw_c = pulse_criteria(t, raw.a);
let cfc = cfc_differences(t, noisy, 60);
let cfc_c = pulse_criteria(t, cfc.a);
let error = |p| abs(p - peak_true) / peak_true;
report("peak_true_g", peak_true, "g");
report("peak_raw_g", raw_c.a_peak_g, "g");
report("peak_cfc60_g", cfc_c.a_peak_g, "g");

// Without the noise the forward differences find the peak: a_i is the second
// difference of x around t_i + dt, within (pi dt/T)^2 / 12 = 1.3e-4 of the smooth
// pulse there, on a grid whose nearest sample to the crest is at most dt/2 away
// (1 - cos(pi dt / (2 T)) = 1.9e-4): 1e-3.
check("raw differences of the clean record recover the peak (0.1 %)", error.call(raw_clean.a_peak_g) < 1e-3,
      #{ peak_g: raw_clean.a_peak_g, relative_error: error.call(raw_clean.a_peak_g) });
check("with the noise, raw double differentiation misses the peak by more than 5 %",
      error.call(raw_c.a_peak_g) > 0.05, #{ peak_g: raw_c.a_peak_g, relative_error: error.call(raw_c.a_peak_g) });
check("the CFC 60 route recovers it within 5 %", error.call(cfc_c.a_peak_g) < 0.05,
      #{ peak_g: cfc_c.a_peak_g, relative_error: error.call(cfc_c.a_peak_g) });
// And the speed change 2 A T / pi, between 50 and 450 ms (away from the padded ends):
// the noise on a speed is at most 2 x 20 um / 2 ms = 0.02 m/s before the filter, which
// passes a fraction of it; 0.015 m/s (1e-3 of the 15 m/s).
check_near("the CFC 60 route keeps the pulse's speed change", cfc.v[450] - cfc.v[50], v_end, 0.015);

// Why raw fails: the second difference of independent noise of variance s^2 has
// variance (1 + 4 + 1) s^2 / dt^4; uniform noise within +-h has s = h / sqrt(3). The
// record's 499 accelerations estimate that spread to some 5 % (neighbours share
// samples); 15 %.
let predicted = sqrt(6.0) * half_width / sqrt(3.0) / (dt * dt);
let raw_of_clean = forward_differences(t, clean).a;
let sum = 0.0;
for i in 0..499 {
    let d = raw.a[i] - raw_of_clean[i];
    sum += d * d;
}
let spread = sqrt(sum / 499.0);
check_rel("the raw acceleration's noise is the predicted sqrt(6) s / dt^2", spread, predicted, 0.15);
report("raw_noise_m_s2", spread, "m/s2");

let p = plot("cfc_noisy_record", "Half-sine pulse of 30 g from a noisy displacement record (+-20 um, 1 kHz)");
p.axes("t [s]", "a [g]");
p.line("raw double differentiation (forward differences)", t, raw.a.map(|a| a / cr::G));
p.line("CFC 60 (SAE J211-1), then central differences", t, cfc.a.map(|a| a / cr::G));
p.line("true pulse", t, t.map(|s| a_true.call(s) / cr::G));
p.save();
