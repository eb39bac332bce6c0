//! The LateralDynamics FMU: paper 2 (Janković et al., "Vehicle steering control",
//! MVM 36(1), 2010) on the export kit.
//!
//! Its inputs, outputs and where it is checked are in `fmu/lateral/README.md`.
//!
//! - [`vehicle`]: the linear single-track model at constant forward speed in
//!   path-error coordinates, state [y, ẏ, ε, ε̇] (Rajamani, *Vehicle Dynamics and
//!   Control*, eq. 2.45), input the front-wheel angle δ = β / i_s.
//! - [`riccati`]: the optimal controller's algebraic Riccati equation (matrix sign
//!   function + Newton defect correction) and differential one (paper eq. 17).
//! - [`control`]: the steering loop of paper Fig. 2 — driver (eq. 8, with its delay as
//!   a true transport delay), LQR, both — and the driver's critical delay.
//! - [`sim`]: exact stepping (matrix exponential of the loop and its inputs) with the
//!   delay line in the kit-kept [`sim::State`].
//!
//! `controller`: 0 fixed steering wheel, 1 driver, 2 LQR, 3 driver + LQR. The
//! steering-wheel angle applied is `β = steer + disturbances + β_driver + i_s δ_LQR`
//! with `δ_LQR = −K (x − [y_ref, 0, 0, 0])`: a step of `y_ref` is a lane change.
//! `latdev` is the lateral position y from the straight reference line (the
//! deviation from the path when y_ref = 0); `path_error` is y − y_ref.

pub mod control;
pub mod riccati;
pub mod sim;
pub mod vehicle;

use control::Driver;
use fmu_export::{
    table_struct, variables, Env, Initially, Model, ModelError, ModelInfo, Values, Var, Variable,
    ALL_INPUTS_AND_PARAMETERS,
};
use sim::{Config, ConfigError, Controller, Disturbances, Dynamics, State, Weights};
use vehicle::Vehicle;

const RAJAMANI: &str = "Rajamani, Vehicle Dynamics and Control, 2nd ed. (Springer 2012), ch. 3 (steering control for automated lane keeping): the passenger sedan of its simulation examples";

/// The largest Q_i/R and S_i/R (see R's description).
const MAX_WEIGHT_RATIO: f64 = 1e6;

/// Every output whose value follows the inputs directly.
const FEEDTHROUGH: &[Var] = &[STEER, Y_REF, Y_REF_RATE, V_X_IN];

const SEDAN: Vehicle = Vehicle::RAJAMANI_SEDAN;
const DRIVER: Driver = Driver::TYPICAL;
const WEIGHTS: Weights = Weights::BRYSON;

/// Bryson's rule, Q_i = 1 / (largest acceptable x_i)², R = 1 / (largest acceptable δ)².
const BRYSON: &str = "typical value: Bryson's rule, Q_i = 1/x_i,max^2 and R = 1/delta_max^2, with y_max = 1 m (the paper's disturbance), ydot_max = 2 m/s, eps_max = 0.2 rad, epsdot_max = 0.5 rad/s, delta_max = 0.034 rad (the front-wheel angle of a 4 m/s2 steady turn at 20 m/s, delta = a_y (L + K_us V^2)/V^2: the lateral acceleration a linear tyre model holds to)";

