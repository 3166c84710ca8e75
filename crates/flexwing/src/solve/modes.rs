//! Natural modes about the undeformed or a deformed steady state (theory.md §7.1-7.2), their
//! classification and mode tracking by the modal assurance criterion (§7.3).

use nalgebra::Vector3;
use num_complex::Complex64;

use crate::eigen::{eigen_near, Eigenpair, Pencil};
use crate::error::SolveError;
use crate::system::{Inputs, System};

/// Dominant character of a beam mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum ModeKind {
    /// Bending out of the chord plane (along b3).
    Flatwise,
    /// Bending in the chord plane (along b2).
    Edgewise,
    /// Twist about b1.
    Torsion,
    /// Stretching along b1.
    Axial,
}

impl ModeKind {
    /// Lower-case name, e.g. "flatwise" (used in mode descriptions).
    pub fn name(self) -> &'static str {
        match self {
            Self::Flatwise => "flatwise",
            Self::Edgewise => "edgewise",
            Self::Torsion => "torsion",
            Self::Axial => "axial",
        }
    }

    /// The kinds in the order of [`Mode::participation`].
    pub const ALL: [ModeKind; 4] = [Self::Flatwise, Self::Edgewise, Self::Torsion, Self::Axial];
}

/// A short name of a mode from its participation fractions: the dominant kind, and the second
/// one after a slash when it holds at least a fifth (e.g. "edgewise/torsion" for the coupled
/// mode of a bent wing).
pub fn describe_participation(participation: &[f64; 4]) -> String {
    let mut order = [0usize, 1, 2, 3];
    order.sort_by(|&a, &b| participation[b].total_cmp(&participation[a]));
    let first = ModeKind::ALL[order[0]].name();
    if participation[order[1]] >= 0.2 {
        format!("{first}/{}", ModeKind::ALL[order[1]].name())
    } else {
        first.to_string()
    }
}

/// One vibration mode.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Eigenvalue s [1/s].
    pub eigenvalue: Complex64,
    /// Damped frequency Im(s) [rad/s].
    pub frequency: f64,
    /// Dominant kind: the largest entry of `participation`.
    pub kind: ModeKind,
    /// Fractions of the modal "energy" in flatwise, edgewise, torsion, axial motion (sum 1).
    pub participation: [f64; 4],
    /// Real mode shape at every node: displacement (a) and rotation parameters (a), normalised
    /// to a largest displacement-or-rotation entry of 1. Zero at clamped nodes.
    pub node_shapes: Vec<[f64; 6]>,
    /// Complex eigenvector (scaled state space), for tracking.
    pub vector: Vec<Complex64>,
}

/// Modes of a system about the scaled steady state `x` at its own operating point
/// ([`System::operating_point`]): see [`modes_at`].
pub fn modes(system: &System, x: &[f64], count: usize) -> Result<Vec<Mode>, SolveError> {
    modes_at(system, system.operating_point(), x, count)
}

/// Modes of a system about the scaled steady state `x` at `inputs`, lowest `count`
/// oscillatory modes (Im s > 0), sorted by frequency.
///
/// With airloads, the real aerodynamic lag roots of the inflow states crowd the origin; the
/// number of roots requested grows until `count` oscillatory ones are among them. The roots of
/// the ONERA stall law (one pair per stalled element) are among them: see [`stall_states`].
pub fn modes_at(
    system: &System,
    inputs: &Inputs,
    x: &[f64],
    count: usize,
) -> Result<Vec<Mode>, SolveError> {
    let pencil = Pencil::at_steady_state(system, x, inputs)?;
    // The finite eigenvalues are at most the differential unknowns (the rank of B).
    let differential = crate::transient::differential_unknowns(system)
        .iter()
        .filter(|&&d| d)
        .count();
    let most = system.len().saturating_sub(2).min(differential);
    if 2 * count > most {
        return Err(SolveError::Eigen(format!(
            "{count} modes asked for, but the model has at most {} (it has {differential} \
             differential unknowns): refine the mesh or ask for fewer",
            most / 2
        )));
    }
    let mut wanted = (2 * count + 6).min(most);
    let mut shrunk = false;
    loop {
        let pairs = match eigen_near(&pencil, Complex64::new(0.0, 0.0), wanted) {
            Ok(p) => p,
            // A small model has fewer finite roots than the margin asks for (rigid EA and GA
            // make some infinite): ask once for just the pairs needed.
            Err(_) if wanted > 2 * count && !shrunk => {
                shrunk = true;
                wanted = 2 * count;
                continue;
            }
            Err(e) => return Err(e),
        };
        let mut out: Vec<Mode> = pairs
            .into_iter()
            .filter(|p| p.value.im > 1e-8 * p.value.norm().max(1e-12))
            .map(|p| describe(system, p))
            .collect();
        out.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
        if out.len() >= count {
            out.truncate(count);
            return Ok(out);
        }
        if wanted >= most
            || wanted >= 2 * count + 6 + 4 * system.n_inflow() + 2 * stall_states(system)
        {
            return Err(SolveError::Eigen(format!(
                "found {} oscillatory modes, {count} requested",
                out.len()
            )));
        }
        wanted = (2 * wanted).min(most);
    }
}

