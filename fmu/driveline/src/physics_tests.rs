//! The physics against closed forms: tractive balance, coast-down, power through the
//! gearbox, clutch start, traction limit, shift laws, energy balance, bad parameters.

use super::*;
use crate::physics::{y, Contact, Drive, State, Vehicle, RPM};
use fmu_export::Var;
use fmu_export::G0;

fn values(changes: &[(Var, f64)]) -> Values {
    let mut v = Values::start(VARIABLES);
    for &(var, x) in changes {
        v[var] = x;
    }
    v
}

fn vehicle(changes: &[(Var, f64)]) -> Vehicle {
    Vehicle::new(Params::read(&values(changes)).unwrap()).unwrap()
}

fn new_error(changes: &[(Var, f64)]) -> String {
    Vehicle::new(Params::read(&values(changes)).unwrap()).unwrap_err()
}

/// The table's default inputs with changes.
fn input(changes: &[(Var, f64)]) -> Inputs {
    Inputs::read(&values(changes))
}

/// Runs `n` communication steps of `h`, returning the state after each (the first
/// entry is the initial state).
fn run(veh: &Vehicle, u: &Inputs, h: f64, n: usize) -> Vec<State> {
    let mut st = veh.initial(u).unwrap();
    let mut out = vec![st.clone()];
    for _ in 0..n {
        veh.advance(&mut st, u, h).unwrap();
        out.push(st.clone());
    }
    out
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{what}: got {got}, expected {want} (relative tolerance {rel})"
    );
}

/// Florida defaults as numbers, for the closed forms.
struct Car {
    m: f64,
    r: f64,
    j_e: f64,
    j_w: f64,
    eta: f64,
    f_0: f64,
    b: f64,
}

fn car() -> Car {
    let p = Params::read(&Values::start(VARIABLES)).unwrap();
    Car {
        m: p.m,
        r: p.r_d,
        j_e: p.j_e,
        j_w: p.j_w,
        eta: p.eta,
        f_0: p.f_0,
        b: 0.5 * p.rho * p.c_d * p.area,
    }
}

#[test]
fn locked_in_gear_follows_the_tractive_balance() {
    // 3rd gear, clutch locked, constant torque, 2 % uphill, from 20 m/s. Then m delta dv/dt
    // = F_o - m g (f_0 cos + sin) - B v^2, a tanh in time. Here F_o = T i_m i_0 eta / r_d
    // and m delta = m + (4 J_w + eta J_e (i_m i_0)^2) / r_d^2.
    let c = car();
    let (torque, grade, v0) = (80.0, 0.02, 20.0);
    let veh = vehicle(&[(GRADE, grade), (V_0, v0)]);
    let u = input(&[(ENGINE_TORQUE, torque), (GEAR, 3.0)]);
    let g = 1.520 * 3.765;
    let m_delta = c.m + (4.0 * c.j_w + c.eta * c.j_e * g * g) / (c.r * c.r);
    let theta = f64::atan(grade);
    let a0 = torque * g * c.eta / c.r - c.m * G0 * (c.f_0 * theta.cos() + theta.sin());
    let v_inf = (a0 / c.b).sqrt();
    let rate = (a0 * c.b).sqrt() / m_delta;
    let tau0 = (v0 / v_inf).atanh();
    let h = 0.01;
    let states = run(&veh, &u, h, 6000);
    for (n, st) in states.iter().enumerate() {
        let t = n as f64 * h;
        let v = v_inf * (t * rate + tau0).tanh();
        let s = m_delta / c.b * ((t * rate + tau0).cosh() / tau0.cosh()).ln();
        // RK4 at 1 ms on a 30 s time constant: errors near rounding; 1e-10.
        close(st.v(), v, 1e-10, &format!("v at t = {t}"));
        if t > 0.0 {
            close(st.y[y::S], s, 1e-10, &format!("s at t = {t}"));
        }
        close(
            st.a,
            (a0 - c.b * v * v) / m_delta,
            1e-8,
            &format!("a at t = {t}"),
        );
        assert_eq!(st.clutch, Contact::Locked);
        assert_eq!(st.tyre, Contact::Locked);
        close(
            st.omega_e(),
            g * st.v() / c.r,
            1e-14,
            "engine speed = i_m i_0 v / r_d",
        );
    }
    close(
        veh.delta(&states[0], &u),
        m_delta / c.m,
        1e-14,
        "delta output",
    );
    // After 60 s (two time constants of the approach) it is within 1 % of v_inf; the
    // terminal speed itself: from exactly v_inf nothing changes.
    // (A constant torque, not an engine: its terminal speed, 11000 rpm, is past any
    // engine's, so the start limit n_e_max is lifted.)
    let at_rest = vehicle(&[(GRADE, grade), (V_0, v_inf), (N_E_MAX, 19000.0)]);
    let end = run(&at_rest, &u, 0.01, 1000);
    for st in &end {
        close(st.v(), v_inf, 1e-12, "terminal speed is steady");
        assert!(st.a.abs() < 1e-9, "a = {} at the terminal speed", st.a);
    }
}