variables! {
    pub static VARIABLES;
    M = Variable::real("m", "kg").parameter(SEDAN.m).range(100.0, 50000.0)
        .describe("Vehicle mass")
        .source(RAJAMANI);
    I_Z = Variable::real("I_z", "kg.m2").parameter(SEDAN.i_z).range(10.0, 1e6)
        .describe("Yaw moment of inertia about the centre of gravity")
        .source(RAJAMANI);
    L_F = Variable::real("l_f", "m").parameter(SEDAN.l_f).range_above(0.0, 10.0)
        .describe("Distance from the centre of gravity to the front axle")
        .source(RAJAMANI);
    L_R = Variable::real("l_r", "m").parameter(SEDAN.l_r).range_above(0.0, 10.0)
        .describe("Distance from the centre of gravity to the rear axle")
        .source(RAJAMANI);
    C_F = Variable::real("C_f", "N/rad").parameter(SEDAN.c_f).range_above(0.0, 1e7)
        .describe("Cornering stiffness of ONE front tyre (Rajamani's C_alpha_f; the axle has 2 C_f)")
        .source(RAJAMANI);
    C_R = Variable::real("C_r", "N/rad").parameter(SEDAN.c_r).range_above(0.0, 1e7)
        .describe("Cornering stiffness of ONE rear tyre (Rajamani's C_alpha_r; the axle has 2 C_r)")
        .source(RAJAMANI);
    V_X = Variable::real("V_x", "m/s").parameter(20.0).range(vehicle::V_CUTOFF, sim::V_MAX)
        .describe("Forward speed, constant (unless use_V_x_in). At least 1 m/s: the slip angles of the linear tyre grow like 1/V_x, and below walking pace the linear model means nothing")
        .source("paper 2, Figs. 4-7 and 10-25 (20 m/s)");
    USE_V_X_IN = Variable::boolean("use_V_x_in").parameter(0.0)
        .describe("true: the forward speed is the input V_x_in (e.g. from the Driveline's v), and the LQR gain follows it; false: the constant V_x. A parameter because FMI gives an FMU no way to see whether an input is connected, and a sentinel value would collide with standstill, a real speed")
        .source("issue 14, item 1 (speed-varying lateral dynamics); false by default, as paper 2 runs at constant speed");
    I_S = Variable::real("i_s", "1").parameter(16.0).range(1.0, 50.0)
        .describe("Steering ratio: steering-wheel angle beta over front-wheel angle delta")
        .source("typical value: passenger-car overall steering ratios lie between about 14 and 20");
    Y_0 = Variable::real("y_0", "m").parameter(1.0).range(-100.0, 100.0)
        .describe("Initial lateral deviation (disturbance at the start time)")
        .source("paper 2, Figs. 14-19 (1 m, the default experiment)");
    VY_0 = Variable::real("vy_0", "m/s").parameter(0.0).range(-50.0, 50.0)
        .describe("Initial lateral velocity (disturbance at the start time)")
        .source("paper 2, Figs. 4-7 and 20-25 (5 m/s), Figs. 8-9 (3 m/s, at the 5 m/s forward speed of the Fig. 8 caption; the text says 10 km/h)");
    CONTROLLER = Variable::integer("controller").parameter(2.0).range(0.0, 3.0)
        .describe("Who steers: 0 nobody (fixed steering wheel), 1 driver, 2 optimal controller (LQR), 3 driver + LQR")
        .source("paper 2, Fig. 2 (the three variants); 2 for the default experiment, Figs. 14-19");
    Q_1 = Variable::real("Q_1", "1/m2").parameter(WEIGHTS.q[0]).range(0.0, 1e12)
        .describe("LQR weight on the lateral deviation y (must be > 0 when the LQR steers: y is an undamped mode)")
        .source(BRYSON);
    Q_2 = Variable::real("Q_2", "s2/m2").parameter(WEIGHTS.q[1]).range(0.0, 1e12)
        .describe("LQR weight on the lateral velocity ydot")
        .source(BRYSON);
    Q_3 = Variable::real("Q_3", "1/rad2").parameter(WEIGHTS.q[2]).range(0.0, 1e12)
        .describe("LQR weight on the heading deviation eps")
        .source(BRYSON);
    Q_4 = Variable::real("Q_4", "s2/rad2").parameter(WEIGHTS.q[3]).range(0.0, 1e12)
        .describe("LQR weight on the yaw rate epsdot")
        .source(BRYSON);
    R = Variable::real("R", "1/rad2").parameter(WEIGHTS.r).range_above(0.0, 1e12)
        .describe("LQR weight on the front-wheel angle delta; each Q_i/R and S_i/R at most 1e6 (gains up to 1000 rad/m: 1 mm of error for 1 rad of wheel angle, past any steering system)")
        .source(BRYSON);
    FINITE_HORIZON = Variable::boolean("finite_horizon").parameter(0.0)
        .describe("false: the steady gain of the algebraic Riccati equation; true: the time-varying gain of eq. 17 for the horizon ending at t_f")
        .source("paper 2, eqs. 11-18; steady by default, as the paper's results use");
    T_F = Variable::real("t_f", "s").parameter(10.0).range(-1e9, 1e9)
        .describe("End of the finite horizon, P(t_f) = S (used when finite_horizon; must be after the start time); the FMU ends at t_f (fmi2Terminated)")
        .source("typical value: the length of the default experiment");
    S_1 = Variable::real("S_1", "1/m2").parameter(0.0).range(0.0, 1e12)
        .describe("Terminal weight on y, P(t_f) = diag(S_1..S_4)")
        .source("typical value: no terminal weight (the paper gives none)");
    S_2 = Variable::real("S_2", "s2/m2").parameter(0.0).range(0.0, 1e12)
        .describe("Terminal weight on ydot")
        .source("typical value: no terminal weight (the paper gives none)");
    S_3 = Variable::real("S_3", "1/rad2").parameter(0.0).range(0.0, 1e12)
        .describe("Terminal weight on eps")
        .source("typical value: no terminal weight (the paper gives none)");
    S_4 = Variable::real("S_4", "s2/rad2").parameter(0.0).range(0.0, 1e12)
        .describe("Terminal weight on epsdot")
        .source("typical value: no terminal weight (the paper gives none)");
    TAU = Variable::real("tau", "s").parameter(DRIVER.tau).range(0.0, 2.0)
        .describe("Driver's transport delay on the perceived error (a true delay line, not a lag)")
        .source("typical value: reaction and processing delay of a compensatory steering task, 0.1-0.3 s (McRuer & Krendel, Mathematical Models of Human Pilot Behavior, AGARDograph 188, 1974); 0.12 s in a published lane-keeping driver set (Chinese Journal of Mechanical Engineering 33:39, 2020, doi 10.1186/s10033-020-00477-9, Table 1, after the simulator-identified cybernetic model of Mars et al., IFAC 2011)");
    T_N = Variable::real("T_N", "s").parameter(DRIVER.t_n).range(0.01, 1.0)
        .describe("Driver's neuromuscular lag")
        .source("typical value: about 0.1 s (McRuer & Krendel, Mathematical Models of Human Pilot Behavior, AGARDograph 188, 1974); 0.11 s in a published lane-keeping driver set (Chinese Journal of Mechanical Engineering 33:39, 2020, doi 10.1186/s10033-020-00477-9, Table 1, after the simulator-identified cybernetic model of Mars et al., IFAC 2011)");
    T_L = Variable::real("T_L", "s").parameter(DRIVER.t_l).range(0.0, 20.0)
        .describe("Driver's lead: he perceives dy + T_L d(ydot)")
        .source("typical value: the crossover model's lead equalisation for a K/s^2-like plant (McRuer & Krendel, AGARDograph 188), 1.5 s, between the about 1 s of a pure position-loop lead and the 2.4 s visual lead of a published lane-keeping driver set (Chinese Journal of Mechanical Engineering 33:39, 2020, doi 10.1186/s10033-020-00477-9, Table 1, after the simulator-identified cybernetic model of Mars et al., IFAC 2011). Consequence, not a reason: with K_D the loop crosses over at 1.23 rad/s with 42 deg phase margin before the delay, critical delay 0.596 s at 20 m/s");
    T_I = Variable::real("T_I", "s").parameter(DRIVER.t_i).range(0.01, 20.0)
        .describe("Driver's lag equalisation")
        .source("typical value: little lag equalisation, as the crossover model asks for a plant that already integrates twice (McRuer & Krendel, AGARDograph 188); 0.2 s in a published lane-keeping driver set (Chinese Journal of Mechanical Engineering 33:39, 2020, doi 10.1186/s10033-020-00477-9, Table 1, after the simulator-identified cybernetic model of Mars et al., IFAC 2011)");
    K_D = Variable::real("K_D", "rad/m").parameter(DRIVER.k_d).range(0.0, 100.0)
        .describe("Driver's gain: steering-wheel angle per metre of perceived error")
        .source("typical value: 0.1 rad (6 deg) of steering wheel per metre of perceived error, a gentle lane-keeping gain: with i_s = 16 a 1 m error asks 6 mrad at the wheels, about 0.7 m/s2 at 20 m/s, within the linear tyre range; no measured value in this model structure was found");
    SINE_AMPLITUDE = Variable::real("sine_amplitude", "rad").parameter(0.0).range(-10.0, 10.0)
        .describe("Sinusoidal steering-wheel disturbance: amplitude A of A sin(2 pi f t) (0: none)")
        .source("paper 2, Fig. 9 (0.1 rad); off by default");
    SINE_FREQUENCY = Variable::real("sine_frequency", "Hz").parameter(0.1).range(0.0, 100.0)
        .describe("Sinusoidal steering-wheel disturbance: frequency f in Hz")
        .source("paper 2, Fig. 9 (0.1 Hz)");
    IMPULSE_ANGLE = Variable::real("impulse_angle", "rad").parameter(0.0).range(-10.0, 10.0)
        .describe("Steering impulse: steering-wheel angle of a rectangular pulse (0: none)")
        .source("paper 2, Figs. 10-13 (impulse on the steering at 20 m/s; its size is not given); off by default");
    IMPULSE_TIME = Variable::real("impulse_time", "s").parameter(0.0).range(-1e9, 1e9)
        .describe("Steering impulse: start of the pulse")
        .source("typical value: at the start, as the paper's disturbances");
    IMPULSE_DURATION = Variable::real("impulse_duration", "s").parameter(0.1).range_above(0.0, 100.0)
        .describe("Steering impulse: length of the pulse")
        .source("typical value: a quick jab at the wheel lasts about 0.1 s");
    H_MAX = Variable::real("h_max", "s").parameter(1e-3).range(1e-5, 0.1)
        .describe("Largest internal step: the resolution of the driver's delay line (linear hold between samples) and the update interval of the finite-horizon gain")
        .source("typical value: 1 ms keeps the delay line's hold error near 1e-7 of the signal, far below any crossover period");
    STEER = Variable::real("steer", "rad").input(0.0).range(-20.0, 20.0)
        .describe("Steering-wheel angle from outside, added to the controller's");
    Y_REF = Variable::real("y_ref", "m").input(0.0).range(-1000.0, 1000.0)
        .describe("Lateral position of the desired path at the step's start (a step or ramp of it is a lane change)");
    Y_REF_RATE = Variable::real("y_ref_rate", "m/s").input(0.0).range(-100.0, 100.0)
        .describe("Rate of the desired path's lateral position: over a step the path is y_ref + y_ref_rate (t - t_step), and the LQR tracks [y_ref, y_ref_rate, y_ref_rate/V_x, 0], the driver perceives its rate (0: a path that moves only in steps)");
    V_X_IN = Variable::real("V_x_in", "m/s").input(20.0).range(0.0, sim::V_MAX)
        .describe("Forward speed when use_V_x_in (held over each step; below 1 m/s the slip angles' denominator stays at 1 m/s and the LQR gain at its 1 m/s value)");
    LATDEV = Variable::real("latdev", "m").output(&[], Initially::On(&[Y_0]))
        .describe("Lateral deviation y of the centre of gravity from the straight reference line");
    LATVEL = Variable::real("latvel", "m/s").output(&[V_X_IN], ALL_INPUTS_AND_PARAMETERS)
        .describe("Lateral velocity ydot = v_y + V_x eps (v_y the body-fixed lateral velocity)");
    LATAC = Variable::real("latac", "m/s2").output(FEEDTHROUGH, ALL_INPUTS_AND_PARAMETERS)
        .describe("Lateral acceleration ydotdot = dv_y/dt + V_x r, what the tyres carry (with a varying speed the path-frame ydotdot adds dV_x/dt eps, which a speed held over the step does not have)");
    YAWAN = Variable::real("yawan", "rad").output(&[], Initially::On(&[]))
        .describe("Heading (yaw angle) deviation eps from the path");
    YAWVEL = Variable::real("yawvel", "rad/s").output(&[], Initially::On(&[]))
        .describe("Yaw rate epsdot");
    YAWAC = Variable::real("yawac", "rad/s2").output(FEEDTHROUGH, ALL_INPUTS_AND_PARAMETERS)
        .describe("Yaw acceleration epsdotdot");
    DELTA = Variable::real("delta", "rad").output(FEEDTHROUGH, ALL_INPUTS_AND_PARAMETERS)
        .describe("Front-wheel angle applied, beta / i_s");
    BETA = Variable::real("beta", "rad").output(FEEDTHROUGH, ALL_INPUTS_AND_PARAMETERS)
        .describe("Steering-wheel angle applied: steer + disturbances + driver + i_s times the LQR's delta");
    BETA_DRIVER = Variable::real("beta_driver", "rad").output(&[], Initially::On(&[]))
        .describe("The driver's steering-wheel angle (0 unless controller is 1 or 3)");
    PATH_ERROR = Variable::real("path_error", "m").output(&[Y_REF], ALL_INPUTS_AND_PARAMETERS)
        .describe("Deviation from the desired path, y - y_ref");
    K_1 = Variable::real("K_1", "rad/m").output(&[V_X_IN], ALL_INPUTS_AND_PARAMETERS)
        .describe("LQR gain on y (delta = -K x, x = [y, ydot, eps, epsdot]); time-varying with finite_horizon; 0 when no stabilising gain exists");
    K_2 = Variable::real("K_2", "rad.s/m").output(&[V_X_IN], ALL_INPUTS_AND_PARAMETERS)
        .describe("LQR gain on ydot");
    K_3 = Variable::real("K_3", "1").output(&[V_X_IN], ALL_INPUTS_AND_PARAMETERS)
        .describe("LQR gain on eps");
    K_4 = Variable::real("K_4", "s").output(&[V_X_IN], ALL_INPUTS_AND_PARAMETERS)
        .describe("LQR gain on epsdot");
    P_CONVERGED = Variable::boolean("P_converged").output(&[V_X_IN], ALL_INPUTS_AND_PARAMETERS)
        .describe("The Riccati solution behind K is valid: the algebraic one solved (steady gain), or the finite-horizon P(t) within 1e-6 of it");
}

