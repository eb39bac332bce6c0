//! The linear single-track ("bicycle") model at constant forward speed in path-error
//! coordinates: Rajamani, *Vehicle Dynamics and Control*, 2nd ed. (Springer 2012),
//! section 2.5, eq. 2.45, on a straight desired path (desired yaw rate zero).
//!
//! State `x = [y, ẏ, ε, ε̇]`: lateral deviation of the centre of gravity from the
//! path, its rate, heading (yaw) deviation from the path and its rate. Here
//! `ẏ = v_y + V_x ε`, v_y the body-fixed lateral velocity. Input: the front-wheel
//! angle δ. The tyre forces are linear in the slip angles, `F = 2 C α` per axle, C the
//! cornering stiffness of one tyre (Rajamani's C_αf, C_αr).
//!
//! **A speed that varies.** The simulation keeps the body-fixed state `z = [y, v_y, ε, r]`:
//! Rajamani eq. 2.31 with the path-frame position y and heading ε added (`ẏ = v_y + V ε`,
//! `ε̇ = r`). Its equations hold for any V(t): `m (v̇_y + V r) = F_f + F_r`,
//! `I_z ṙ = l_f F_f − l_r F_r`. In path-error coordinates `ÿ = v̇_y + V ε̇ + V̇ ε`.
//! Substituting a varying V into eq. 2.45 would drop the V̇ ε term, while the body-fixed
//! state carries it by construction (a jump of V moves ẏ by ΔV ε and nothing else). The LQR
//! is still designed and weighted in the error coordinates, [`Vehicle::error_dynamics`] at
//! each speed.
//!
//! **Low-speed cutoff.** The slip angle `α_f = δ − (v_y + l_f r)/V` divides by V. It is
//! written `α_f = (V δ − v_y − l_f r) / max(V, V_CUTOFF)` (and the rear alike), identical to
//! the textbook form at V ≥ [`V_CUTOFF`]. Below it the tyres still enforce rolling without
//! side slip: `v_y + l_f r → V δ` within m V_CUTOFF / (4 C) (5 ms for the sedan). So at rest
//! a steered wheel moves nothing, and nothing is divided by zero at a launch from standstill.

use nalgebra::{DMatrix, DVector, Matrix4, Vector4};

/// The speed below which the slip angles' denominator is held (m/s): walking pace,
/// below which slip angles of order 1/V mean nothing for a linear tyre, and the
/// lower bound of the `V_x` parameter.
pub const V_CUTOFF: f64 = 1.0;

/// The vehicle's parameters (SI units; C per tyre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// Mass m (kg).
    pub m: f64,
    /// Yaw moment of inertia I_z (kg m²).
    pub i_z: f64,
    /// Distance from the centre of gravity to the front axle l_f (m).
    pub l_f: f64,
    /// Distance from the centre of gravity to the rear axle l_r (m).
    pub l_r: f64,
    /// Cornering stiffness of one front tyre C_αf (N/rad).
    pub c_f: f64,
    /// Cornering stiffness of one rear tyre C_αr (N/rad).
    pub c_r: f64,
}

impl Vehicle {
    /// Rajamani's example passenger sedan (Vehicle Dynamics and Control, 2nd ed.,
    /// ch. 3, the parameters of its lane-keeping simulations): the FMU's default and
    /// the tests'.
    pub const RAJAMANI_SEDAN: Vehicle = Vehicle {
        m: 1573.0,
        i_z: 2873.0,
        l_f: 1.1,
        l_r: 1.58,
        c_f: 80000.0,
        c_r: 80000.0,
    };

    /// `(A, B)` of the body-fixed `ż = A z + B δ`, `z = [y, v_y, ε, r]`, at forward
    /// speed `v` ≥ 0. The low-speed cutoff of the module docs applies.
    pub fn body_dynamics(&self, v: f64) -> (DMatrix<f64>, DVector<f64>) {
        let (a, b) = self.body_dynamics_fixed(v);
        (
            DMatrix::from_column_slice(4, 4, a.as_slice()),
            DVector::from_column_slice(b.as_slice()),
        )
    }