#[test]
fn delta_measured_from_the_acceleration_is_the_power_balance() {
    // In each gear, locked at about 3000 rpm, the same state with two torques. The
    // resistances cancel in the difference, so m delta = F_o change / a change. F_o = eta G
    // T / r_d is the paper's driving force, so this is delta measured from the simulated
    // response. The power balance of the crate docs says delta = 1 + (4 J_w + eta J_e G^2)
    // / (m r_d^2). Without eta on the engine's term it would be larger by (1 - eta) J_e G^2
    // / (m r_d^2), 0.035 in 1st, so the check tells the two apart. The `delta` output must
    // report the same.
    let c = car();
    let gears = [3.909, 2.238, 1.520, 1.156, 0.946];
    println!("gear, delta measured, Wong's empirical 1.04 + 0.0025 G^2");
    for (k, i_k) in gears.into_iter().enumerate() {
        let g = i_k * 3.765;
        let v0 = 3000.0 * RPM * c.r / g;
        let veh = vehicle(&[(V_0, v0)]);
        let a = |torque: f64| {
            let st = veh
                .initial(&input(&[(ENGINE_TORQUE, torque), (GEAR, (k + 1) as f64)]))
                .unwrap();
            assert_eq!((st.clutch, st.tyre), (Contact::Locked, Contact::Locked));
            st
        };
        let (low, high) = (a(40.0), a(60.0));
        let measured = c.eta * g * (60.0 - 40.0) / c.r / (c.m * (high.a - low.a));
        let balance = 1.0 + (4.0 * c.j_w + c.eta * c.j_e * g * g) / (c.m * c.r * c.r);
        let no_eta = 1.0 + (4.0 * c.j_w + c.j_e * g * g) / (c.m * c.r * c.r);
        // Rounding in the difference of two accelerations: 1e-12.
        close(
            measured,
            balance,
            1e-12,
            &format!("delta in gear {}", k + 1),
        );
        close(high.delta, measured, 1e-12, "delta output");
        assert!((no_eta - measured).abs() > 1e-3, "gear {}", k + 1);
        println!("  {}: {measured:.4}, {:.4}", k + 1, 1.04 + 0.0025 * g * g);
    }
}

#[test]
fn coast_down_matches_the_resistance_model() {
    // Neutral, no torque: (m + 4 J_w / r^2) dv/dt = -(f_0 m g + B v^2): v(t) is a tan
    // until the car stops, and then it stays stopped.
    let c = car();
    let v0 = 30.0;
    let veh = vehicle(&[(V_0, v0)]);
    let u = input(&[(ENGINE_TORQUE, 0.0), (GEAR, 0.0)]);
    let mass = c.m + 4.0 * c.j_w / (c.r * c.r);
    let a1 = c.f_0 * c.m * G0;
    let (k, rate) = ((c.b / a1).sqrt(), (a1 * c.b).sqrt() / mass);
    let t_stop = (v0 * k).atan() / rate;
    let h = 0.01;
    let states = run(&veh, &u, h, (t_stop / h) as usize + 200);
    for (n, st) in states.iter().enumerate() {
        let t = n as f64 * h;
        if t < t_stop {
            let v = ((v0 * k).atan() - t * rate).tan() / k;
            // Absolute 1e-9 m/s: the speed goes to zero at the end.
            assert!((st.v() - v).abs() < 1e-9, "t = {t}: v = {} vs {v}", st.v());
            assert_eq!(st.ground, Contact::Slipping { forward: true });
        } else {
            assert_eq!(st.v(), 0.0, "stopped at t = {t}");
            assert_eq!(st.ground, Contact::Locked);
        }
        // The declutched engine keeps its idle speed (no torque, no load).
        assert_eq!(st.omega_e(), 800.0 * RPM);
    }
    // With the speed term f = f_0 + f_v v / (160 km/h) (Wong's car tyres: f_v = 0.01), the
    // force is f_0 m g + (f_v m g / 160 km/h) v + B v^2. Completing the square gives a tan
    // again.
    let f_v = 0.01;
    let veh = vehicle(&[(V_0, v0), (F_V, f_v)]);
    let lin = f_v * c.m * G0 / (160.0 / 3.6);
    let d = a1 - lin * lin / (4.0 * c.b);
    let w0 = v0 + lin / (2.0 * c.b);
    let (k, rate) = ((c.b / d).sqrt(), (d * c.b).sqrt() / mass);
    for (n, st) in run(&veh, &u, h, 1000).iter().enumerate() {
        let t = n as f64 * h;
        let v = ((w0 * k).atan() - t * rate).tan() / k - lin / (2.0 * c.b);
        assert!(
            (st.v() - v).abs() < 1e-9,
            "f_v: t = {t}: v = {} vs {v}",
            st.v()
        );
    }
}