/// The FMU: the simulation's constants; everything that evolves is in [`State`].
#[derive(Debug, Clone)]
pub struct LateralDynamics {
    pub dynamics: Dynamics,
}

table_struct! {
    /// The inputs held over a communication step.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Inputs from VARIABLES {
        /// Steering-wheel angle from outside (rad).
        pub steer: f64 = STEER,
        /// Lateral position of the desired path (m) at the step's start.
        pub y_ref: f64 = Y_REF,
        /// Its rate (m/s): over the step the path is `y_ref + y_ref_rate (t − t_step)`.
        pub y_ref_rate: f64 = Y_REF_RATE,
        /// Forward speed (m/s), used with [`Config::speed_input`].
        pub v_x: f64 = V_X_IN,
    }
}

fmu_export::table_struct! {
    impl Vehicle from VARIABLES { m = M, i_z = I_Z, l_f = L_F, l_r = L_R, c_f = C_F, c_r = C_R }
}
fmu_export::table_struct! {
    impl Weights from VARIABLES { q = [Q_1, Q_2, Q_3, Q_4], r = R, s = [S_1, S_2, S_3, S_4] }
}
fmu_export::table_struct! {
    impl Driver from VARIABLES { tau = TAU, t_n = T_N, t_l = T_L, t_i = T_I, k_d = K_D }
}
fmu_export::table_struct! {
    impl Disturbances from VARIABLES {
        sine_amplitude = SINE_AMPLITUDE,
        sine_frequency = SINE_FREQUENCY,
        impulse_angle = IMPULSE_ANGLE,
        impulse_time = IMPULSE_TIME,
        impulse_duration = IMPULSE_DURATION,
    }
}

