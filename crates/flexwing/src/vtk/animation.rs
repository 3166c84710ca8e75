//! A mode shape as an animation over one period.

use nalgebra::Vector3;
use num_complex::Complex64;

use super::ribbon::{Mismatch, Ribbon};
use super::xml::FieldValue;
use crate::system::System;

/// How a mode is animated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnimationParams {
    /// Frames over one period (phases 2πk/N, k = 0..N−1).
    pub phases: usize,
    /// Largest node displacement amplitude as a fraction of [`Ribbon::span`].
    pub span_fraction: f64,
    /// Largest amplitude of the node rotation parameters [rad] (≈ the rotation angle); the
    /// smaller of the two scales is taken, so a torsion mode twists at most this much.
    pub max_rotation: f64,
}

impl Default for AnimationParams {
    /// 24 phases; a tenth of the span, or 0.35 rad (20°) of rotation.
    fn default() -> Self {
        Self {
            phases: 24,
            span_fraction: 0.1,
            max_rotation: 0.35,
        }
    }
}

/// A mode over one period: states x0 + s Re(v e^{iφ}) at the phases φ.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeAnimation {
    /// The factor s applied to the eigenvector v.
    pub scale: f64,
    /// Largest displacement amplitude of a node over the period [m].
    pub peak_displacement: f64,
    /// Largest amplitude of a node's rotation parameters over the period.
    pub peak_rotation: f64,
    /// The eigenvalue of the mode [1/s].
    pub eigenvalue: Complex64,
    /// Per frame: phase φ [rad], time [s] (φ/ω, or φ/2π for a real root, ω = 0) and the
    /// scaled state.
    pub frames: Vec<(f64, f64, Vec<f64>)>,
    /// The scaled mode s·v at the node of each ribbon point: displacement (real, imaginary
    /// part) [m] and rotation parameters (real, imaginary part), a-components.
    pub shape: [Vec<Vector3<f64>>; 4],
}

impl ModeAnimation {
    /// Names of the four [`ModeAnimation::shape`] fields.
    pub const SHAPE_NAMES: [&'static str; 4] =
        ["mode_u_re", "mode_u_im", "mode_theta_re", "mode_theta_im"];

    /// The field data of frame `k`: `TimeValue`, `phase_rad`, `mode_scale`,
    /// `eigenvalue` (re, im), `peak_displacement_m`, `peak_rotation`.
    pub fn field_data(&self, k: usize) -> Vec<FieldValue> {
        let (phase, time, _) = &self.frames[k];
        vec![
            FieldValue::new("TimeValue", &[*time]),
            FieldValue::new("phase_rad", &[*phase]),
            FieldValue::new("mode_scale", &[self.scale]),
            FieldValue::new("eigenvalue", &[self.eigenvalue.re, self.eigenvalue.im]),
            FieldValue::new("peak_displacement_m", &[self.peak_displacement]),
            FieldValue::new("peak_rotation", &[self.peak_rotation]),
        ]
    }
}

/// Largest |a cos φ − b sin φ| over φ: the amplitude of the real motion Re((a + ib) e^{iφ}).
fn peak(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let (aa, bb, ab) = (a.norm_squared(), b.norm_squared(), a.dot(b));
    let half = 0.5 * (aa - bb);
    (0.5 * (aa + bb) + (half * half + ab * ab).sqrt())
        .max(0.0)
        .sqrt()
}

/// The animation of the mode `vector` (scaled state space) with `eigenvalue` about the scaled
/// steady state `x0` of `system`: scaled so that the largest node displacement amplitude is
/// `span_fraction` of the ribbon's span, or the largest rotation amplitude `max_rotation`,
/// whichever is smaller (a mode that moves no node gets the scale 0).
pub fn mode_animation(
    ribbon: &Ribbon,
    system: &System,
    x0: &[f64],
    vector: &[Complex64],
    eigenvalue: Complex64,
    params: &AnimationParams,
) -> Result<ModeAnimation, Mismatch> {
    // The same checks as a state: counts and lengths.
    ribbon.state(system, x0)?;
    if vector.len() != x0.len() {
        return Err(Mismatch {
            what: "unknowns (mode vector length)",
            ribbon: x0.len(),
            system: vector.len(),
        });
    }
    let re: Vec<f64> = vector.iter().map(|c| c.re).collect();
    let im: Vec<f64> = vector.iter().map(|c| c.im).collect();
    let nodes: Vec<_> = (0..system.n_nodes())
        .map(|j| (system.node_state(&re, j), system.node_state(&im, j)))
        .collect();
    let (mut du, mut dth) = (0.0_f64, 0.0_f64);
    for (a, b) in &nodes {
        du = du.max(peak(&a.u, &b.u));
        dth = dth.max(peak(&a.theta, &b.theta));
    }
    let mut scale = f64::INFINITY;
    if du > 0.0 {
        scale = scale.min(params.span_fraction * ribbon.span() / du);
    }
    if dth > 0.0 {
        scale = scale.min(params.max_rotation / dth);
    }
    if !scale.is_finite() {
        scale = 0.0;
    }
    let omega = eigenvalue.im.abs();
    let frames = (0..params.phases)
        .map(|k| {
            let phase = 2.0 * std::f64::consts::PI * k as f64 / params.phases as f64;
            let time = if omega > 0.0 {
                phase / omega
            } else {
                phase / (2.0 * std::f64::consts::PI)
            };
            let (c, s) = (phase.cos(), phase.sin());
            let x: Vec<f64> = x0
                .iter()
                .zip(&re)
                .zip(&im)
                .map(|((x, a), b)| x + scale * (a * c - b * s))
                .collect();
            (phase, time, x)
        })
        .collect();
    let at_points =
        |f: &dyn Fn(usize) -> Vector3<f64>| ribbon.nodes.iter().map(|&j| f(j)).collect();
    let shape = [
        at_points(&|j| nodes[j].0.u * scale),
        at_points(&|j| nodes[j].1.u * scale),
        at_points(&|j| nodes[j].0.theta * scale),
        at_points(&|j| nodes[j].1.theta * scale),
    ];
    Ok(ModeAnimation {
        scale,
        peak_displacement: du * scale,
        peak_rotation: dth * scale,
        eigenvalue,
        frames,
        shape,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_is_the_amplitude_of_the_real_motion() {
        let a = Vector3::new(1.0, 2.0, 0.5);
        let b = Vector3::new(-0.3, 0.7, 1.1);
        let sampled = (0..100_000)
            .map(|k| {
                let p = 2.0 * std::f64::consts::PI * k as f64 / 100_000.0;
                (a * p.cos() - b * p.sin()).norm()
            })
            .fold(0.0_f64, f64::max);
        // The sampled maximum is below the true one by at most O(step^2).
        assert!(
            (peak(&a, &b) - sampled).abs() < 1e-8,
            "{}",
            peak(&a, &b) - sampled
        );
        // A real vector: its norm.
        assert_eq!(peak(&Vector3::new(3.0, 4.0, 0.0), &Vector3::zeros()), 5.0);
    }
}
