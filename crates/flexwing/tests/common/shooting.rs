//! Independent reference for static large-rotation tests: a shooting solver for a single
//! cantilevered rod (special Cosserat / Reissner beam), written from the continuum equations
//! and sharing no code with flexwing.
//!
//! Equations (arc length s in [0, L], global components unless said otherwise):
//!
//! * kinematics: r' = R (e1 + gamma), R' = R skew(k0 + kappa), where the columns of R are the
//!   deformed section axes and k0 is the initial curvature in section axes;
//! * equilibrium without distributed loads: n' = 0, m' = -r' x n, with n(s), m(s) the force
//!   and moment exerted by the part beyond s on the part before it;
//! * constitutive law in section axes: (gamma, kappa) = S (R^T n, R^T m), S the 6x6 section
//!   compliance in the order (extension, shear 2, shear 3, torsion, bending 2, bending 3);
//!   zero rows and columns are rigid directions;
//! * boundary conditions: r(0), R(0) given (clamp); at the tip n(L) = P, m(L) = M for dead
//!   loads, n(L) = R(L) P_b, m(L) = R(L) M_b for follower loads.
//!
//! The unknowns are the six root values n(0), m(0). The ODEs are integrated with classical
//! fixed-step RK4, the rotation carried as a quaternion (q' = q * (0, K) / 2, renormalised after
//! every step), so rotations of any size are represented without a chart or singularity. The
//! six tip conditions are solved by Newton with a finite-difference Jacobian, a backtracking
//! line search, and load continuation (equal load-factor steps, halved when Newton fails,
//! with a secant predictor from the last two converged steps).

#![allow(dead_code)] // not every test binary uses every function

use nalgebra::{Matrix3, Matrix6, Quaternion, Vector3, Vector6};

/// A straight or uniformly curved rod, clamped at s = 0.
#[derive(Debug, Clone)]
pub struct Rod {
    /// Arc length L.
    pub length: f64,
    /// Section compliance S (section axes).
    pub compliance: Matrix6<f64>,
    /// Initial twist/curvature k0 (section axes), constant along the rod.
    pub k0: Vector3<f64>,
    /// Root position r(0).
    pub r0: Vector3<f64>,
    /// Root section frame R(0): columns = section axes in global components.
    pub frame0: Matrix3<f64>,
}

impl Rod {
    /// Uncoupled section: compliance diag(1/EA, 1/GA2, 1/GA3, 1/GJ, 1/EI2, 1/EI3), where
    /// `None` is a rigid direction (compliance 0).
    pub fn uncoupled(length: f64, stiffness: [Option<f64>; 6]) -> Self {
        let mut s = Matrix6::zeros();
        for (i, k) in stiffness.iter().enumerate() {
            if let Some(k) = k {
                s[(i, i)] = 1.0 / k;
            }
        }
        Self {
            length,
            compliance: s,
            k0: Vector3::zeros(),
            r0: Vector3::zeros(),
            frame0: Matrix3::identity(),
        }
    }

    /// Undeformed position and frame at arc length s (closed form for constant k0):
    /// R0(s) = R(0) exp(s k0~), r0(s) = r(0) + R(0) int_0^s exp(t k0~) e1 dt.
    pub fn undeformed(&self, s: f64) -> (Vector3<f64>, Matrix3<f64>) {
        let k = self.k0;
        let a = k.norm();
        let e1 = Vector3::x();
        let kx = skew(&k);
        // int_0^s exp(t K~) dt = s I + (1 - cos a s)/a^2 K~ + (a s - sin a s)/a^3 K~^2
        let integral = if a * s < 1e-6 {
            Matrix3::identity() * s + kx * (s * s / 2.0) + kx * kx * (s * s * s / 6.0)
        } else {
            let t = a * s;
            Matrix3::identity() * s
                + kx * ((1.0 - t.cos()) / (a * a))
                + kx * kx * ((t - t.sin()) / (a * a * a))
        };
        (
            self.r0 + self.frame0 * (integral * e1),
            self.frame0 * so3_exp(&(k * s)),
        )
    }
}

/// A tip load: dead (global components) or follower (tip section components).
#[derive(Debug, Clone, Copy)]
pub struct TipLoad {
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
    pub follower: bool,
}