/// The simulation's configuration from the parameter values.
pub fn config(v: &Values) -> Result<Config, ModelError> {
    let code = v.get::<i32>(CONTROLLER);
    let controller = Controller::from_code(code)
        .ok_or_else(|| format!("controller = {code} must be 0, 1, 2 or 3"))?;
    for var in [Q_1, Q_2, Q_3, Q_4, S_1, S_2, S_3, S_4] {
        if v[var] / v[R] > MAX_WEIGHT_RATIO {
            let name = VARIABLES[var.0].name;
            return Err(format!(
                "{name}/R = {:e}/{:e} = {:e} is above {MAX_WEIGHT_RATIO:e}: gains past 1000 rad/m (1 mm of error for 1 rad of wheel angle) are beyond any steering system and make the Riccati problem needlessly ill-conditioned",
                v[var],
                v[R],
                v[var] / v[R]
            )
            .into());
        }
    }
    Ok(Config {
        vehicle: Vehicle::read(v),
        v_x: v[V_X],
        speed_input: v.get(USE_V_X_IN),
        i_s: v[I_S],
        controller,
        weights: Weights::read(v),
        horizon_end: v.get::<bool>(FINITE_HORIZON).then_some(v[T_F]),
        driver: Driver::read(v),
        disturbances: Disturbances::read(v),
        h_max: v[H_MAX],
    })
}