#[test]
fn the_gearbox_passes_eta_forward_and_takes_one_over_eta_on_the_overrun() {
    // Locked in 3rd, two runs. One accelerates with 80 N.m from 10 m/s (power flows to the
    // wheels). One runs away down a 10 % grade with no torque from 15 m/s (the wheels drive
    // the engine up: the overrun). Each side of the gearbox follows from Newton's laws on what
    // the state reports (alpha_w = a / r_d, alpha_e = G alpha_w):
    //   input  P_in  = T_c omega_e with T_c = T_e - J_e alpha_e   (the engine),
    //   output P_out = T_w omega_w with T_w = r_d F_t + 2 J_w alpha_w (the wheels).
    // The gearbox passes eta of the power that enters it: P_out = eta P_in forward,
    // P_in = eta P_out on the overrun. Its loss account then follows from the engine's energy
    // alone. Forward, W_gear = (1 - eta)(W_engine - dKE_e). On the overrun, with no engine
    // torque, the engine's kinetic energy all came through the gearbox, so
    // W_gear = (1/eta - 1) dKE_e. Had eta been applied to T_e rather than to the torque the
    // clutch passes (T_e less the engine's inertia torque), both fail.
    let c = car();
    let g = 1.520 * 3.765;
    for (torque, grade, v0, overrun) in [(80.0, 0.0, 10.0, false), (0.0, -0.1, 15.0, true)] {
        let veh = vehicle(&[(V_0, v0), (GRADE, grade)]);
        let u = input(&[(ENGINE_TORQUE, torque), (GEAR, 3.0)]);
        let states = run(&veh, &u, 0.01, 1000);
        let ke_e = |st: &State| 0.5 * c.j_e * st.omega_e().powi(2);
        for st in &states {
            assert_eq!(st.clutch, Contact::Locked);
            let alpha_w = st.a / c.r;
            let t_c = torque - c.j_e * g * alpha_w;
            // Rounding of the force balance: 1e-12 of the torques involved.
            assert!(
                (st.clutch_torque - t_c).abs() <= 1e-12 * (torque + t_c.abs()).max(1.0),
                "clutch torque {} vs the engine's {t_c}",
                st.clutch_torque
            );
            let p_in = t_c * st.omega_e();
            let p_out = (c.r * st.traction + 2.0 * c.j_w * alpha_w) * st.omega_w();
            assert_eq!(p_in < 0.0, overrun, "power flow at v = {}", st.v());
            let (passed, entered) = if overrun {
                (p_in, p_out)
            } else {
                (p_out, p_in)
            };
            close(passed, c.eta * entered, 1e-12, "power through the gearbox");
        }
        let (first, last) = (&states[0], states.last().unwrap());
        let d_ke = ke_e(last) - ke_e(first);
        let w = &last.y;
        let want = if overrun {
            (1.0 / c.eta - 1.0) * d_ke
        } else {
            (1.0 - c.eta) * (w[y::W_ENGINE] - d_ke)
        };
        // The accounts are RK4 integrals like the speeds: 1e-9 of the loss.
        close(w[y::W_GEAR], want, 1e-9, "gearbox loss");
        assert!(d_ke > 0.0, "the engine speeds up in both runs");
    }
}

#[test]
fn a_clutch_start_dissipates_the_slip_phase_integral() {
    // From standstill in 1st, engine at 3000 rpm, constant torque T_e = 50 N.m and clutch
    // capacity T_c = 60 N.m, no aero drag (C_d = 0). While it slips:
    //   engine: omega_e = omega_0 + (T_e - T_c) / J_e t,
    //   car:    (m + 4 J_w / r^2) a = eta i_1 i_0 T_c / r - f_0 m g.
    // Both are linear in t, so the slip speed falls linearly to zero at t*. The clutch then
    // dissipates E = T_c omega_0 t* / 2.
    let c = car();
    let (t_e, t_c, n0) = (50.0, 60.0, 3000.0);
    let veh = vehicle(&[(V_0, 0.0), (C_D, 0.0), (N_E0, n0)]);
    let u = input(&[(ENGINE_TORQUE, t_e), (GEAR, 1.0), (CLUTCH, t_c / 160.0)]);
    let g = 3.909 * 3.765;
    let omega_0 = n0 * RPM;
    let a = (c.eta * g * t_c / c.r - c.f_0 * c.m * G0) / (c.m + 4.0 * c.j_w / (c.r * c.r));
    let t_lock = omega_0 / (g * a / c.r - (t_e - t_c) / c.j_e);
    let energy = t_c * omega_0 * t_lock / 2.0;
    let h = 0.01;
    let states = run(&veh, &u, h, 300);
    assert!(t_lock > 1.0 && t_lock < 2.0, "t* = {t_lock}");
    for (n, st) in states.iter().enumerate() {
        let t = n as f64 * h;
        if t < t_lock {
            assert!(
                matches!(st.clutch, Contact::Slipping { forward: true }),
                "t = {t}"
            );
            close(
                st.omega_e(),
                omega_0 + (t_e - t_c) / c.j_e * t,
                1e-12,
                "engine speed while slipping",
            );
            if t > 0.0 {
                close(st.v(), a * t, 1e-12, "speed while slipping");
            }
        } else {
            assert_eq!(st.clutch, Contact::Locked, "t = {t}");
            // The lock time is located to 1e-12 s, so the integral is exact to
            // rounding: 1e-10 relative.
            close(st.y[y::W_CLUTCH], energy, 1e-10, "dissipated energy");
        }
        assert_eq!(st.tyre, Contact::Locked, "the tyres grip throughout");
    }
    println!("clutch start: locks at {t_lock:.4} s, dissipates {energy:.1} J");
}