    /// [`Vehicle::body_dynamics`] at fixed size (the simulation's step path).
    pub fn body_dynamics_fixed(&self, v: f64) -> (Matrix4<f64>, Vector4<f64>) {
        let Vehicle {
            m,
            i_z,
            l_f,
            l_r,
            c_f,
            c_r,
        } = *self;
        let (cf2, cr2) = (2.0 * c_f, 2.0 * c_r);
        let vt = v.max(V_CUTOFF);
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0, 1.0, v, 0.0,
            0.0, -(cf2 + cr2) / (m * vt), 0.0, (-cf2 * l_f + cr2 * l_r) / (m * vt) - v,
            0.0, 0.0, 0.0, 1.0,
            0.0, -(cf2 * l_f - cr2 * l_r) / (i_z * vt), 0.0,
            -(cf2 * l_f * l_f + cr2 * l_r * l_r) / (i_z * vt),
        );
        let f = v / vt;
        let b = Vector4::new(0.0, f * cf2 / m, 0.0, f * cf2 * l_f / i_z);
        (a, b)
    }

    /// `(A, B)` of `ẋ = A x + B δ` at forward speed `v_x` > 0 (Rajamani eq. 2.45).
    pub fn error_dynamics(&self, v_x: f64) -> (DMatrix<f64>, DVector<f64>) {
        let Vehicle {
            m,
            i_z,
            l_f,
            l_r,
            c_f,
            c_r,
        } = *self;
        let (cf2, cr2) = (2.0 * c_f, 2.0 * c_r);
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(4, 4, &[
            0.0, 1.0, 0.0, 0.0,
            0.0, -(cf2 + cr2) / (m * v_x), (cf2 + cr2) / m, (-cf2 * l_f + cr2 * l_r) / (m * v_x),
            0.0, 0.0, 0.0, 1.0,
            0.0, -(cf2 * l_f - cr2 * l_r) / (i_z * v_x), (cf2 * l_f - cr2 * l_r) / i_z,
            -(cf2 * l_f * l_f + cr2 * l_r * l_r) / (i_z * v_x),
        ]);
        let b = DVector::from_column_slice(&[0.0, cf2 / m, 0.0, cf2 * l_f / i_z]);
        (a, b)
    }

    /// Understeer gradient `K_us = m/L (l_r/(2C_f) − l_f/(2C_r))` (rad s²/m): in steady
    /// cornering `δ = L/R + K_us V²/R` (Rajamani ch. 3, with per-tyre stiffnesses).
    pub fn understeer_gradient(&self) -> f64 {
        let l = self.l_f + self.l_r;
        self.m / l * (self.l_r / (2.0 * self.c_f) - self.l_f / (2.0 * self.c_r))
    }
}