impl Model for LateralDynamics {
    const INFO: ModelInfo = fmu_export::model_info! {
        identifier: "LateralDynamics",
        start_time: 0.0,
        stop_time: 10.0,
        step_size: 0.01,
    };
    const VARIABLES: &'static [Variable] = VARIABLES;
    type State = State;

    fn new(v: &Values, _: &Env) -> Result<Self, ModelError> {
        let c = config(v)?;
        let dynamics = Dynamics::new(c).map_err(|e| match e {
            ConfigError::LateralDeviationUnweighted => ModelError::new(format!(
                "Q_1 = 0 leaves the lateral deviation y unweighted; y is an undamped mode of the path-error model (a double zero eigenvalue), so no stabilising LQR exists for controller = {}: give Q_1 > 0",
                v.get::<i32>(CONTROLLER)
            )),
            ConfigError::Riccati(r) => ModelError::new(format!(
                "no LQR gain for V_x = {} m/s, Q = diag({:e}, {:e}, {:e}, {:e}), R = {:e}: {r}",
                c.v_x, c.weights.q[0], c.weights.q[1], c.weights.q[2], c.weights.q[3], c.weights.r
            )),
            ConfigError::Other(m) => ModelError::new(m),
        })?;
        Ok(LateralDynamics { dynamics })
    }

    fn initialize(&self, v: &mut Values, time: f64) -> Result<State, ModelError> {
        Ok(self
            .dynamics
            .initial_state(time, v[Y_0], v[VY_0], Inputs::read(v))?)
    }