#[test]
fn too_much_torque_spins_the_wheels() {
    // 1st gear, 400 N.m from 5 m/s: the driveline would need far more than phi N, so the wheels
    // spin. The body only gets mu(s) N, with mu = phi - (phi - phi_s) s. The axle load is
    // Wong's for front drive, N = psi m g - (h/L)(F - f_0 m g). Solved for F,
    // F = mu (psi + f_0 h/L) m g / (1 + mu h/L).
    // Driving the rear axle instead (same share psi on it), traction loads it:
    // N = psi m g + (h/L)(F - f_0 m g), F = mu (psi - f_0 h/L) m g / (1 - mu h/L).
    let c = car();
    let h_l = 0.55 / 2.5;
    let body = c.m + 2.0 * c.j_w / (c.r * c.r);
    for (front, kappa) in [(1.0, h_l), (0.0, -h_l)] {
        let veh = vehicle(&[(V_0, 5.0), (C_D, 0.0), (FRONT_DRIVE, front)]);
        let u = input(&[(ENGINE_TORQUE, 400.0), (GEAR, 1.0)]);
        let states = run(&veh, &u, 0.01, 100);
        let n0 = (0.61 + c.f_0 * kappa) * c.m * G0;
        for st in &states[1..] {
            assert!(matches!(st.tyre, Contact::Slipping { forward: true }));
            let s = veh.wheel_slip(st);
            assert!(s > 0.0 && s < 1.0, "slip {s}");
            let mu = 0.75 - (0.75 - 0.64) * s;
            let f = mu * n0 / (1.0 + mu * kappa);
            close(st.traction, f, 1e-12, "tyre force in spin");
            close(
                st.a,
                (f - c.f_0 * c.m * G0) / body,
                1e-12,
                "acceleration in spin",
            );
        }
    }
    // Below the limit the front-drive car grips: 40 N.m.
    let veh = vehicle(&[(V_0, 5.0), (C_D, 0.0)]);
    let u = input(&[(ENGINE_TORQUE, 40.0), (GEAR, 1.0)]);
    for st in run(&veh, &u, 0.01, 100) {
        assert_eq!(st.tyre, Contact::Locked);
        assert_eq!(veh.wheel_slip(&st), 0.0);
    }
}

#[test]
fn a_clutch_at_its_capacity_neither_chatters_nor_creeps() {
    // At the terminal speed in 4th the clutch carries exactly T_e. With the capacity
    // equal to it, it stays locked; with 1e-6 less it slips, the slip grows
    // monotonically and it never locks again.
    let c = car();
    let torque = 70.0;
    let g = 1.156 * 3.765;
    let v_inf = ((torque * g * c.eta / c.r - c.f_0 * c.m * G0) / c.b).sqrt();
    // (7200 rpm: a constant torque, not an engine; n_e_max lifted.)
    let veh = vehicle(&[(V_0, v_inf), (N_E_MAX, 19000.0)]);
    let at = input(&[(ENGINE_TORQUE, torque), (CLUTCH, torque / 160.0)]);
    for st in run(&veh, &at, 0.001, 2000) {
        assert_eq!(st.clutch, Contact::Locked);
    }
    let below = input(&[
        (ENGINE_TORQUE, torque),
        (CLUTCH, torque / 160.0 * (1.0 - 1e-6)),
    ]);
    let mut last = 0.0;
    for st in &run(&veh, &below, 0.001, 2000)[1..] {
        assert!(matches!(st.clutch, Contact::Slipping { forward: true }));
        let slip = st.omega_e() - g * st.omega_w();
        assert!(slip > last, "slip {slip} after {last}");
        last = slip;
    }
}

/// What an energy run went through: the modes its balance was checked in.
#[derive(Debug, Default)]
struct Seen {
    spun: bool,
    shifts: usize,
    /// Changes between a CVT ratio at a limit and one holding the target.
    cvt_kinks: usize,
}