/// Number of ONERA stall states (two per stalled element). Each pair adds a root among the
/// lowest (the stall law, s² + a (V/b) s + r (V/b)² = 0, 10.6 rad/s on the Patil wing at
/// 34 m/s): a search for the lowest modes of the structure asks for as many more.
pub fn stall_states(system: &System) -> usize {
    system
        .layout()
        .blocks()
        .iter()
        .filter(|b| {
            matches!(&b.kind, crate::system::layout::BlockKind::Other { owner, .. }
                if owner.starts_with(crate::aero::stall::COMPONENT_NAME))
        })
        .map(|b| b.range.len())
        .sum()
}

/// The real roots s > 0 of the pencil about the steady state `x` at `inputs` (largest first):
/// a statically unstable equilibrium (a buckled column held straight, a wing past
/// divergence) has one, and [`modes_at`], which lists oscillatory modes, does not show it.
/// Found among the roots nearest zero; roots that are almost all inflow (aerodynamic lag) are
/// left out.
pub fn unstable_real_roots_at(
    system: &System,
    inputs: &Inputs,
    x: &[f64],
) -> Result<Vec<Mode>, SolveError> {
    let pencil = Pencil::at_steady_state(system, x, inputs)?;
    let wanted = 8.min(system.len().saturating_sub(2)).max(1);
    let pairs = eigen_near(&pencil, Complex64::new(0.0, 0.0), wanted)?;
    let mut out: Vec<Mode> = pairs
        .into_iter()
        .filter(|p| is_real(p.value) && p.value.re > 1e-8 * (1.0 + p.value.norm()))
        .filter(|p| moves_the_structure(system, &p.vector))
        .map(|p| describe(system, p))
        .collect();
    out.sort_by(|a, b| b.eigenvalue.re.total_cmp(&a.eigenvalue.re));
    Ok(out)
}

/// True if an eigenvalue is real to round-off (|Im s| ≤ 1e-8 (1 + |Re s|)).
pub(crate) fn is_real(s: Complex64) -> bool {
    s.im.abs() <= 1e-8 * (1.0 + s.re.abs())
}

/// True if at least 1 % of an eigenvector (its squared norm) is element motion: real roots that
/// are almost all inflow (the aerodynamic lag roots, always stable) are not divergence or
/// buckling candidates, and their MAC on the motion would be noise.
pub(crate) fn moves_the_structure(system: &System, v: &[Complex64]) -> bool {
    let total: f64 = v.iter().map(|c| c.norm_sqr()).sum();
    let motion: f64 = system
        .layout()
        .element_motion_indices()
        .map(|i| v[i].norm_sqr())
        .sum();
    motion >= 0.01 * total
}

/// The entry of largest modulus (zero if there is none).
pub(crate) fn largest_entry(entries: impl Iterator<Item = Complex64>) -> Complex64 {
    entries.fold(Complex64::new(0.0, 0.0), |m, v| {
        if v.norm() > m.norm() {
            v
        } else {
            m
        }
    })
}

/// The unit factor that turns `big` real and positive (1 for zero).
pub(crate) fn phase_making_real(big: Complex64) -> Complex64 {
    if big.norm() > 0.0 {
        big.conj() / big.norm()
    } else {
        Complex64::new(1.0, 0.0)
    }
}