    fn outputs(&self, state: &State, v: &mut Values, time: f64) {
        let input = Inputs::read(v);
        let o = self.dynamics.outputs(state, input, time);
        v[LATDEV] = o.y;
        v[LATVEL] = o.y_dot;
        v[LATAC] = o.y_ddot;
        v[YAWAN] = o.eps;
        v[YAWVEL] = o.eps_dot;
        v[YAWAC] = o.eps_ddot;
        v[DELTA] = o.delta;
        v[BETA] = o.beta;
        v[BETA_DRIVER] = o.beta_driver;
        v[PATH_ERROR] = o.y - input.y_ref;
        for (var, k) in [K_1, K_2, K_3, K_4].into_iter().zip(o.k) {
            v[var] = k;
        }
        v.set(P_CONVERGED, o.p_converged);
    }

    fn step(&self, state: &mut State, v: &mut Values, time: f64, h: f64) -> Result<(), ModelError> {
        // The finite horizon's end is the model's: a step past it ends there.
        if let Some(t_f) = self.dynamics.past_horizon(time + h) {
            if t_f > time {
                self.dynamics
                    .advance(state, Inputs::read(v), time, t_f - time)?;
            }
            return Err(ModelError::ended(
                t_f,
                format!("the finite horizon ends at t_f = {t_f} s, after which the optimal control problem is not defined (the steady gain, finite_horizon = false, has no end)"),
            ));
        }
        Ok(self.dynamics.advance(state, Inputs::read(v), time, h)?)
    }
}

