//! Cross-sectional properties: 6x6 flexibility (theory.md §2.2) and 6x6 mass matrix (§2.3).
//!
//! Order of the strain/stress measures: extension, shear 2, shear 3, torsion, flatwise bending
//! (about b2), edgewise bending (about b3). A "rigid" direction has flexibility exactly 0: the
//! mixed formulation never inverts the flexibility, so exact zeros are allowed.

use nalgebra::{Matrix3, Matrix6, Vector3};

/// Why a section is rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SectionError {
    /// A stiffness, the mass per length or a diagonal inertia is not positive and finite.
    #[error("{what} must be positive (got {value})")]
    NotPositive {
        /// Name of the property, e.g. "GJ" or "i22".
        what: &'static str,
        /// The rejected value (SI units of that property).
        value: f64,
    },
    /// The torsion/edgewise coupling ψ of eq. (2.2) is NaN or has |ψ| >= 1 (holds the value).
    #[error("the torsion/edgewise coupling psi must satisfy |psi| < 1 (got {0})")]
    CouplingOutOfRange(f64),
    /// A 6x6 matrix is not symmetric to a relative tolerance of 1e-9.
    #[error(
        "the 6x6 {what} matrix is not symmetric (entry ({row},{col}) differs from ({col},{row}))"
    )]
    NotSymmetric {
        /// Which matrix: "compliance", "stiffness" or "mass".
        what: &'static str,
        /// Row of the first asymmetric entry found (0-based, lower triangle).
        row: usize,
        /// Column of that entry (0-based, `col < row`).
        col: usize,
    },
    /// A 6x6 matrix fails its definiteness test (flexibility: semi-definite; stiffness and mass:
    /// definite).
    #[error("the 6x6 {what} matrix is not positive {kind}")]
    NotPositiveDefinite {
        /// Which matrix: "compliance", "stiffness" or "mass".
        what: &'static str,
        /// The test that failed: "definite" or "semi-definite".
        kind: &'static str,
    },
}

/// Sectional stiffness shorthand for an uncoupled section plus the torsion/edgewise coupling.
///
/// `None` for `ea`, `ga2`, `ga3` means rigid (zero flexibility).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stiffness {
    /// Axial stiffness EA [N]; `None` = rigid.
    pub ea: Option<f64>,
    /// Shear stiffness GA2 [N]; `None` = rigid.
    pub ga2: Option<f64>,
    /// Shear stiffness GA3 [N]; `None` = rigid.
    pub ga3: Option<f64>,
    /// Torsional stiffness GJ [N m^2].
    pub gj: f64,
    /// Flatwise bending stiffness EI2 (about b2) [N m^2].
    pub ei2: f64,
    /// Edgewise bending stiffness EI3 (about b3) [N m^2].
    pub ei3: f64,
    /// Torsion/edgewise coupling on the *flexibility*, eq. (2.2): S46 = psi / sqrt(GJ EI3),
    /// S44 = 1/GJ, S66 = 1/EI3 (the paper's definition, Fig. 8). |psi| < 1.
    pub psi: f64,
}

/// Sectional inertia: mass per length, c.g. offset and inertias about the mass centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass per unit length mu [kg/m].
    pub mu: f64,
    /// Mass-centre offset from the reference axis (xi2 toward the leading edge, xi3 up), b-components [m].
    pub cg: [f64; 2],
    /// Mass moments of inertia per unit length about the mass centre, b-components [kg m]:
    /// i11 (torsion), i22 (flatwise rotary), i33 (edgewise rotary), i23 (product).
    pub i11: f64,
    /// Flatwise rotary inertia per unit length about b2 through the mass centre [kg m].
    pub i22: f64,
    /// Edgewise rotary inertia per unit length about b3 through the mass centre [kg m].
    pub i33: f64,
    /// Product of inertia per unit length in the b2-b3 plane [kg m]; enters the inertia matrix
    /// as -i23 in its (2,3) and (3,2) entries. 0 for a section symmetric about b2 or b3.
    pub i23: f64,
}

/// One cross-section: flexibility S (= K^-1) and mass matrix M, both 6x6 in b-components.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Flexibility matrix S, eq. (2.1).
    pub compliance: Matrix6<f64>,
    /// Mass matrix about the reference point, eq. (2.3).
    pub mass: Matrix6<f64>,
}