/// The path-error state `x = T(V) z` of the body-fixed one: `ẏ = v_y + V ε`.
pub fn error_state(z: &[f64], v: f64) -> [f64; 4] {
    [z[0], z[1] + v * z[2], z[2], z[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    const SEDAN: Vehicle = Vehicle::RAJAMANI_SEDAN;

    #[test]
    fn body_fixed_model_is_the_error_model_at_constant_speed() {
        // x = T z with T = [1 0 0 0; 0 1 V 0; 0 0 1 0; 0 0 0 1].
        // Then T A_b T⁻¹ = A_e and T B_b = B_e at every V ≥ the cutoff (exact up to rounding).
        for v in [1.0, 5.0, 20.0, 60.0] {
            let (ab, bb) = SEDAN.body_dynamics(v);
            let (ae, be) = SEDAN.error_dynamics(v);
            let mut t = DMatrix::<f64>::identity(4, 4);
            t[(1, 2)] = v;
            let mut t_inv = DMatrix::<f64>::identity(4, 4);
            t_inv[(1, 2)] = -v;
            let a = &t * ab * &t_inv;
            assert!(
                (&a - &ae).norm() <= 1e-12 * ae.norm(),
                "V = {v}: {a} vs {ae}"
            );
            assert!((&t * bb - &be).norm() <= 1e-12 * be.norm());
        }
        // At rest: a steered wheel moves nothing (B = 0), y and ε are frozen, the
        // lateral velocity and yaw rate decay.
        let (a0, b0) = SEDAN.body_dynamics(0.0);
        assert_eq!(b0.norm(), 0.0);
        assert!(a0[(1, 1)] < 0.0 && a0[(3, 3)] < 0.0 && a0[(0, 2)] == 0.0);
    }

    #[test]
    fn path_error_coordinates_have_a_double_zero_eigenvalue() {
        // x = e_1 (a pure lateral offset) is an equilibrium, and a heading error makes
        // y grow linearly: A [0, V, 1, 0] = V e_1. So 0 is a double eigenvalue with a
        // Jordan chain, exactly (these identities hold in floating point because the
        // columns involved have zeros or are exact multiples).
        for v in [1.0, 10.0, 20.0, 40.0] {
            let (a, _) = SEDAN.error_dynamics(v);
            let e1 = DVector::from_column_slice(&[1.0, 0.0, 0.0, 0.0]);
            assert_eq!(&a * &e1, DVector::zeros(4));
            let chain = &a * DVector::from_column_slice(&[0.0, v, 1.0, 0.0]);
            assert!((&chain - v * &e1).norm() <= 1e-12 * v, "V = {v}: {chain}");
            // The other two are the stable handling modes of the bicycle model: the
            // eigenvalues of the body-fixed (v_y, r) system. Its characteristic polynomial
            // is s² − (a22 + a44) s + (a22 a44 − a24' a42). There a24' = a24 − V is its
            // v_y-to-r coupling (ÿ = v̇_y + V ε̇).
            let a22 = a[(1, 1)];
            let a44 = a[(3, 3)];
            let a24 = a[(1, 3)] - v;
            let a42 = a[(3, 1)];
            let (tr, det) = (a22 + a44, a22 * a44 - a24 * a42);
            let eig = a.complex_eigenvalues();
            let mut zeros = 0;
            for l in eig.iter() {
                if l.norm() < 1e-9 {
                    zeros += 1;
                } else {
                    // Each nonzero eigenvalue is a root of s² − tr s + det.
                    let r = l * l - l * tr + det;
                    assert!(r.norm() <= 1e-9 * det.abs(), "V = {v}: λ = {l}");
                    assert!(l.re < 0.0, "V = {v}: handling mode λ = {l} unstable");
                }
            }
            assert_eq!(zeros, 2, "V = {v}: eigenvalues {eig}");
        }
    }

    #[test]
    fn steady_cornering_matches_the_understeer_gradient() {
        // A constant front-wheel angle δ: the yaw rate settles at V δ / (L + K_us V²),
        // the textbook steady-cornering result. Here: the steady state of the
        // body-fixed (v_y, r) system, [a22 a24'; a42 a44] [v_y; r] = −[b2; b4] δ.
        let v = 20.0;
        let (a, b) = SEDAN.error_dynamics(v);
        let m2 = nalgebra::Matrix2::new(a[(1, 1)], a[(1, 3)] - v, a[(3, 1)], a[(3, 3)]);
        let rhs = -nalgebra::Vector2::new(b[1], b[3]) * 0.01;
        let sol = m2.lu().solve(&rhs).unwrap();
        let l = SEDAN.l_f + SEDAN.l_r;
        let expected = v * 0.01 / (l + SEDAN.understeer_gradient() * v * v);
        assert!(
            (sol[1] - expected).abs() <= 1e-12 * expected,
            "{} vs {expected}",
            sol[1]
        );
    }
}