fmu_export::export_fmu!(LateralDynamics);

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_export::{Direct, Var};

    type Fmu = Direct<LateralDynamics>;

    fn error(changes: &[(Var, f64)]) -> String {
        match Fmu::new(changes) {
            Ok(_) => panic!("{changes:?} was accepted"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn bad_parameters_are_refused_naming_the_variable() {
        for (var, x, text) in [
            (V_X, 0.0, "V_x = 0 is out of range"),
            (V_X, -3.0, "V_x = -3 is out of range"),
            (R, 0.0, "R = 0 is out of range"),
            (R, -1.0, "R = -1 is out of range"),
            (Q_2, -1.0, "Q_2 = -1 is out of range"),
            (S_3, -0.5, "S_3 = -0.5 is out of range"),
            (C_F, 0.0, "C_f = 0 is out of range"),
            (C_R, -5.0, "C_r = -5 is out of range"),
            (M, 0.0, "m = 0 is out of range"),
            (CONTROLLER, 4.0, "controller = 4 is out of range"),
        ] {
            let e = error(&[(var, x)]);
            assert!(e.contains(text), "{text}: {e}");
        }
        // Cross-parameter conditions, checked by the model.
        let e = error(&[(Q_1, 0.0)]);
        assert!(
            e.contains("Q_1 = 0 leaves the lateral deviation y unweighted"),
            "{e}"
        );
        // Each weight's ratio to R, named by its own variable.
        let e = error(&[(R, 1.0), (Q_4, 2e6)]);
        assert!(e.contains("Q_4/R = 2e6/1e0 = 2e6 is above 1e6"), "{e}");
        let e = error(&[(R, 1e-4), (S_2, 1e3)]);
        assert!(e.contains("S_2/R = 1e3/1e-4 = 1e7 is above 1e6"), "{e}");
        let e = error(&[(FINITE_HORIZON, 1.0), (T_F, 0.0)]);
        assert!(
            e.contains("t_f = 0 s must be after the start time 0 s"),
            "{e}"
        );
        // Without the LQR an unsolvable weighting is no error: no gain, P_converged false.
        let d = Fmu::new(&[(Q_1, 0.0), (CONTROLLER, 1.0)]).unwrap();
        assert_eq!((d[K_1], d[K_3], d[P_CONVERGED]), (0.0, 0.0, 0.0));
    }

    #[test]
    fn fmu_state_carries_the_delay_line() {
        // Driver + LQR, a y_ref step at 0.5 s that the driver perceives 0.2 s later. Saved at
        // 0.6 s, while the step is still in the delay line. The continuation after a restore, and
        // after a serialise / deserialise, is bit-identical.
        let mut d = Fmu::new(&[(CONTROLLER, 3.0), (Y_0, 0.0)]).unwrap();
        let h = 0.01;
        for i in 0..60 {
            d.set(Y_REF, if i >= 50 { 3.5 } else { 0.0 }).unwrap();
            d.step(h).unwrap();
        }
        let saved = d.save();
        let bytes = d.serialize().unwrap();
        let run = |d: &mut Fmu| {
            let mut trace = Vec::new();
            for _ in 0..100 {
                d.step(h).unwrap();
                trace.push([d[LATDEV], d[BETA_DRIVER], d[DELTA]]);
            }
            trace
        };
        let first = run(&mut d);
        d.restore(&saved).unwrap();
        assert!((d.time() - 0.6).abs() < 1e-12);
        assert_eq!(run(&mut d), first);
        d.restore_serialized(&bytes).unwrap();
        assert_eq!(run(&mut d), first);
        // The driver answers the step through the line, τ = 0.2 s late: his angle is
        // exactly zero until 0.7 s (the path was straight and y was 0 until 0.5 s)
        // and moves after it. first[i] is at t = 0.61 + 0.01 i.
        assert_eq!(first[8][1], 0.0, "t = 0.69 s");
        assert!(first[10][1] != 0.0, "t = 0.71 s");
        let line = d.state().unwrap();
        assert_eq!(line.samples.len(), 201, "tau / h_max + 1 samples");
    }

    #[test]
    fn a_restored_state_continues_bit_for_bit_without_the_cached_maps() {
        // The step maps kept in the state are not serialised: a deserialised state
        // computes them again, to the same bits. Two cases: constant speed (a map per
        // step length), and an input speed that changes every step. The latter runs at
        // 1 ms (the series on ξ) and at 20 ms (past its norm limit at low speed: maps again).
        for (changes, h) in [
            (vec![], 0.001),
            (vec![(USE_V_X_IN, 1.0), (CONTROLLER, 3.0)], 0.001),
            (vec![(USE_V_X_IN, 1.0), (VY_0, 2.0)], 0.02),
        ] {
            let mut d = Fmu::new(&changes).unwrap();
            let speed = |i: usize| 1.5 + 0.1 * (i % 37) as f64;
            for i in 0..50 {
                d.set(V_X_IN, speed(i)).unwrap();
                d.step(h).unwrap();
            }
            let saved = d.save();
            let bytes = d.serialize().unwrap();
            let run = |d: &mut Fmu| {
                let mut trace = Vec::new();
                for i in 50..150 {
                    d.set(V_X_IN, speed(i)).unwrap();
                    d.step(h).unwrap();
                    trace.push([d[LATDEV], d[YAWAN], d[DELTA], d[LATAC]]);
                }
                trace
            };
            let first = run(&mut d);
            d.restore(&saved).unwrap();
            assert_eq!(run(&mut d), first, "{changes:?}");
            d.restore_serialized(&bytes).unwrap();
            assert_eq!(run(&mut d), first, "{changes:?}");
        }
    }

    #[test]
    fn a_launch_from_standstill_is_well_defined() {
        // use_V_x_in with the car at rest, steered 1 rad at the wheel, then driven off at 2 m/s².
        // At rest nothing moves sideways (the slip angles' cutoff, see vehicle.rs), and no value is
        // divided by zero. Once rolling the steered car turns: heading grows with the distance
        // travelled, ε ≈ s δ / L at low speed. That is the kinematic limit, checked to 10 % for the
        // understeer and the transient.
        let mut d = Fmu::new(&[(USE_V_X_IN, 1.0), (CONTROLLER, 0.0), (Y_0, 0.0)]).unwrap();
        d.set(V_X_IN, 0.0).unwrap();
        d.set(STEER, 16.0 * 0.05).unwrap();
        for _ in 0..100 {
            d.step(0.01).unwrap();
        }
        assert_eq!((d[LATDEV], d[YAWAN]), (0.0, 0.0));
        let mut s = 0.0;
        for i in 0..100 {
            let v = 2.0 * 0.01 * i as f64;
            d.set(V_X_IN, v).unwrap();
            d.step(0.01).unwrap();
            s += v * 0.01;
        }
        let kinematic = s * 0.05 / (SEDAN.l_f + SEDAN.l_r);
        assert!(
            d[YAWAN].is_finite() && (d[YAWAN] / kinematic - 1.0).abs() < 0.1,
            "{} vs {kinematic}",
            d[YAWAN]
        );
    }

    #[test]
    fn lateral_gain_is_the_square_root_of_the_weight_ratio() {
        // A closed form of this model: A's first column is zero, so the (1,1) entry of the CARE is
        // Q_1 − (PB)_1² / R = 0. So K_1 = (BᵀP)_1 / R = √(Q_1/R), whatever the vehicle, speed or
        // other weights. And the pair is always stabilisable: the zero modes' left eigenvector w
        // gives wᵀB ∝ C_f C_r (l_f + l_r) ≠ 0. So the solver must succeed across the parameter
        // ranges. 1e-12: rounding of the Newton polish on gains of order 1.
        for (v_x, q1, r, m, c_f) in [
            (1.0, 1.0, 100.0, 1573.0, 80000.0),
            (5.0, 4.0, 1.0, 800.0, 30000.0),
            (20.0, 1.0, 100.0, 1573.0, 80000.0),
            (60.0, 1e-4, 10.0, 20000.0, 300000.0),
            (100.0, 100.0, 1e4, 1573.0, 80000.0),
        ] {
            let d = Fmu::new(&[(V_X, v_x), (Q_1, q1), (R, r), (M, m), (C_F, c_f)]).unwrap();
            let k1 = (q1 / r).sqrt();
            assert!(
                (d[K_1] - k1).abs() <= 1e-12 * k1.max(1.0),
                "V_x = {v_x}: K_1 = {} vs {k1}",
                d[K_1]
            );
            assert_eq!(d[P_CONVERGED], 1.0);
        }
    }

    #[test]
    fn the_finite_horizon_ends_the_fmu_at_t_f() {
        // Steps of 0.3 s to t_f = 1 s: the fourth ends at t_f (fmi2Discard with
        // fmi2Terminated), in the state of a run that steps onto t_f, bit for bit.
        let horizon = [(FINITE_HORIZON, 1.0), (T_F, 1.0), (Y_REF, 1.0)];
        let mut across = Fmu::new(&horizon).unwrap();
        let mut onto = Fmu::new(&horizon).unwrap();
        for h in [0.3, 0.3, 0.3] {
            across.step(h).unwrap();
            onto.step(h).unwrap();
        }
        onto.step(1.0 - onto.time()).unwrap();
        let e = across.step(0.3).unwrap_err();
        assert!(
            matches!(e, fmu_export::Error::Ended { at, .. } if at == 1.0),
            "{e}"
        );
        assert!(
            e.to_string().contains("finite horizon ends at t_f = 1 s"),
            "{e}"
        );
        assert!(across.terminated() && !onto.terminated());
        assert_eq!(across.time(), 1.0);
        // Bit for bit (NaN, the start of a variable never computed, is its own).
        assert_eq!(
            format!("{:?}", across.values()),
            format!("{:?}", onto.values())
        );
        // The steady gain has no end.
        let mut steady = Fmu::new(&[(Y_REF, 1.0)]).unwrap();
        for _ in 0..5 {
            steady.step(0.3).unwrap();
        }
    }

    #[test]
    fn finite_horizon_gain_tends_to_the_steady_one_as_t_f_grows() {
        // K(t = 0) for horizons ending at t_f. The gap to the algebraic gain shrinks like
        // exp(−2 |Re λ_slow| t_f), λ_slow being the slowest closed-loop eigenvalue (−2.03
        // 1/s here). That is because the Riccati difference evolves as e^{Acᵀσ} ΔP e^{Acσ}.
        // P_converged turns true once P(0) is within 1e-6 of the algebraic solution.
        let steady = Fmu::new(&[]).unwrap();
        let k: Vec<f64> = [K_1, K_2, K_3, K_4].iter().map(|v| steady[*v]).collect();
        let norm = k.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut gaps = Vec::new();
        for t_f in [0.5, 1.0, 2.0, 4.0, 8.0] {
            let d = Fmu::new(&[(FINITE_HORIZON, 1.0), (T_F, t_f)]).unwrap();
            let gap = [K_1, K_2, K_3, K_4]
                .iter()
                .zip(&k)
                .map(|(v, s)| (d[*v] - s).powi(2))
                .sum::<f64>()
                .sqrt()
                / norm;
            println!(
                "t_f = {t_f} s: |K(0) - K_steady| / |K_steady| = {gap:.3e}, P_converged = {}",
                d[P_CONVERGED]
            );
            gaps.push((t_f, gap, d[P_CONVERGED]));
        }
        for w in gaps.windows(2) {
            assert!(w[1].1 < w[0].1, "{gaps:?}");
        }
        // The rate between 2 and 4 s, against 2 |Re λ_slow| (the asymptotic rate; 10 %
        // for the faster modes still present at 2 s).
        let (a, b) = Vehicle::RAJAMANI_SEDAN.error_dynamics(20.0);
        let kr = nalgebra::RowDVector::from_row_slice(&k);
        let slow = riccati::spectral_abscissa(&(&a - &b * &kr)).unwrap();
        let rate = (gaps[2].1 / gaps[3].1).ln() / 2.0;
        assert!(
            (rate - 2.0 * slow.abs()).abs() <= 0.1 * 2.0 * slow.abs(),
            "rate {rate}, 2|λ| = {}",
            2.0 * slow.abs()
        );
        assert_eq!((gaps[0].2, gaps[4].2), (0.0, 1.0));
        assert!(gaps[4].1 < 1e-6);
    }
}