/// Runs `n` steps of 10 ms with the inputs `u(t, omega_e)`. At every step it asserts
/// that the engine's work equals the kinetic energy gained plus every loss and the
/// climb, and that each loss is dissipated (>= 0).
fn energy_run(veh: &Vehicle, n: usize, u: impl Fn(f64, f64) -> Inputs) -> (State, Seen) {
    let h = 0.01;
    let mut st = veh.initial(&u(0.0, 0.0)).unwrap();
    let e0 = veh.kinetic_energy(&st);
    let mut seen = Seen::default();
    let cvt_held = |st: &State| {
        let (lo, hi) = (0.946, 3.909);
        st.drive == Drive::Cvt
            && st.gear_ratio > lo * (1.0 + 1e-12)
            && st.gear_ratio < hi * (1.0 - 1e-12)
    };
    let (mut last_drive, mut last_held) = (st.drive, cvt_held(&st));
    for k in 0..n {
        let t = k as f64 * h;
        let inputs = u(t, st.omega_e());
        veh.advance(&mut st, &inputs, h).unwrap();
        seen.spun |= matches!(st.tyre, Contact::Slipping { .. });
        if st.drive != last_drive && st.drive != Drive::Neutral {
            seen.shifts += 1;
            last_drive = st.drive;
        }
        if cvt_held(&st) != last_held {
            seen.cvt_kinks += 1;
            last_held = !last_held;
        }
        let w = &st.y;
        for (i, name) in [
            (y::W_CLUTCH, "clutch"),
            (y::W_GEAR, "gear"),
            (y::W_TYRE, "tyre"),
            (y::W_ROAD, "road"),
        ] {
            // A loss may dip below zero by rounding only.
            assert!(
                w[i] >= -1e-9 * w[y::W_ENGINE].max(e0),
                "{name} loss {} at t = {t}",
                w[i]
            );
        }
        let ke = veh.kinetic_energy(&st);
        let balance =
            ke - e0 + w[y::W_CLUTCH] + w[y::W_GEAR] + w[y::W_TYRE] + w[y::W_ROAD] + w[y::W_GRADE];
        // RK4 integrates the rates and the speeds alike: 1e-9 of the energies
        // involved (the engine's work, or the kinetic energy when coasting).
        let scale = w[y::W_ENGINE].max(e0).max(ke).max(1.0);
        assert!(
            (w[y::W_ENGINE] - balance).abs() <= 1e-9 * scale,
            "t = {t}: engine work {} vs {balance} in {:?} (ratio {})",
            w[y::W_ENGINE],
            st.drive,
            st.gear_ratio
        );
    }
    (st, seen)
}

#[test]
fn energy_is_conserved_through_every_mode() {
    // Launches from standstill with every automatic law on a 3 % downhill. The clutch
    // engages over 1.5 s. The engine is governed in closed loop per step, as in
    // co-simulation: 100 N.m falling to zero at 680 rad/s. The throttle closes and the
    // brake goes on at 25 s until the car stops. Laws 1 and 2 spin the wheels, shift with
    // torque interruption and re-engage the clutch. Laws 3 and 4 pass the CVT's ratio
    // limits: leaving i_cvt_max at the start and coming back to it braking. Law 3, which
    // holds only 3000 rpm, also reaches i_cvt_min at 86 km/h.
    for law in 1..=4 {
        let veh = vehicle(&[
            (V_0, 0.0),
            (SHIFT_LAW, f64::from(law)),
            (GRADE, -0.03),
            (N_E0, 2000.0),
        ]);
        let (st, seen) = energy_run(&veh, 4000, |t, omega_e| {
            let torque = if t < 25.0 {
                (100.0 * (680.0 - omega_e) / 80.0).clamp(0.0, 100.0)
            } else {
                0.0
            };
            input(&[
                (ENGINE_TORQUE, torque),
                (GEAR, 1.0),
                (CLUTCH, (t / 1.5).min(1.0)),
                (BRAKE, if t > 25.0 { 0.5 } else { 0.0 }),
            ])
        });
        assert!(seen.spun, "law {law}: the launch spins the wheels");
        if law <= 2 {
            assert!(seen.shifts >= 3, "law {law}: {seen:?}");
        } else {
            let kinks = if law == 3 { 4 } else { 2 };
            assert!(seen.cvt_kinks >= kinks, "law {law}: {seen:?}");
        }
        assert_eq!(st.v(), 0.0, "law {law}: braked to a stop");
    }
    // Coasting in 4th with no torque from 100 km/h: the engine is dragged down with
    // the car (its inertia feeds the gearbox); after 10 s the clutch opens, and the
    // brake stops the car.
    let veh = vehicle(&[(V_0, 100.0 / 3.6)]);
    let (st, _) = energy_run(&veh, 3000, |t, _| {
        input(&[
            (ENGINE_TORQUE, 0.0),
            (GEAR, 4.0),
            (CLUTCH, if t < 10.0 { 1.0 } else { 0.0 }),
            (BRAKE, if t > 10.0 { 0.3 } else { 0.0 }),
        ])
    });
    assert_eq!(st.v(), 0.0, "coasting: braked to a stop");
}

