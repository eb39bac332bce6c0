// The overtaking vehicle of paper 1, section 5: the Zastava Florida 1.4 l, as the
// Engine FMU (driven by the driveline's speed) and the Driveline FMU (its defaults
// are the Florida set: fmu/driveline/src/florida.rs) in a fixed gear.

// The Florida's engine (fmu/driveline/src/florida.rs, engine set): P_emax [W], n_P
// [rpm], e_n [1].
const P_EMAX = 52e3;
const N_P = 6000.0;
const E_N = 0.5;

// The maximum torque of the paper's empirical engine [N.m] (MODELS.md section 1):
// T_emax = T_P (3 - e_n) / 2 with T_P = P_emax / omega_P.
fn T_emax(P_emax, n_P, e_n) {
    P_emax / (n_P * PI() / 30.0) * (3.0 - e_n) / 2.0
}

// An engine: P_emax [W], n_P [rpm], e_n [1].
fn engine(P_emax, n_P, e_n) { #{ P_emax: P_emax, n_P: n_P, e_n: e_n } }

// The Florida's own engine.
fn florida_engine() { engine(global::P_EMAX, global::N_P, global::E_N) }

// Engine + Driveline for an overtaking from `road` (a map from overtaking::two_way):
// the engine `e` (a map from engine()) at full throttle, the given gear (shift_law 0:
// the gear input), starting at road.v_1o on a road of adhesion road.phi and rolling
// resistance road.f_0; 10 s at 1 ms. The clutch holds 1.5 T_emax (the Driveline's
// T_clutch rule, 160 N.m for the Florida's 103.5 N.m), so that a stronger engine in
// the sweep gets a clutch made for it rather than one that slips.
fn vehicle(road, gear, e) {
    let sys = system();
    sys.add("engine", "Engine");
    sys.add("car", "Driveline");
    sys.set("engine.bench", false);
    sys.set("engine.throttle", 1.0);
    sys.set("engine.P_emax", e.P_emax);
    sys.set("engine.n_P", e.n_P);
    sys.set("engine.e_n", e.e_n);
    sys.set("car.T_clutch", 1.5 * T_emax(e.P_emax, e.n_P, e.e_n));
    sys.set("car.shift_law", 0);
    sys.set("car.gear", gear);
    sys.set("car.v_0", road.v_1o);
    sys.set("car.phi", road.phi);
    sys.set("car.f_0", road.f_0);
    sys.connect("engine.torque", "car.engine_torque");
    sys.connect("engine.n_T", "car.n_T");
    sys.connect("engine.n_Pmax", "car.n_P");
    sys.connect("car.engine_speed", "engine.speed");
    sys.stop_time = 10.0;
    sys.step_size = 1e-3;
    sys.record(["car.s", "car.v", "car.a", "engine.n", "engine.torque", "engine.T_emax"]);
    sys
}