pub(crate) fn describe(system: &System, p: Eigenpair) -> Mode {
    let layout = system.layout();
    let ne = system.n_elements();
    // Rotate the eigenvector so that its largest node entry is real.
    let node_entries: Vec<[Complex64; 6]> = (0..system.n_nodes())
        .map(|j| match layout.node(j).displacement() {
            Some(o) => std::array::from_fn(|k| p.vector[o + k]),
            None => [Complex64::new(0.0, 0.0); 6],
        })
        .collect();
    let big = largest_entry(node_entries.iter().flatten().copied());
    let phase = phase_making_real(big);
    let scale = if big.norm() > 0.0 {
        1.0 / big.norm()
    } else {
        1.0
    };
    let node_shapes: Vec<[f64; 6]> = node_entries
        .iter()
        .map(|e| std::array::from_fn(|k| (e[k] * phase).re * scale))
        .collect();
    // Participation: element displacements/rotations in the element's own frame b.
    let mut part = [0.0; 4];
    for e in 0..ne {
        let st = |o: usize| Vector3::new(p.vector[o], p.vector[o + 1], p.vector[o + 2]);
        let block = layout.element(e);
        let cba = system
            .element_frame(e)
            .transpose()
            .map(|v| Complex64::new(v, 0.0));
        let u = cba * st(block.u());
        let th = cba * st(block.theta());
        let r2 = system.element_gyration_radius_sq(e);
        part[0] += u[2].norm_sqr();
        part[1] += u[1].norm_sqr();
        part[2] += th[0].norm_sqr() * r2;
        part[3] += u[0].norm_sqr();
    }
    let total: f64 = part.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    part.iter_mut().for_each(|v| *v /= total);
    let kinds = [
        ModeKind::Flatwise,
        ModeKind::Edgewise,
        ModeKind::Torsion,
        ModeKind::Axial,
    ];
    let imax = (0..4)
        .max_by(|&a, &b| part[a].total_cmp(&part[b]))
        .unwrap_or(0);
    Mode {
        eigenvalue: p.value,
        frequency: p.value.im,
        kind: kinds[imax],
        participation: part,
        node_shapes,
        vector: p.vector,
    }
}

/// Modal assurance criterion |a^H b|^2 / (|a|^2 |b|^2) on the element displacements and rotations.
pub fn mac(system: &System, a: &[Complex64], b: &[Complex64]) -> f64 {
    let (mut ab, mut aa, mut bb) = (Complex64::new(0.0, 0.0), 0.0, 0.0);
    for i in system.layout().element_motion_indices() {
        let (x, y) = (a[i], b[i]);
        ab += x.conj() * y;
        aa += x.norm_sqr();
        bb += y.norm_sqr();
    }
    if aa == 0.0 || bb == 0.0 {
        return 0.0;
    }
    ab.norm_sqr() / (aa * bb)
}

/// Assign each previous mode to the new mode it correlates with best (greedy on MAC, highest
/// pairs first). Returns, for each previous mode, the index of its successor in `new`.
pub fn track(system: &System, previous: &[Mode], new: &[Mode]) -> Vec<Option<usize>> {
    let mut pairs = Vec::new();
    for (i, p) in previous.iter().enumerate() {
        for (j, q) in new.iter().enumerate() {
            // MAC first; frequency proximity breaks near-ties.
            let closeness =
                1.0 / (1.0 + (p.frequency - q.frequency).abs() / p.frequency.abs().max(1e-9));
            pairs.push((mac(system, &p.vector, &q.vector) + 1e-3 * closeness, i, j));
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut out = vec![None; previous.len()];
    let mut used = vec![false; new.len()];
    for (_, i, j) in pairs {
        if out[i].is_none() && !used[j] {
            out[i] = Some(j);
            used[j] = true;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coupled_modes_name_both_kinds() {
        assert_eq!(describe_participation(&[0.98, 0.01, 0.0, 0.01]), "flatwise");
        assert_eq!(
            describe_participation(&[0.0, 0.75, 0.25, 0.0]),
            "edgewise/torsion"
        );
        assert_eq!(describe_participation(&[0.0, 0.19, 0.81, 0.0]), "torsion");
    }
}