impl TipLoad {
    pub fn dead(force: Vector3<f64>, moment: Vector3<f64>) -> Self {
        Self {
            force,
            moment,
            follower: false,
        }
    }
    pub fn follower(force: Vector3<f64>, moment: Vector3<f64>) -> Self {
        Self {
            force,
            moment,
            follower: true,
        }
    }
}

/// Solver settings.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// RK4 steps over [0, L].
    pub rk_steps: usize,
    /// Equal load-factor steps of the continuation.
    pub load_steps: usize,
    /// How many times a failed load step may be halved.
    pub max_halvings: usize,
    /// Newton iterations per load step.
    pub max_iterations: usize,
    /// Convergence: max-norm of the scaled tip residual (forces / F, moments / (F L)).
    pub tolerance: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            rk_steps: 4000,
            load_steps: 8,
            max_halvings: 10,
            max_iterations: 40,
            tolerance: 1e-11,
        }
    }
}

/// End state of one integration.
#[derive(Debug, Clone, Copy)]
pub struct EndState {
    pub r: Vector3<f64>,
    pub frame: Matrix3<f64>,
    pub n: Vector3<f64>,
    pub m: Vector3<f64>,
    /// Unit quaternion of R(L), integrated continuously from that of R(0) (no sign flips): for
    /// a root frame of identity its scalar part is cos(phi/2) of the continuously accumulated
    /// rotation angle phi, negative once the rotation has passed a half turn (WM |c| > 4).
    pub quaternion: Quaternion<f64>,
}

/// A converged solution.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Root internal force and moment n(0), m(0) (global). Minus these are the support reactions.
    pub n0: Vector3<f64>,
    pub m0: Vector3<f64>,
    /// Tip position r(L).
    pub tip_position: Vector3<f64>,
    /// Tip section frame R(L) (columns = deformed section axes).
    pub tip_frame: Matrix3<f64>,
    /// Continuously integrated tip quaternion (see [`EndState::quaternion`]).
    pub tip_quaternion: Quaternion<f64>,
    /// Max-norm of the scaled tip residual at the end.
    pub residual: f64,
    /// Load factors of the converged continuation steps.
    pub load_path: Vec<f64>,
}

impl Solution {
    /// Active rotation from the undeformed to the deformed tip frame, R(L) R0(L)^T (global).
    pub fn tip_rotation(&self, rod: &Rod) -> Matrix3<f64> {
        self.tip_frame * rod.undeformed(rod.length).1.transpose()
    }

    /// Unit quaternion of the deformation rotation at the tip, R(L) R0(L)^T, continuous along
    /// the rod from the identity at the clamp: its scalar part is cos(phi/2) of the accumulated
    /// deformation rotation phi, negative once phi has passed a half turn (WM |c| > 4).
    pub fn deformation_quaternion(&self, rod: &Rod) -> Quaternion<f64> {
        // Undeformed tip quaternion, continuous: q(R(0)) * (cos(a/2), sin(a/2) k0/|k0|), a = |k0| L.
        let a = rod.k0.norm() * rod.length;
        let axis = if a > 0.0 {
            rod.k0.normalize()
        } else {
            Vector3::x()
        };
        let h = (0.5 * a).sin();
        let q0 = quaternion_of(&rod.frame0)
            * Quaternion::new((0.5 * a).cos(), axis[0] * h, axis[1] * h, axis[2] * h);
        // R(L) R0(L)^T; the root frame is the same in both, so q(L) q0(L)^-1 starts at +1.
        self.tip_quaternion * q0.conjugate()
    }
}

/// Skew-symmetric matrix: skew(a) b = a x b.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

/// Rotation matrix exp(phi~) (Rodrigues' formula).
pub fn so3_exp(phi: &Vector3<f64>) -> Matrix3<f64> {
    let a = phi.norm();
    let k = skew(phi);
    if a < 1e-8 {
        return Matrix3::identity() + k + k * k * 0.5;
    }
    Matrix3::identity() + k * (a.sin() / a) + k * k * ((1.0 - a.cos()) / (a * a))
}

/// Angle in [0, pi] of a rotation matrix (robust near 0 and pi).
pub fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    let s = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        )
        .norm();
    let c = 0.5 * (r.trace() - 1.0);
    s.atan2(c)
}

