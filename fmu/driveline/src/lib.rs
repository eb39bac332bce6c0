//! The Driveline FMU: paper 1 (Radonjić & Janković, MVM 36(1), 2010), sections 1 and 4 —
//! friction clutch, gearbox (step or continuously variable), final drive, tyres and the
//! longitudinal vehicle. With the Engine FMU (driven, `bench = false`) it makes the
//! vehicle of the overtaking experiments.
//!
//! Its inputs and outputs, the Florida run and its figures against the published ones
//! are in `fmu/driveline/README.md`. This page is the model.
//!
//! # The model
//!
//! The paper's tractive balance is a = (F_o − ΣR) / (m δ) with F_o = T_e i_m i_0 η / r_d.
//! It comes out of three bodies joined by friction contacts (details in [`physics`]):
//! - the engine (ω_e, inertia `J_e`): the driven Engine has none, so the Driveline
//!   integrates the engine speed;
//! - the driven wheels with the gearbox output (ω_w, 2 `J_w`);
//! - the body (v, m plus the non-driven wheels' rotation).
//!
//! Locked in gear this is exactly the paper's equation, with the rotating-mass coefficient
//! from the inertias, δ = 1 + (4 J_w + η J_e (i_m i_0)²) / (m r_d²). It follows from the
//! gearbox passing η of the power that enters it. With G = i_m i_0 and a = r_d α_w, the
//! clutch passes what the engine's inertia leaves, T_c = T_e − J_e G α_w. The gearbox
//! delivers η G T_c to the driven wheels, which push the body with F = (η G T_c − 2 J_w
//! α_w) / r_d. The body with its two rolling wheels gives F − ΣR = (m + 2 J_w / r_d²) a.
//! Together, (m + (4 J_w + η J_e G²) / r_d²) a = η G T_e / r_d − ΣR = F_o − ΣR.
//!
//! The same form, η on the engine's term, is thecartech.com's "equivalent mass of rotating
//! parts" in its car performance formulas: m_eq = I_w / r_w² + η_t I_e (i_f i_g / r_w)². (As
//! quoted on physicsforums.com, "Equivalent mass of rotating parts", read 2026-12-15.)
//! Forms without η on that term take the loss on T_e alone. They pass more than η of the
//! clutch's power while the engine accelerates, and would make δ larger by (1 − η) J_e G² /
//! (m r_d²), 0.035 in 1st. The Florida set gives 1.35 in 1st and 1.06 in 5th. Wong's
//! empirical 1.04 + 0.0025 (i_m i_0)² gives 1.58 and 1.07 (*Theory of Ground Vehicles*, 2nd
//! ed., p. 211, as quoted by hpwizard.com). A unit test measures δ from the simulated
//! response of the acceleration to the torque in each gear. The output `delta` reports it
//! for the engaged gear.
//!
//! - **Resistances**: rolling f m g cosθ with f = `f_0` + `f_v` v / (160 km/h). The speed
//!   term is off by default, as the paper's constant f_o; Wong's car-tyre relation f_r =
//!   0.01 (1 + V / 160 km/h) has `f_v` = 0.01. Aerodynamic ½ ρ C_d A v², grade m g sinθ (θ
//!   = atan `grade`), brake `brake` φ m g cosθ at the road. The vehicle drives forwards
//!   only. At standstill it is held against any backward push (think of the handbrake), and
//!   against a forward one up to f_0 m g cosθ plus the brake force.
//! - **Tyres** (the paper's "model of pneumatic tyres"): the driven wheels roll without
//!   slip while their force stays within φ N. N = `axle_load` m g cosθ ∓
//!   (`h_cg`/`wheelbase`)(F − F_g) is the driven axle's load with Wong's load transfer (−
//!   front drive). F is the tyre force, F_g the rolling resistance and brake at the ground;
//!   drag is taken at the centre of gravity. On a level road F = φ N is then Wong's maximum
//!   tractive effort φ m g (ψ + f h/L) / (1 + φ h/L). Beyond the limit the wheels spin,
//!   with μ(s) = φ − (φ − φ_s)|s| falling linearly from `phi` at incipient slip to `phi_s`
//!   at full spin. So too much torque spins the wheels instead of accelerating the car
//!   (`wheel_slip` > 0). This curve is the model's own simplification, not a measured one.
//!   Measured μ–slip curves rise through some per cent of micro-slip to their peak at about
//!   10–20 % slip, and fall from there to the sliding value at 100 %. It keeps their two
//!   numbers, the peak φ and the sliding φ_s, but puts the peak at zero slip and joins them
//!   by a straight line. Below the peak it is rigid: `wheel_slip` = 0 while the tyres grip.
//!   Whether a wheel spins is decided as with any curve that peaks at φ (the drive force
//!   against φ N). A spinning wheel transmits a little less than a real tyre near its peak
//!   would (μ loses (φ − φ_s) s). It regrips only when its slip speed returns to zero, i.e.
//!   when the drive force falls below the grip. The Florida's drive force in 1st stays
//!   above φ N at φ = 0.75. So with any such curve the full-throttle launch spins through
//!   1st, and again while the clutch grabs 2nd. The flat curve (`phi_s` = `phi`), the most
//!   any curve peaking at φ can give, bounds what the falling branch costs (the florida e2e
//!   test prints it; `fmu/driveline/README.md`).
//! - **Clutch**: torque capacity `clutch` × `T_clutch` (static = sliding), locked or
//!   slipping. It locks when the slip speed reaches zero and the locked torque is within
//!   the capacity. It slips when the torque it must carry exceeds the capacity by more than
//!   1e-9 of it. The friction torque is continuous at both, so it cannot chatter; the
//!   energy it dissipates is the output `clutch_energy`. Every mode change is located in
//!   time by root finding. With the clutch open (or in neutral) the engine speed follows
//!   `J_e` under the engine torque.
//! - **Gearbox**: ratios `i_1` … `i_5` (0 = absent, without gaps, decreasing), final drive
//!   `i_0`. The efficiency `eta` applies in the direction the power flows (η forward, 1/η
//!   on the overrun), so the gearbox never creates energy. A step gear change takes
//!   `t_shift`, with the gearbox in neutral meanwhile (no torque passes: `shifting`). The
//!   engine, declutched, follows its inertia under the torque the Engine gives. At full
//!   throttle it runs up to the Engine's governor, as a driver who keeps his foot down. The
//!   new gear engages through the clutch, which slips until the speeds match. The CVT
//!   (`i_cvt_min` … `i_cvt_max`) changes its ratio continuously and engages at once. It has
//!   the step gearbox's `eta`, since the paper's balance has one η; that favours laws (c)
//!   and (d). A push-belt CVT passes about 88 %, so about 0.86 with the final drive: set
//!   `eta` for it. The e2e test shows law (d) still ahead of (a) at 0.86.
//!
//! # Shift laws (paper Fig. 14), `shift_law`
//!
//! 0. the `gear` input (0 neutral, 1–5);
//! 1. (a) the maker's shift speeds: up from gear k at the vehicle speed `v_12`, `v_23`, ….
//!    Down below the speed at which the lower gear would turn the engine as fast as the
//!    upshift into k left it (v_(k−1)k · i_k / i_(k−1): a hysteresis that cannot hunt);
//! 2. (b) the step gearbox shifting at P_emax or at T_emax. By default (`b_at_n_T` false)
//!    it works between them. It shifts up when the engine (at the vehicle speed, G v / r_d)
//!    reaches n_P. It shifts down when the engine falls below n_T and the vehicle below the
//!    hysteresis speed of (a). With `b_at_n_T` it shifts up when the engine reaches n_T,
//!    and down at the hysteresis speed;
//! 3. (c) the CVT holding the engine at n_T (T_emax);
//! 4. (d) the CVT holding it at n_P (P_emax).
//!
//! The laws act on the vehicle speed, so spinning wheels do not shift. For laws 1–4
//! the `gear` input is the lever: 0 neutral, anything else drive. The target speeds
//! n_T and n_P are inputs: connect the Engine's `n_T` and `n_Pmax`, so that they are
//! the engine's own, not copies. Holding a CVT target the engine speed is constant,
//! and its inertia drops out of the balance (the term J_e d(ω_e)/dt vanishes).
//!
//! # Co-simulation
//!
//! Every output is computed from the state at the end of the last step (`a`, the tyre and
//! clutch forces, the ratio and δ with that step's inputs). No output depends directly on
//! an input (`dependencies=""` in the model description). In particular `engine_speed` is a
//! state, and the Engine's torque depends on its `speed` directly. So the pair Engine +
//! Driveline has no loop of direct feedthrough: the runner's Gauss–Seidel steps the
//! Driveline first, then the Engine with the new speed. The Driveline steps with the torque
//! of the last communication point, held over the step. That is first order in the
//! communication step, as the e2e test
//! `the_launch_is_first_order_in_the_communication_step` measures (the figure is in
//! `fmu/driveline/README.md`). `scenarios/florida.json` is that system; `runner system
//! scenarios/florida.json` runs it.
//!
//! Inside a step the equations are integrated by RK4 in steps of at most `h_max`. The steps
//! split at every located mode change, shift trigger and CVT ratio limit. So the result
//! does not depend on the communication step beyond the torque's hold.
//!
//! # Parameters and limits
//!
//! The defaults are the Zastava Florida 1.4 l of [`florida`], the one place where its
//! values and their sources are kept; `runner info target/fmu/Driveline.fmu` lists them.
//! Refused with a message naming the variable:
//! - a value outside its range (m, r_d, η ∈ (0, 1], φ > 0, …);
//! - gaps or a rising order in i_1 … i_5, a gear input that selects an absent gear or is
//!   negative, an empty CVT range;
//! - φ_s > φ, φ h_cg / L ≥ 1, law (a)'s shift speeds out of order, n_T ≥ n_P for law (b);
//! - an engine speed above `n_e_max` at the start (`n_e0`, or a flying start's i_m i_0 v_0
//!   / r_d with the clutch locked);
//! - a step that would take more RK4 substeps of `h_max` than the kit allows.
//!
//! `grade`, `phi` and `phi_s` are tunable (road profile and surface may change during a
//! run).
//!
//! Not modelled: engine drag (the torque input is ≥ 0), reverse, shaft compliance,
//! wheel lock in braking.