#[test]
fn law_a_shifts_at_the_makers_speeds_with_a_torque_interruption() {
    // Moderate torque (no wheel spin), law (a) from 5 m/s in 1st: the upshift starts
    // exactly when v reaches v_12 (located, not at a communication point), traction
    // drops to zero for t_shift, then 2nd engages.
    let veh = vehicle(&[(V_0, 5.0), (SHIFT_LAW, 1.0)]);
    let u = input(&[(ENGINE_TORQUE, 60.0), (GEAR, 1.0)]);
    let h = 0.01;
    let states = run(&veh, &u, h, 1500);
    let start = states
        .iter()
        .position(|s| s.drive != Drive::Gear(1))
        .unwrap();
    let end = states
        .iter()
        .position(|s| s.drive == Drive::Gear(2))
        .unwrap();
    for st in &states[start..end] {
        assert!(st.shift.is_some());
        assert_eq!(st.clutch_torque, 0.0, "no torque passes during the shift");
    }
    // The shift began between samples: the remaining time tells when.
    let s = states[start].shift.unwrap();
    let t_begin = start as f64 * h - (0.4 - s.remaining);
    let v_12 = 43.5 / 3.6;
    // The car decelerates from v_12 during the interruption; at t_begin it had v_12.
    let mut probe = veh.initial(&u).unwrap();
    veh.advance(&mut probe, &u, t_begin - 1e-9).unwrap();
    assert_eq!(probe.drive, Drive::Gear(1));
    close(probe.v(), v_12, 1e-9, "v just before the upshift");
    let mut after = probe.clone();
    veh.advance(&mut after, &u, 2e-9).unwrap();
    assert!(after.shift.is_some(), "shifting just after v_12");
    // The interruption lasts t_shift = 0.4 s.
    close(
        (end - start) as f64 * h,
        0.4,
        0.03,
        "shift duration on the 10 ms grid",
    );
}

#[test]
fn law_b_upshifts_at_n_p_and_the_cvts_hold_their_target() {
    // Law (b): the upshift starts when the engine (in gear) reaches n_P, or n_T with
    // b_at_n_T; every shift, so the engine never runs faster than that in any gear.
    for (at_n_t, n_up) in [(0.0, 6000.0), (1.0, 3000.0)] {
        let veh = vehicle(&[
            (V_0, 5.0),
            (SHIFT_LAW, 2.0),
            (T_SHIFT, 0.0),
            (B_AT_N_T, at_n_t),
        ]);
        let u = input(&[(ENGINE_TORQUE, 60.0), (GEAR, 1.0)]);
        let mut st = veh.initial(&u).unwrap();
        let mut peak = [0.0f64; 6];
        for _ in 0..1500 {
            veh.advance(&mut st, &u, 0.01).unwrap();
            if let Drive::Gear(k) = st.drive {
                peak[usize::from(k)] = peak[usize::from(k)].max(st.omega_e());
            }
        }
        assert!(
            matches!(st.drive, Drive::Gear(k) if k >= 3),
            "{:?} after 15 s",
            st.drive
        );
        for (k, &top) in peak.iter().enumerate().take(3).skip(1) {
            close(
                top,
                n_up * RPM,
                2e-3,
                &format!("highest engine speed in gear {k} (sampled every 10 ms)"),
            );
        }
    }
    // CVT (d): once the ratio leaves i_cvt_max, the engine stays at n_P, and the
    // ratio is n_P r_d / (i_0 v).
    for (law, n) in [(3.0, 3000.0), (4.0, 6000.0)] {
        let veh = vehicle(&[(V_0, 15.0), (SHIFT_LAW, law)]);
        let u = input(&[(ENGINE_TORQUE, 60.0), (GEAR, 1.0)]);
        for st in &run(&veh, &u, 0.01, 500)[1..] {
            let ratio = veh.gear_ratio(st, &u);
            if ratio < 3.909 && ratio > 0.946 {
                close(st.omega_e(), n * RPM, 1e-12, "CVT holds the engine speed");
                close(
                    ratio,
                    n * RPM * 0.272 / (3.765 * st.v()),
                    1e-12,
                    "CVT ratio",
                );
            }
        }
    }
}