fn rotation_of(q: &Quaternion<f64>) -> Matrix3<f64> {
    let q = q / q.norm();
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

fn quaternion_of(r: &Matrix3<f64>) -> Quaternion<f64> {
    // Shepperd's method: pick the largest of 4 w^2, 4 x^2, 4 y^2, 4 z^2.
    let t = r.trace();
    let cands = [t, r[(0, 0)], r[(1, 1)], r[(2, 2)]];
    let (i, _) = cands
        .iter()
        .enumerate()
        .fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
    let q = match i {
        0 => {
            let w = 0.5 * (1.0 + t).sqrt();
            let f = 0.25 / w;
            Quaternion::new(
                w,
                (r[(2, 1)] - r[(1, 2)]) * f,
                (r[(0, 2)] - r[(2, 0)]) * f,
                (r[(1, 0)] - r[(0, 1)]) * f,
            )
        }
        1 => {
            let x = 0.5 * (1.0 + 2.0 * r[(0, 0)] - t).sqrt();
            let f = 0.25 / x;
            Quaternion::new(
                (r[(2, 1)] - r[(1, 2)]) * f,
                x,
                (r[(0, 1)] + r[(1, 0)]) * f,
                (r[(0, 2)] + r[(2, 0)]) * f,
            )
        }
        2 => {
            let y = 0.5 * (1.0 + 2.0 * r[(1, 1)] - t).sqrt();
            let f = 0.25 / y;
            Quaternion::new(
                (r[(0, 2)] - r[(2, 0)]) * f,
                (r[(0, 1)] + r[(1, 0)]) * f,
                y,
                (r[(1, 2)] + r[(2, 1)]) * f,
            )
        }
        _ => {
            let z = 0.5 * (1.0 + 2.0 * r[(2, 2)] - t).sqrt();
            let f = 0.25 / z;
            Quaternion::new(
                (r[(1, 0)] - r[(0, 1)]) * f,
                (r[(0, 2)] + r[(2, 0)]) * f,
                (r[(1, 2)] + r[(2, 1)]) * f,
                z,
            )
        }
    };
    q / q.norm()
}

/// State carried by the integrator: r, quaternion of R, m (n is constant).
#[derive(Clone, Copy)]
struct Y {
    r: Vector3<f64>,
    q: Quaternion<f64>,
    m: Vector3<f64>,
}

impl Y {
    fn add(&self, d: &Y, h: f64) -> Y {
        Y {
            r: self.r + d.r * h,
            q: self.q + d.q * h,
            m: self.m + d.m * h,
        }
    }
}

fn rates(rod: &Rod, n: &Vector3<f64>, y: &Y) -> Y {
    let rot = rotation_of(&y.q);
    let loads = Vector6::from_iterator(
        (rot.transpose() * n)
            .iter()
            .chain((rot.transpose() * y.m).iter())
            .copied(),
    );
    let strain = rod.compliance * loads;
    let gamma = Vector3::new(strain[0], strain[1], strain[2]);
    let big_k = rod.k0 + Vector3::new(strain[3], strain[4], strain[5]);
    let dr = rot * (Vector3::x() + gamma);
    // q' = q * (0, K) / 2 (K in section axes: right multiplication)
    let dq = y.q * Quaternion::new(0.0, big_k[0], big_k[1], big_k[2]) * 0.5;
    Y {
        r: dr,
        q: dq,
        m: -dr.cross(n),
    }
}

/// Integrate from the root with root force n0 and moment m0; optionally record the positions
/// at every step (steps + 1 points, s = i L / steps).
pub fn integrate_path(
    rod: &Rod,
    n0: &Vector3<f64>,
    m0: &Vector3<f64>,
    steps: usize,
    mut path: Option<&mut Vec<Vector3<f64>>>,
) -> EndState {
    let h = rod.length / steps as f64;
    let mut y = Y {
        r: rod.r0,
        q: quaternion_of(&rod.frame0),
        m: *m0,
    };
    if let Some(p) = path.as_deref_mut() {
        p.clear();
        p.push(y.r);
    }
    for _ in 0..steps {
        let k1 = rates(rod, n0, &y);
        let k2 = rates(rod, n0, &y.add(&k1, 0.5 * h));
        let k3 = rates(rod, n0, &y.add(&k2, 0.5 * h));
        let k4 = rates(rod, n0, &y.add(&k3, h));
        y = Y {
            r: y.r + (k1.r + k2.r * 2.0 + k3.r * 2.0 + k4.r) * (h / 6.0),
            q: y.q + (k1.q + k2.q * 2.0 + k3.q * 2.0 + k4.q) * (h / 6.0),
            m: y.m + (k1.m + k2.m * 2.0 + k3.m * 2.0 + k4.m) * (h / 6.0),
        };
        y.q /= y.q.norm();
        if let Some(p) = path.as_deref_mut() {
            p.push(y.r);
        }
    }
    EndState {
        r: y.r,
        frame: rotation_of(&y.q),
        n: *n0,
        m: y.m,
        quaternion: y.q,
    }
}

/// Integrate from the root with root force n0 and moment m0.
pub fn integrate(rod: &Rod, n0: &Vector3<f64>, m0: &Vector3<f64>, steps: usize) -> EndState {
    integrate_path(rod, n0, m0, steps, None)
}

/// Force and moment scales of a load: F = max(|P|, |M|/L), F L.
fn scales(rod: &Rod, load: &TipLoad) -> (f64, f64) {
    let f = load.force.norm().max(load.moment.norm() / rod.length);
    let f = if f > 0.0 { f } else { 1.0 };
    (f, f * rod.length)
}

/// Scaled unknowns x = (n0 / F, m0 / (F L)) and tip residual at load factor lambda.
fn residual(
    rod: &Rod,
    load: &TipLoad,
    lambda: f64,
    x: &Vector6<f64>,
    sc: (f64, f64),
    steps: usize,
) -> Vector6<f64> {
    let n0 = Vector3::new(x[0], x[1], x[2]) * sc.0;
    let m0 = Vector3::new(x[3], x[4], x[5]) * sc.1;
    let end = integrate(rod, &n0, &m0, steps);
    let (p, m) = if load.follower {
        (end.frame * load.force, end.frame * load.moment)
    } else {
        (load.force, load.moment)
    };
    let rf = (end.n - p * lambda) / sc.0;
    let rm = (end.m - m * lambda) / sc.1;
    Vector6::new(rf[0], rf[1], rf[2], rm[0], rm[1], rm[2])
}

fn newton(
    rod: &Rod,
    load: &TipLoad,
    lambda: f64,
    x: &mut Vector6<f64>,
    sc: (f64, f64),
    set: &Settings,
) -> Option<f64> {
    let mut g = residual(rod, load, lambda, x, sc, set.rk_steps);
    for _ in 0..set.max_iterations {
        let norm = g.amax();
        if !norm.is_finite() {
            return None;
        }
        if norm < set.tolerance {
            return Some(norm);
        }
        let mut jac = Matrix6::zeros();
        for j in 0..6 {
            let h = 1e-7 * (1.0 + x[j].abs());
            let mut xp = *x;
            xp[j] += h;
            let gp = residual(rod, load, lambda, &xp, sc, set.rk_steps);
            jac.set_column(j, &((gp - g) / h));
        }
        let dx = jac.lu().solve(&(-g))?;
        // Backtracking on the 2-norm of the residual.
        let mut t = 1.0;
        let g0 = g.norm();
        loop {
            let xt = *x + dx * t;
            let gt = residual(rod, load, lambda, &xt, sc, set.rk_steps);
            if gt.norm().is_finite() && (gt.norm() < g0 || t < 1.0 / 64.0) {
                *x = xt;
                g = gt;
                break;
            }
            t *= 0.5;
        }
    }
    let norm = g.amax();
    (norm < set.tolerance).then_some(norm)
}

/// Solve the cantilever under the tip load with load continuation.
pub fn solve(rod: &Rod, load: &TipLoad, set: &Settings) -> Result<Solution, String> {
    let sc = scales(rod, load);
    let mut x = Vector6::zeros();
    let mut prev: Option<(f64, Vector6<f64>)> = None;
    let mut lambda = 0.0;
    let mut step = 1.0 / set.load_steps.max(1) as f64;
    let min_step = step / 2f64.powi(set.max_halvings as i32);
    let mut path = Vec::new();
    let mut residual_norm = 0.0;
    while lambda < 1.0 - 1e-12 {
        let target = (lambda + step).min(1.0);
        // Secant predictor from the last two converged load factors.
        let predicted = match prev {
            Some((l0, x0)) if lambda > l0 => x + (x - x0) * ((target - lambda) / (lambda - l0)),
            _ => x,
        };
        let mut trial = predicted;
        let mut ok = newton(rod, load, target, &mut trial, sc, set);
        if ok.is_none() && prev.is_some() {
            trial = x;
            ok = newton(rod, load, target, &mut trial, sc, set);
        }
        match ok {
            Some(norm) => {
                prev = Some((lambda, x));
                x = trial;
                lambda = target;
                residual_norm = norm;
                path.push(lambda);
            }
            None => {
                step *= 0.5;
                if step < min_step {
                    return Err(format!(
                        "shooting: no convergence beyond load factor {lambda:.5}"
                    ));
                }
            }
        }
    }
    let n0 = Vector3::new(x[0], x[1], x[2]) * sc.0;
    let m0 = Vector3::new(x[3], x[4], x[5]) * sc.1;
    let end = integrate(rod, &n0, &m0, set.rk_steps);
    Ok(Solution {
        n0,
        m0,
        tip_position: end.r,
        tip_frame: end.frame,
        tip_quaternion: end.quaternion,
        residual: residual_norm,
        load_path: path,
    })
}

/// Positions at s = i L / rk_steps, i = 0..=rk_steps, of a solution.
pub fn shape(rod: &Rod, sol: &Solution, set: &Settings) -> Vec<Vector3<f64>> {
    let mut p = Vec::new();
    integrate_path(rod, &sol.n0, &sol.m0, set.rk_steps, Some(&mut p));
    p
}

/// The shooting solver's own checks against closed forms and published values.
#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Inextensible, shear-rigid unit rod along a1 with b2 = a2.
    fn rod(gj: f64, ei2: f64, ei3: f64) -> Rod {
        Rod::uncoupled(1.0, [None, None, None, Some(gj), Some(ei2), Some(ei3)])
    }

    fn settings(load_steps: usize) -> Settings {
        Settings {
            load_steps,
            ..Settings::default()
        }
    }

    #[test]
    fn quaternion_conversions_round_trip() {
        for phi in [
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(0.0, 0.0, PI - 1e-9),
            Vector3::new(2.9, 0.4, -0.7),
            Vector3::new(-0.1, 3.1, 0.05),
        ] {
            let r = so3_exp(&phi);
            let back = rotation_of(&quaternion_of(&r));
            assert!((back - r).norm() < 1e-14, "{phi}");
            assert!((rotation_angle(&r) - phi.norm()).abs() < 1e-7, "{phi}");
        }
    }

    #[test]
    fn pure_bending_moment_rolls_a_circular_arc_past_half_and_two_full_turns() {
        // Closed form: constant moment M about b3 gives curvature M/EI3 about b3 (b1' = k b2), a
        // circular arc of radius rho = EI/M in the a1-a2 plane: tip (rho sin phi,
        // rho (1 - cos phi), 0) with phi = L/rho, tip frame exp(phi a3~).
        let ei = 2.0;
        let r = rod(1.0, 3.0, ei);
        for phi in [1.5 * PI, 4.0 * PI] {
            let m = phi * ei; // M = phi EI / L, L = 1
            let sol = solve(
                &r,
                &TipLoad::dead(Vector3::zeros(), Vector3::new(0.0, 0.0, m)),
                &settings(4),
            )
            .unwrap();
            let rho = 1.0 / phi;
            let tip = Vector3::new(rho * phi.sin(), rho * (1.0 - phi.cos()), 0.0);
            assert!(
                (sol.tip_position - tip).norm() < 1e-10,
                "{phi}: {}",
                sol.tip_position
            );
            let rot = so3_exp(&Vector3::new(0.0, 0.0, phi));
            assert!((sol.tip_frame - rot).norm() < 1e-10);
            // A follower moment about b3 is the same load in the plane.
            let fol = solve(
                &r,
                &TipLoad::follower(Vector3::zeros(), Vector3::new(0.0, 0.0, m)),
                &settings(8),
            )
            .unwrap();
            assert!((fol.tip_position - tip).norm() < 1e-10);
        }
    }

    #[test]
    fn pure_torsion_twists_by_ml_over_gj() {
        // Closed form: twist angle phi = M L / GJ about a1, tip stays at (L, 0, 0).
        let gj = 0.7;
        let r = rod(gj, 2.0, 3.0);
        for phi in [1.3 * PI, 4.0 * PI] {
            let sol = solve(
                &r,
                &TipLoad::dead(Vector3::zeros(), Vector3::new(phi * gj, 0.0, 0.0)),
                &settings(4),
            )
            .unwrap();
            assert!((sol.tip_position - Vector3::x()).norm() < 1e-12);
            assert!((sol.tip_frame - so3_exp(&Vector3::new(phi, 0.0, 0.0))).norm() < 1e-10);
        }
    }

    #[test]
    fn small_tip_force_gives_the_linear_deflections() {
        // Euler-Bernoulli PL^3/(3EI) plus Timoshenko shear PL/GA; extension PL/EA. P L^2/EI =
        // 1e-4, so the geometric nonlinearity is O(1e-8) relative.
        let (ea, ga, ei) = (50.0, 20.0, 2.0);
        let r = Rod::uncoupled(
            1.0,
            [Some(ea), Some(ga), Some(ga), Some(1.0), Some(ei), Some(ei)],
        );
        let p = 2e-4;
        let sol = solve(
            &r,
            &TipLoad::dead(Vector3::new(0.0, 0.0, p), Vector3::zeros()),
            &settings(1),
        )
        .unwrap();
        let w = p / (3.0 * ei) + p / ga;
        assert!(
            ((sol.tip_position[2] - w) / w).abs() < 1e-6,
            "{}",
            sol.tip_position
        );
        // Reaction: n(0) = P, m(0) = -r(L) x ... for a tip force the root moment is r(L) x P.
        assert!((sol.n0 - Vector3::new(0.0, 0.0, p)).norm() < 1e-12 * p.max(1.0));
        assert!((sol.m0 - sol.tip_position.cross(&Vector3::new(0.0, 0.0, p))).norm() < 1e-13);
        let sol = solve(
            &r,
            &TipLoad::dead(Vector3::new(p, 0.0, 0.0), Vector3::zeros()),
            &settings(1),
        )
        .unwrap();
        assert!(((sol.tip_position[0] - 1.0 - p / ea) / (p / ea)).abs() < 1e-6);
    }

    #[test]
    fn dead_tip_force_matches_mattiasson_elastica() {
        // Mattiasson (1981) Table 1, inextensible cantilever under a transverse tip force,
        // P L^2/EI = 1: deflection 0.30172, shortening 0.05643; 10: 0.81061, 0.55500 (as quoted
        // in tests/validation.rs). Printed to 5 decimals.
        let r = rod(1.0, 1.0, 10.0);
        for (alpha, v, h) in [(1.0, 0.30172, 0.05643), (10.0, 0.81061, 0.55500)] {
            let sol = solve(
                &r,
                &TipLoad::dead(Vector3::new(0.0, 0.0, alpha), Vector3::zeros()),
                &settings(8),
            )
            .unwrap();
            assert!(
                (sol.tip_position[2] - v).abs() < 6e-6,
                "{}",
                sol.tip_position
            );
            assert!(
                (1.0 - sol.tip_position[0] - h).abs() < 6e-6,
                "{}",
                sol.tip_position
            );
        }
    }

    #[test]
    fn torsion_and_bending_moment_gives_the_closed_form_helix() {
        // Closed form for a transversely isotropic rod (EI2 = EI3 = EI) under a dead tip moment
        // m: m(s) = m, R(s) = exp(s m~/EI) R(0) exp(s (1/GJ - 1/EI) M1 e1~) with M1 = m . R(0) e1
        // constant, and r(s) = int_0^s exp(t m~/EI) dt R(0) e1 (a helix about m).
        let (gj, ei) = (1.0, 2.0);
        let r = rod(gj, ei, ei);
        let m = Vector3::new(3.0, 0.0, 9.0);
        let sol = solve(&r, &TipLoad::dead(Vector3::zeros(), m), &settings(8)).unwrap();
        let w = m / ei;
        let rot = so3_exp(&w) * so3_exp(&Vector3::new((1.0 / gj - 1.0 / ei) * m[0], 0.0, 0.0));
        let helix = Rod {
            k0: w,
            ..rod(gj, ei, ei)
        };
        let (tip, _) = helix.undeformed(1.0); // int_0^1 exp(t w~) dt e1
        assert!((sol.tip_frame - rot).norm() < 1e-10);
        assert!(
            (sol.tip_position - tip).norm() < 1e-10,
            "{} vs {tip}",
            sol.tip_position
        );
        assert!(rotation_angle(&rot) > 0.5 * PI);
    }

    #[test]
    fn follower_solution_is_an_equilibrium_of_the_equivalent_dead_load() {
        // Self-consistency: the follower solution with tip frame R(L) must also solve the dead
        // problem with P = R(L) P_b, M = R(L) M_b (same tip conditions).
        let r = Rod::uncoupled(1.0, [None, None, None, Some(1.0), Some(1.5), Some(4.0)]);
        let fol = TipLoad::follower(Vector3::new(0.0, 0.3, 2.0), Vector3::new(0.8, 0.0, 1.0));
        let sol = solve(&r, &fol, &settings(8)).unwrap();
        let dead = TipLoad::dead(sol.tip_frame * fol.force, sol.tip_frame * fol.moment);
        let s2 = solve(&r, &dead, &settings(8)).unwrap();
        assert!((s2.tip_position - sol.tip_position).norm() < 1e-9);
        assert!((s2.tip_frame - sol.tip_frame).norm() < 1e-9);
        assert!((sol.n0 - sol.tip_frame * fol.force).norm() < 1e-9);
    }

    #[test]
    fn curved_rod_under_small_out_of_plane_load_matches_castigliano() {
        // Linear closed form (Castigliano) for a circular-arc cantilever of radius R and angle
        // alpha, tip load P normal to its plane: at angle psi from the tip the bending moment is
        // P R sin psi and the torque P R (1 - cos psi), so the tip deflection is
        // P R^3 [(alpha/2 - sin 2alpha/4)/EI + (3 alpha/2 - 2 sin alpha + sin 2alpha/4)/GJ]
        // + P R alpha / GA. This checks the torsion-bending coupling of the initial curvature.
        let (radius, alpha) = (1.5, 1.2);
        let (gj, ei, ga) = (0.7, 2.0, 40.0);
        let mut r = Rod::uncoupled(
            radius * alpha,
            [None, Some(ga), Some(ga), Some(gj), Some(ei), Some(5.0)],
        );
        r.k0 = Vector3::new(0.0, 0.0, 1.0 / radius);
        let p = 1e-5;
        let sol = solve(
            &r,
            &TipLoad::dead(Vector3::new(0.0, 0.0, p), Vector3::zeros()),
            &settings(1),
        )
        .unwrap();
        let s2 = (2.0 * alpha).sin();
        let w = p
            * radius.powi(3)
            * ((alpha / 2.0 - s2 / 4.0) / ei + (1.5 * alpha - 2.0 * alpha.sin() + s2 / 4.0) / gj)
            + p * radius * alpha / ga;
        let u = sol.tip_position - r.undeformed(r.length).0;
        assert!(((u[2] - w) / w).abs() < 1e-6, "{} vs {w}", u[2]);
        // The out-of-plane load causes no first-order in-plane motion (second order: about
        // (w/L) w = 3e-5 w here).
        assert!(u[0].abs() + u[1].abs() < 1e-4 * w, "{u}");
    }

    #[test]
    fn unloaded_curved_rod_is_its_exact_arc_and_rk4_has_converged() {
        // Zero load: the integration reproduces the closed-form arc (undeformed geometry).
        let mut r = rod(1.0, 1.0, 1.0);
        r.k0 = Vector3::new(0.2, 0.0, PI / 4.0);
        let end = integrate(&r, &Vector3::zeros(), &Vector3::zeros(), 400);
        let (p, f) = r.undeformed(1.0);
        assert!((end.r - p).norm() < 1e-12 && (end.frame - f).norm() < 1e-12);
        // Halving the RK4 step changes a strongly nonlinear 3D solution by < 1e-12 L.
        let load = TipLoad::follower(Vector3::new(0.0, 1.0, 3.0), Vector3::new(0.5, 0.0, 0.0));
        let a = solve(
            &r,
            &load,
            &Settings {
                rk_steps: 1000,
                ..settings(8)
            },
        )
        .unwrap();
        let b = solve(
            &r,
            &load,
            &Settings {
                rk_steps: 2000,
                ..settings(8)
            },
        )
        .unwrap();
        assert!(
            (a.tip_position - b.tip_position).norm() < 1e-12,
            "{}",
            (a.tip_position - b.tip_position).norm()
        );
    }
}