pub mod florida;
pub mod physics;

use fmu_export::{
    table_struct, variables, Env, FromValue, Model, ModelError, ModelInfo, Sourced, Values,
    Variable, ALL_INPUTS_AND_PARAMETERS,
};
use physics::{Contact, ShiftLaw, State, Vehicle};

use florida as fl;

/// A gear ratio parameter i_k (0 = absent).
const fn gear(name: &'static str, value: Sourced) -> Variable {
    Variable::real(name, "1")
        .parameter_from(value)
        .range(0.0, 20.0)
        .describe("Gearbox ratio of this gear (engine speed / gearbox output speed); 0 = the gear is absent")
}

/// A shift speed of law (a).
const fn shift_speed(name: &'static str, value: Sourced) -> Variable {
    Variable::real(name, "m/s")
        .parameter_from(value)
        .range(0.0, 100.0)
        .describe("Shift law 1 (paper Fig. 14 a): vehicle speed v at which this upshift happens")
}

variables! {
    pub static VARIABLES;
    ENGINE_TORQUE = Variable::real("engine_torque", "N.m").input(80.0).range(0.0, 10000.0)
        .describe("Engine torque T_e (from the Engine's torque); held over each communication step");
    CLUTCH = Variable::real("clutch", "1").input(1.0).range(0.0, 1.0)
        .describe("Clutch engagement: 0 open, 1 fully engaged; the torque capacity is clutch * T_clutch");
    GEAR = Variable::integer("gear").input(4.0).range(0.0, 5.0)
        .describe("Gear lever: 0 neutral; with shift_law = 0 the gear 1-5, otherwise any value >= 1 selects drive");
    BRAKE = Variable::real("brake", "1").input(0.0).range(0.0, 1.0)
        .describe("Brake pedal: braking force brake * phi * m g cos(theta) at the road, 1 = the adhesion limit");
    N_T_IN = Variable::real("n_T", "rpm").input(3000.0).range(100.0, 30000.0)
        .describe("Engine speed of maximum torque (connect the Engine's n_T): target of shift laws 2 and 3");
    N_P_IN = Variable::real("n_P", "rpm").input(6000.0).range(100.0, 30000.0)
        .describe("Engine speed of maximum power (connect the Engine's n_Pmax): target of shift laws 2 and 4");
    M = Variable::real("m", "kg").parameter_from(fl::M).range(50.0, 60000.0)
        .describe("Vehicle mass m (with driver and load)");
    R_D = Variable::real("r_d", "m").parameter_from(fl::R_D).range(0.1, 1.0)
        .describe("Rolling radius r_d of the tyres");
    I_0 = Variable::real("i_0", "1").parameter_from(fl::I_0).range(1.0, 15.0)
        .describe("Final drive ratio i_0");
    I_1 = gear("i_1", fl::I_1);
    I_2 = gear("i_2", fl::I_2);
    I_3 = gear("i_3", fl::I_3);
    I_4 = gear("i_4", fl::I_4);
    I_5 = gear("i_5", fl::I_5);
    ETA = Variable::real("eta", "1").parameter_from(fl::ETA).range_above(0.0, 1.0)
        .describe("Transmission efficiency eta (gearbox and final drive), applied in the direction the power flows")
        ;
    F_0 = Variable::real("f_0", "1").parameter_from(fl::F_0).range(0.0, 0.5)
        .describe("Rolling resistance coefficient f_0");
    F_V = Variable::real("f_v", "1").parameter_from(fl::F_V).range(0.0, 0.1)
        .describe("Speed term of the rolling resistance: f = f_0 + f_v v / (160 km/h); Wong's passenger-car tyres have 0.01; 0 = none (f = f_0, the paper's)")
        ;
    C_D = Variable::real("C_d", "1").parameter_from(fl::C_D).range(0.0, 2.0)
        .describe("Aerodynamic drag coefficient C_d");
    AREA = Variable::real("A", "m2").parameter_from(fl::A).range(0.1, 20.0)
        .describe("Frontal area A");
    RHO = Variable::real("rho", "kg/m3").parameter_from(fl::RHO).range(0.5, 1.5)
        .describe("Air density rho");
    PHI = Variable::real("phi", "1").tunable_from(fl::PHI).range_above(0.0, 1.5)
        .describe("Coefficient of adhesion phi: peak tyre force / wheel load (tunable: the road surface may change)")
        ;
    PHI_S = Variable::real("phi_s", "1").tunable_from(fl::PHI_S).range_above(0.0, 1.5)
        .describe("Sliding adhesion phi_s at full wheel spin (slip 1); mu falls linearly from phi at zero slip to it, the model's simplified tyre curve (tunable)")
        ;
    GRADE = Variable::real("grade", "1").tunable_from(fl::GRADE).range(-0.3, 0.3)
        .describe("Road gradient tan(theta), positive uphill (0.05 = 5 %; tunable: the road profile may change)")
        ;
    V_0 = Variable::real("v_0", "m/s").parameter_from(fl::V_0).range(0.0, 100.0)
        .describe("Initial vehicle speed v_0 (a flying start when > 0)");
    SHIFT_LAW = Variable::integer("shift_law").parameter_from(fl::SHIFT_LAW).range(0.0, 4.0)
        .describe("Gearbox law (paper Fig. 14): 0 the gear input; 1 (a) maker's shift speeds; 2 (b) step shifts at n_P (up at n_P, down below n_T) or, with b_at_n_T, up at n_T; 3 (c) CVT holding n_T; 4 (d) CVT holding n_P")
        ;
    J_E = Variable::real("J_e", "kg.m2").parameter_from(fl::J_E).range(0.01, 10.0)
        .describe("Inertia of the engine's crank, flywheel and clutch: the Driveline integrates the engine speed with it (the driven Engine, bench = false, has no inertia; the Engine's own J_e is its bench's, with the brake rotor, and has no effect when driven)");
    J_W = Variable::real("J_w", "kg.m2").parameter_from(fl::J_W).range(0.01, 50.0)
        .describe("Inertia of one wheel (tyre, rim, hub, brake); the vehicle has four");
    WHEELBASE = Variable::real("wheelbase", "m").parameter_from(fl::WHEELBASE).range(1.0, 10.0)
        .describe("Wheelbase L, for the load transfer");
    H_CG = Variable::real("h_cg", "m").parameter_from(fl::H_CG).range(0.0, 3.0)
        .describe("Height of the centre of gravity, for the load transfer (0 = none)");
    AXLE_LOAD = Variable::real("axle_load", "1").parameter_from(fl::AXLE_LOAD).range_above(0.0, 1.0)
        .describe("Static share psi of the weight on the driven axle");
    FRONT_DRIVE = Variable::boolean("front_drive").parameter_from(fl::FRONT_DRIVE)
        .describe("true: front-wheel drive (traction unloads the driven axle); false: rear-wheel drive")
        ;
    T_CLUTCH = Variable::real("T_clutch", "N.m").parameter_from(fl::T_CLUTCH).range(1.0, 20000.0)
        .describe("Clutch torque capacity at full engagement (static = sliding)");
    T_SHIFT = Variable::real("t_shift", "s").parameter_from(fl::T_SHIFT).range(0.0, 5.0)
        .describe("Duration of a step gear change: no torque passes the gearbox meanwhile (0 = instantaneous)")
        ;
    I_CVT_MIN = Variable::real("i_cvt_min", "1").parameter_from(fl::I_CVT_MIN).range(0.1, 20.0)
        .describe("Smallest CVT ratio (shift laws 3 and 4)");
    I_CVT_MAX = Variable::real("i_cvt_max", "1").parameter_from(fl::I_CVT_MAX).range(0.1, 20.0)
        .describe("Largest CVT ratio (shift laws 3 and 4)");
    B_AT_N_T = Variable::boolean("b_at_n_T").parameter_from(fl::B_AT_N_T)
        .describe("Shift law 2 (b): true shifts up when the engine reaches n_T (T_emax), false when it reaches n_P (P_emax) and down below n_T")
        ;
    V_12 = shift_speed("v_12", fl::V_12);
    V_23 = shift_speed("v_23", fl::V_23);
    V_34 = shift_speed("v_34", fl::V_34);
    V_45 = shift_speed("v_45", fl::V_45);
    N_E0 = Variable::real("n_e0", "rpm").parameter_from(fl::N_E0).range(0.0, 19000.0)
        .describe("Initial engine speed when the clutch does not start locked (standstill, neutral or clutch open); at most n_e_max")
        ;
    N_E_MAX = Variable::real("n_e_max", "rpm").parameter_from(fl::N_E_MAX).range(1000.0, 19000.0)
        .describe("Highest engine speed a start may impose: n_e0, or a flying start's i_m i_0 v_0 / r_d with the clutch locked, above it is refused (the range ends below the Engine's speed input limit, 2000 rad/s = 19099 rpm)")
        ;
    H_MAX = Variable::real("h_max", "s").parameter(1e-3).range(1e-6, 0.1)
        .describe("Largest internal RK4 step (independent of the communication step; mode changes are located exactly)")
        .source("typical value: RK4's error per step is about (lambda h)^5 / 120 at a rate lambda. The fastest rate is a spinning tyre running away on its falling branch, lambda = r_d^2 N (phi - phi_s) v / (J (r_d omega_w)^2), unbounded as a wheel breaks away at low speed (about 350 1/s at 0.1 m/s with the clutch open, 35 1/s at 1 m/s); 1 ms keeps lambda h <= 0.35 above 0.1 m/s, and a breakaway at 0.014 m/s (ice) stays within 1e-4 of a 10 us run (unit test); the other rates of the equations (a slipping clutch synchronising, about 10 1/s) are far lower");
    ENGINE_SPEED = Variable::real("engine_speed", "rad/s").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Engine speed omega_e (connect to the Engine's speed); a state, no direct dependence on the torque input");
    S = Variable::real("s", "m").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Distance travelled S");
    V = Variable::real("v", "m/s").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Vehicle speed v");
    A = Variable::real("a", "m/s2").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Vehicle acceleration a at the end of the last step (with that step's inputs)");
    GEAR_RATIO = Variable::real("gear_ratio", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Engaged gearbox ratio i_m (the CVT's current ratio; 0 in neutral or during a shift)");
    GEAR_ENGAGED = Variable::integer("gear_engaged").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Engaged gear: 0 neutral or shifting, 1-5 the step gear, 1 the CVT in drive");
    WHEEL_SLIP = Variable::real("wheel_slip", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Driven-wheel slip (r omega_w - v) / max(r omega_w, v): 0 while the tyres grip, > 0 spinning, < 0 skidding");
    WHEEL_SPEED = Variable::real("wheel_speed", "rad/s").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Angular speed omega_w of the driven wheels");
    TRACTION_FORCE = Variable::real("traction_force", "N").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Longitudinal tyre force of the driven wheels on the road at the end of the last step");
    CLUTCH_TORQUE = Variable::real("clutch_torque", "N.m").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Torque through the clutch at the end of the last step (positive: the engine drives)");
    CLUTCH_ENERGY = Variable::real("clutch_energy", "J").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Energy dissipated by clutch slip since the start [J = N.m]");
    DELTA = Variable::real("delta", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Rotating-mass coefficient delta = 1 + (4 J_w + eta J_e (i_m i_0)^2) / (m r_d^2) of the locked driveline");
    SHIFTING = Variable::boolean("shifting").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("A gear change is in progress (no torque passes the gearbox)");
    CLUTCH_LOCKED = Variable::boolean("clutch_locked").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("The clutch is engaged without slip (false in neutral and during a shift)");
}

table_struct! {
    /// The parameters, in SI units except `n_e0` and `n_e_max` (rpm). Ranges are the
    /// variable table's.
    #[derive(Debug, Clone, PartialEq)]
    pub struct Params try from VARIABLES {
        pub m: f64 = M,
        pub r_d: f64 = R_D,
        pub i_0: f64 = I_0,
        /// i_1 … i_5; 0 = the gear is absent.
        pub gears: [f64; 5] = [I_1, I_2, I_3, I_4, I_5],
        pub eta: f64 = ETA,
        pub f_0: f64 = F_0,
        /// Speed term of the rolling resistance, f = f_0 + f_v v / (160 km/h).
        pub f_v: f64 = F_V,
        pub c_d: f64 = C_D,
        pub area: f64 = AREA,
        pub rho: f64 = RHO,
        pub phi: f64 = PHI,
        pub phi_s: f64 = PHI_S,
        /// Road gradient tan θ (positive uphill).
        pub grade: f64 = GRADE,
        pub v_0: f64 = V_0,
        pub shift_law: ShiftLaw = SHIFT_LAW,
        pub j_e: f64 = J_E,
        /// One wheel.
        pub j_w: f64 = J_W,
        pub wheelbase: f64 = WHEELBASE,
        pub h_cg: f64 = H_CG,
        /// Static share of the weight on the driven axle.
        pub axle_load: f64 = AXLE_LOAD,
        pub front_drive: bool = FRONT_DRIVE,
        /// Clutch torque capacity at full engagement.
        pub t_clutch: f64 = T_CLUTCH,
        pub t_shift: f64 = T_SHIFT,
        pub i_cvt_min: f64 = I_CVT_MIN,
        pub i_cvt_max: f64 = I_CVT_MAX,
        /// Law (b) shifts up at n_T instead of n_P.
        pub b_at_n_t: bool = B_AT_N_T,
        /// Law (a)'s upshift speeds v_12, v_23, v_34, v_45.
        pub v_shift: [f64; 4] = [V_12, V_23, V_34, V_45],
        /// Initial engine speed (rpm) when the clutch does not start locked.
        pub n_e0: f64 = N_E0,
        /// The highest engine speed (rpm) a start may impose.
        pub n_e_max: f64 = N_E_MAX,
        pub h_max: f64 = H_MAX,
    }
}

table_struct! {
    /// The inputs, held over a communication step.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Inputs from VARIABLES {
        pub torque: f64 = ENGINE_TORQUE,
        pub clutch: f64 = CLUTCH,
        pub gear: i32 = GEAR,
        pub brake: f64 = BRAKE,
        /// Engine speeds of maximum torque and power (rpm), from the engine.
        pub n_t: f64 = N_T_IN,
        pub n_p: f64 = N_P_IN,
    }
}

/// `shift_law` codes the laws 0-4.
impl FromValue for ShiftLaw {
    fn from_value(x: f64) -> Option<ShiftLaw> {
        ShiftLaw::from_index(x as i32)
    }
}

/// The Driveline FMU: the vehicle of [`physics`], built from the parameters.
#[derive(Debug, Clone)]
pub struct Driveline {
    vehicle: Vehicle,
}

impl Model for Driveline {
    const INFO: ModelInfo = fmu_export::model_info! {
        identifier: "Driveline",
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 0.01,
    };
    const VARIABLES: &'static [Variable] = VARIABLES;
    type State = State;

    fn new(v: &Values, _: &Env) -> Result<Self, ModelError> {
        Ok(Driveline {
            vehicle: Vehicle::new(Params::read(v)?)?,
        })
    }

    fn initialize(&self, v: &mut Values, _time: f64) -> Result<State, ModelError> {
        Ok(self.vehicle.initial(&Inputs::read(v))?)
    }

    fn outputs(&self, st: &State, v: &mut Values, _time: f64) {
        v[ENGINE_SPEED] = st.omega_e();
        v[S] = st.y[physics::y::S];
        v[V] = st.v();
        v[A] = st.a;
        v[GEAR_RATIO] = st.gear_ratio;
        v.set(GEAR_ENGAGED, st.gear_engaged());
        v[WHEEL_SLIP] = self.vehicle.wheel_slip(st);
        v[WHEEL_SPEED] = st.omega_w();
        v[TRACTION_FORCE] = st.traction;
        v[CLUTCH_TORQUE] = st.clutch_torque;
        v[CLUTCH_ENERGY] = st.y[physics::y::W_CLUTCH];
        v[DELTA] = st.delta;
        v.set(SHIFTING, st.shift.is_some());
        let locked = st.clutch == Contact::Locked && st.drive != physics::Drive::Neutral;
        v.set(CLUTCH_LOCKED, locked);
    }

    fn step(&self, st: &mut State, v: &mut Values, _time: f64, h: f64) -> Result<(), ModelError> {
        Ok(self.vehicle.advance(st, &Inputs::read(v), h)?)
    }
}

fmu_export::export_fmu!(Driveline);

#[cfg(test)]
#[path = "physics_tests.rs"]
mod physics_tests;

#[cfg(test)]
mod kit_tests {
    use super::*;
    use fmu_export::Direct;

    #[test]
    fn fmu_states_restore_and_deserialise_to_the_same_run() {
        // A launch with law (a): saved at 3 s (wheels spinning, clutch slipping),
        // run to 6 s; restored, and deserialised, the same 3 s give the same bits.
        let changes = [
            (V_0, 0.0),
            (SHIFT_LAW, 1.0),
            (GEAR, 1.0),
            (CLUTCH, 0.5),
            (ENGINE_TORQUE, 100.0),
        ];
        let mut d = Direct::<Driveline>::new(&changes).unwrap();
        for _ in 0..300 {
            d.step(0.01).unwrap();
        }
        let saved = d.save();
        let bytes = d.serialize().unwrap();
        let run = |d: &mut Direct<Driveline>| {
            for _ in 0..300 {
                d.step(0.01).unwrap();
            }
            (d[V], d[ENGINE_SPEED], d[CLUTCH_ENERGY], d[GEAR_ENGAGED])
        };
        let first = run(&mut d);
        d.restore(&saved).unwrap();
        assert_eq!(run(&mut d), first);
        d.restore_serialized(&bytes).unwrap();
        assert_eq!(run(&mut d), first);
        assert!(first.3 >= 2.0, "shifted up meanwhile");
    }

    #[test]
    fn a_tunable_grade_takes_effect_at_the_next_step() {
        // Locked in 4th: setting a 5 % grade between steps lowers the acceleration by
        // m g (sin - f_0 (1 - cos)) / (m delta), the balance's grade term, at once.
        let mut d = Direct::<Driveline>::new(&[]).unwrap();
        d.step(0.01).unwrap();
        let (a0, delta) = (d[A], d[DELTA]);
        d.set(GRADE, 0.05).unwrap();
        d.step(0.01).unwrap();
        let m = florida::M.value;
        let th = f64::atan(0.05);
        let drop =
            m * fmu_export::G0 * (th.sin() - florida::F_0.value * (1.0 - th.cos())) / (m * delta);
        // The speed changes a little over the step (aero): 1e-3 m/s2 covers it.
        assert!(
            (a0 - d[A] - drop).abs() < 1e-3,
            "a {a0} -> {}, expected a drop of {drop}",
            d[A]
        );
        // Refused with the variable's name, and the run goes on.
        let e = d.set(GRADE, 0.5).unwrap_err().to_string();
        assert!(e.contains("grade = 0.5 is out of range"), "{e}");
        d.step(0.01).unwrap();
    }
}