fn check_symmetric(m: &Matrix6<f64>, what: &'static str) -> Result<(), SectionError> {
    for i in 0..6 {
        for j in 0..i {
            let scale = m[(i, i)].abs().max(m[(j, j)].abs()).max(f64::MIN_POSITIVE);
            if (m[(i, j)] - m[(j, i)]).abs() > 1e-9 * scale.max(m[(i, j)].abs()) {
                return Err(SectionError::NotSymmetric {
                    what,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// Positive semi-definite test by symmetric eigenvalues (zero allowed: rigid directions).
fn check_semidefinite(m: &Matrix6<f64>, what: &'static str) -> Result<(), SectionError> {
    let eig = m.symmetric_eigenvalues();
    let scale = eig.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    if eig.iter().any(|&e| e < -1e-12 * scale) || scale == 0.0 {
        return Err(SectionError::NotPositiveDefinite {
            what,
            kind: "semi-definite",
        });
    }
    Ok(())
}

impl Section {
    /// Section from a flexibility matrix S (zeros allowed for rigid directions) and a mass matrix.
    pub fn from_compliance(
        compliance: Matrix6<f64>,
        mass: Matrix6<f64>,
    ) -> Result<Self, SectionError> {
        check_symmetric(&compliance, "compliance")?;
        check_semidefinite(&compliance, "compliance")?;
        check_symmetric(&mass, "mass")?;
        if mass.cholesky().is_none() {
            return Err(SectionError::NotPositiveDefinite {
                what: "mass",
                kind: "definite",
            });
        }
        Ok(Self { compliance, mass })
    }

    /// Section from a 6x6 stiffness matrix K (must be positive definite; S = K^-1).
    pub fn from_stiffness(
        stiffness: Matrix6<f64>,
        mass: Matrix6<f64>,
    ) -> Result<Self, SectionError> {
        check_symmetric(&stiffness, "stiffness")?;
        let chol = stiffness
            .cholesky()
            .ok_or(SectionError::NotPositiveDefinite {
                what: "stiffness",
                kind: "definite",
            })?;
        let s = chol.inverse();
        Self::from_compliance(0.5 * (s + s.transpose()), mass)
    }

    /// Section from the stiffness shorthand and the inertia description.
    pub fn from_properties(k: &Stiffness, m: &Inertia) -> Result<Self, SectionError> {
        Self::from_compliance(k.compliance()?, m.mass_matrix()?)
    }
}

impl Stiffness {
    /// Flexibility matrix, eq. (2.1)-(2.2).
    pub fn compliance(&self) -> Result<Matrix6<f64>, SectionError> {
        let flex = |v: Option<f64>, what| match v {
            None => Ok(0.0),
            Some(x) if x > 0.0 && x.is_finite() => Ok(1.0 / x),
            Some(x) => Err(SectionError::NotPositive { what, value: x }),
        };
        let mut s = Matrix6::zeros();
        s[(0, 0)] = flex(self.ea, "EA")?;
        s[(1, 1)] = flex(self.ga2, "GA2")?;
        s[(2, 2)] = flex(self.ga3, "GA3")?;
        s[(3, 3)] = flex(Some(self.gj), "GJ")?;
        s[(4, 4)] = flex(Some(self.ei2), "EI2")?;
        s[(5, 5)] = flex(Some(self.ei3), "EI3")?;
        if self.psi.is_nan() || self.psi.abs() >= 1.0 {
            return Err(SectionError::CouplingOutOfRange(self.psi));
        }
        let s46 = self.psi * (s[(3, 3)] * s[(5, 5)]).sqrt();
        s[(3, 5)] = s46;
        s[(5, 3)] = s46;
        Ok(s)
    }
}

impl Inertia {
    /// Mass matrix about the reference point, eq. (2.3), with the parallel-axis terms of the c.g. offset.
    pub fn mass_matrix(&self) -> Result<Matrix6<f64>, SectionError> {
        if self.mu.is_nan() || self.mu <= 0.0 || self.mu.is_infinite() {
            return Err(SectionError::NotPositive {
                what: "mass per length mu",
                value: self.mu,
            });
        }
        for (what, v) in [("i11", self.i11), ("i22", self.i22), ("i33", self.i33)] {
            if v.is_nan() || v <= 0.0 || v.is_infinite() {
                return Err(SectionError::NotPositive { what, value: v });
            }
        }
        let xi = Vector3::new(0.0, self.cg[0], self.cg[1]);
        let i_cg = Matrix3::new(
            self.i11, 0.0, 0.0, 0.0, self.i22, -self.i23, 0.0, -self.i23, self.i33,
        );
        let mass = rigid_body_mass(self.mu, &xi, &i_cg);
        if mass.cholesky().is_none() {
            return Err(SectionError::NotPositiveDefinite {
                what: "mass",
                kind: "definite",
            });
        }
        Ok(mass)
    }
}

/// 6x6 mass matrix of a body of mass `m` whose mass centre sits at `eta` from the reference point,
/// with inertia `j_cg` about its own mass centre: [[m I, -m eta~], [m eta~, j_cg - m eta~ eta~]] (§2.3, §3.4).
pub fn rigid_body_mass(m: f64, eta: &Vector3<f64>, j_cg: &Matrix3<f64>) -> Matrix6<f64> {
    let e = eta.cross_matrix();
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * m));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-m * e));
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(m * e));
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(j_cg - m * e * e));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hale() -> Stiffness {
        Stiffness {
            ea: None,
            ga2: None,
            ga3: None,
            gj: 1e4,
            ei2: 2e4,
            ei3: 4e6,
            psi: 0.2,
        }
    }

    #[test]
    fn coupled_stiffness_block_matches_closed_form() {
        // theory.md eq. after (2.2): K44 = GJ/(1-psi^2), K46 = -psi sqrt(GJ EI3)/(1-psi^2).
        let s = hale().compliance().unwrap();
        let blk = nalgebra::Matrix2::new(s[(3, 3)], s[(3, 5)], s[(5, 3)], s[(5, 5)]);
        let k = blk.try_inverse().unwrap();
        let (gj, ei3, psi): (f64, f64, f64) = (1e4, 4e6, 0.2);
        assert!((k[(0, 0)] - gj / (1.0 - psi * psi)).abs() < 1e-8 * gj);
        assert!((k[(0, 1)] + psi * (gj * ei3).sqrt() / (1.0 - psi * psi)).abs() < 1e-8 * gj);
        assert!((k[(1, 1)] - ei3 / (1.0 - psi * psi)).abs() < 1e-8 * ei3);
    }

    #[test]
    fn rejects_bad_sections() {
        let mut k = hale();
        k.psi = 1.0;
        assert_eq!(k.compliance(), Err(SectionError::CouplingOutOfRange(1.0)));
        k.psi = 0.0;
        k.gj = -1.0;
        assert!(matches!(
            k.compliance(),
            Err(SectionError::NotPositive { what: "GJ", .. })
        ));
        let m = Inertia {
            mu: 0.0,
            cg: [0.0, 0.0],
            i11: 0.1,
            i22: 1e-3,
            i33: 0.099,
            i23: 0.0,
        };
        assert!(m.mass_matrix().is_err());
        let mut ks = Matrix6::identity();
        ks[(0, 1)] = 0.5;
        assert!(matches!(
            Section::from_stiffness(ks, Matrix6::identity()),
            Err(SectionError::NotSymmetric { .. })
        ));
    }

    #[test]
    fn parallel_axis_mass_matrix() {
        // A point mass m at eta: the 6x6 matrix is m [I, -eta~; eta~, -eta~ eta~] (kinetic energy of a point).
        let eta = Vector3::new(0.0, 0.3, -0.1);
        let m = rigid_body_mass(2.0, &eta, &Matrix3::zeros());
        let v = nalgebra::Vector6::new(0.1, 0.2, -0.3, 0.5, -0.4, 0.7);
        let vel = Vector3::new(v[0], v[1], v[2]) + Vector3::new(v[3], v[4], v[5]).cross(&eta);
        let ke = 0.5 * (v.transpose() * m * v)[0];
        assert!((ke - 0.5 * 2.0 * vel.norm_squared()).abs() < 1e-14);
    }
}