#[test]
fn bad_parameters_are_refused_with_their_names() {
    let e = new_error(&[(I_3, 0.0)]);
    assert!(e.contains("i_4 = 1.156 but i_3 = 0"), "{e}");
    let e = new_error(&[(I_2, 4.0)]);
    assert!(e.contains("i_2 = 4 must be below i_1 = 3.909"), "{e}");
    let e = new_error(&[(I_CVT_MIN, 2.0), (I_CVT_MAX, 1.0)]);
    assert!(
        e.contains("CVT range is empty: i_cvt_min = 2 must be below i_cvt_max = 1"),
        "{e}"
    );
    let e = new_error(&[(PHI_S, 0.9)]);
    assert!(e.contains("phi_s = 0.9 must not exceed phi = 0.75"), "{e}");
    let e = new_error(&[(H_CG, 2.9), (WHEELBASE, 2.0), (PHI, 1.0)]);
    assert!(e.contains("phi * h_cg / wheelbase"), "{e}");
    let e = new_error(&[(SHIFT_LAW, 1.0), (V_34, 10.0)]);
    assert!(e.contains("v_34 = 10 m/s must be above v_23"), "{e}");
    let e = new_error(&[(I_1, 0.0), (I_2, 0.0), (I_3, 0.0), (I_4, 0.0), (I_5, 0.0)]);
    assert!(e.contains("needs a step gearbox"), "{e}");
    // A CVT needs no step gears.
    vehicle(&[
        (I_1, 0.0),
        (I_2, 0.0),
        (I_3, 0.0),
        (I_4, 0.0),
        (I_5, 0.0),
        (SHIFT_LAW, 4.0),
    ]);
    // The gear input may not select an absent gear.
    let veh = vehicle(&[(I_5, 0.0)]);
    let e = veh.initial(&input(&[(GEAR, 5.0)])).unwrap_err();
    assert!(e.contains("gear = 5 selects i_5 = 0"), "{e}");
    let mut st = veh.initial(&input(&[])).unwrap();
    let e = veh
        .advance(&mut st, &input(&[(GEAR, 5.0)]), 0.01)
        .unwrap_err();
    assert!(e.contains("gear = 5 selects i_5 = 0"), "{e}");
    // Engine speeds no engine of the set reaches are refused: an idle above n_e_max, and a
    // flying start at 90 km/h in 1st (12900 rpm). With the clutch open the same start is
    // fine: the engine idles, and the clutch slips once it engages.
    let e = new_error(&[(N_E0, 7000.0)]);
    assert!(
        e.contains("n_e0 = 7000 rpm is above n_e_max = 6500 rpm"),
        "{e}"
    );
    let veh = vehicle(&[]);
    let e = veh.initial(&input(&[(GEAR, 1.0)])).unwrap_err();
    assert!(
        e.contains(
            "v_0 = 25 m/s in gear 1 turns the engine at 12917 rpm, above n_e_max = 6500 rpm"
        ),
        "{e}"
    );
    veh.initial(&input(&[(GEAR, 1.0), (CLUTCH, 0.0)])).unwrap();
    // A negative gear (the library API has no range check) is refused, not a panic,
    // whatever the law, at the start and during a run.
    for law in 0..=4 {
        let veh = vehicle(&[(SHIFT_LAW, f64::from(law))]);
        let e = veh.initial(&input(&[(GEAR, -1.0)])).unwrap_err();
        assert!(e.contains("gear = -1: the lever is 0 (neutral)"), "{e}");
        let mut st = veh.initial(&input(&[])).unwrap();
        let e = veh
            .advance(&mut st, &input(&[(GEAR, -3.0)]), 0.01)
            .unwrap_err();
        assert!(e.contains("gear = -3"), "{e}");
    }
}

#[test]
fn a_step_with_too_many_substeps_is_refused_before_it_starts() {
    // 20 s at h_max = 1 us would be 2e7 RK4 substeps, twice the kit's limit: refused
    // with both step sizes named, and the state is untouched (the step can be retried
    // shorter, as the last call does).
    let veh = vehicle(&[(H_MAX, 1e-6)]);
    let u = input(&[]);
    let mut st = veh.initial(&u).unwrap();
    let before = st.clone();
    let e = veh.advance(&mut st, &u, 20.0).unwrap_err();
    assert!(
        e.contains("2e7 substeps") && e.contains("h_max = 0.000001 s"),
        "{e}"
    );
    assert_eq!(st, before);
    veh.advance(&mut st, &u, 0.01).unwrap();
}

#[test]
fn the_state_carries_everything_and_the_step_size_does_not_matter() {
    // A launch with shifts run in one go, and the same split at 3 s with the state
    // cloned: identical bits. Communication steps of 10 ms and 1 ms: the same
    // trajectory (the events are located, the RK4 grid is h_max either way) to 1e-9.
    let veh = vehicle(&[(V_0, 0.0), (SHIFT_LAW, 1.0)]);
    let u = input(&[(ENGINE_TORQUE, 90.0), (GEAR, 1.0), (CLUTCH, 0.45)]);
    let whole = run(&veh, &u, 0.01, 600);
    let mut copy = run(&veh, &u, 0.01, 300).pop().unwrap();
    for _ in 0..300 {
        veh.advance(&mut copy, &u, 0.01).unwrap();
    }
    assert_eq!(&copy, whole.last().unwrap());
    let fine = run(&veh, &u, 0.001, 6000);
    for n in 0..=600 {
        let (a, b) = (&whole[n], &fine[10 * n]);
        assert_eq!(a.drive, b.drive, "step {n}");
        assert!(
            (a.v() - b.v()).abs() <= 1e-9 * a.v().max(1.0),
            "step {n}: {} vs {}",
            a.v(),
            b.v()
        );
    }
}

#[test]
fn a_manual_gear_change_with_the_clutch_and_the_open_clutch_follows_j_e() {
    // Law 0 at 40 km/h in 1st. The driver opens the clutch: the engine, free, runs up at
    // exactly T_e / J_e. He selects 2nd (neutral for t_shift), then lets the clutch in over
    // 0.5 s. It slips, dissipates, and locks with the engine at i_2 i_0 v / r_d.
    let c = car();
    let veh = vehicle(&[(V_0, 40.0 / 3.6), (C_D, 0.0)]);
    let torque = 30.0;
    let mut st = veh
        .initial(&input(&[(ENGINE_TORQUE, torque), (GEAR, 1.0)]))
        .unwrap();
    assert_eq!(st.clutch, Contact::Locked);
    let open = input(&[(ENGINE_TORQUE, torque), (GEAR, 1.0), (CLUTCH, 0.0)]);
    veh.advance(&mut st, &open, 0.01).unwrap();
    let w0 = st.omega_e();
    for n in 1..=20 {
        veh.advance(&mut st, &open, 0.01).unwrap();
        close(
            st.omega_e(),
            w0 + torque / c.j_e * 0.01 * n as f64,
            1e-12,
            "free engine",
        );
    }
    let h = 0.01;
    let mut t: f64 = 0.0;
    let mut engaged_at = None;
    for _ in 0..300 {
        let clutch = if t < 0.5 {
            0.0
        } else {
            ((t - 0.5) / 0.5).min(1.0)
        };
        veh.advance(
            &mut st,
            &input(&[(ENGINE_TORQUE, torque), (GEAR, 2.0), (CLUTCH, clutch)]),
            h,
        )
        .unwrap();
        t += h;
        if st.drive == Drive::Gear(2) && engaged_at.is_none() {
            engaged_at = Some(t);
        }
    }
    // Engaged after t_shift = 0.4 s (on the 10 ms grid), then slipped and locked.
    close(engaged_at.unwrap(), 0.4, 0.03, "time to engage 2nd");
    assert_eq!(st.clutch, Contact::Locked);
    assert!(st.y[y::W_CLUTCH] > 100.0, "the re-engagement dissipates");
    close(
        st.omega_e(),
        2.238 * 3.765 * st.v() / c.r,
        1e-12,
        "engine speed in 2nd",
    );
}

#[test]
fn h_max_resolves_a_wheel_breaking_away_at_walking_pace() {
    // The fastest rate of the model is a spinning tyre running away on its falling branch,
    // lambda = r_d^2 N (phi - phi_s) v / (J (r_d omega_w)^2). It is unbounded as the wheel
    // breaks away at low speed. On ice (phi = 0.1) a clutch start from 3000 rpm breaks the
    // wheels away at 0.014 m/s. There lambda is about 340 1/s with the clutch slipping (J =
    // 2 J_w). The default h_max = 1 ms is checked against 10 us; lambda h = 0.34 for the
    // few ms until the slip has grown. The slip at the first sample after breakaway must
    // agree to 1e-4: RK4's error per step, (lambda h)^5 / 120, is 4e-5 of the slip's
    // change, for a few steps. The speed after 3 s must agree to 1e-6. Afterwards lambda <=
    // 30 1/s, so (lambda h)^4 is about 1e-6 per time constant, less averaged.
    let launch = |h_max: f64| {
        let veh = vehicle(&[
            (V_0, 0.0),
            (PHI, 0.1),
            (PHI_S, 0.085),
            (H_MAX, h_max),
            (N_E0, 3000.0),
        ]);
        let mut st = veh.initial(&input(&[(GEAR, 1.0), (CLUTCH, 0.0)])).unwrap();
        let mut first = None;
        for n in 0..300 {
            let clutch = (n as f64 * 0.01).min(1.0);
            let u = input(&[(ENGINE_TORQUE, 80.0), (GEAR, 1.0), (CLUTCH, clutch)]);
            veh.advance(&mut st, &u, 0.01).unwrap();
            if first.is_none() && matches!(st.tyre, Contact::Slipping { .. }) {
                first = Some((st.v(), veh.wheel_slip(&st)));
            }
        }
        let (v_break, slip) = first.unwrap();
        (v_break, slip, st.v())
    };
    let (coarse, fine) = (launch(1e-3), launch(1e-5));
    assert!(fine.0 < 0.02, "breaks away at {} m/s", fine.0);
    close(coarse.1, fine.1, 1e-4, "slip at the first sample in spin");
    close(coarse.2, fine.2, 1e-6, "speed after 3 s");
    println!(
        "breakaway at {:.4} m/s: slip {:.6} (1 ms) vs {:.6} (10 us), v(3 s) {:.9} vs {:.9} m/s",
        fine.0, coarse.1, fine.1, coarse.2, fine.2
    );
}
