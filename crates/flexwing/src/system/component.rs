//! Components: the pieces of physics a system is assembled from (theory.md §3.6-3.8).
//!
//! A component owns some equations and may own states; it reads any states of the layout and adds
//! into any rows. The beam element, the node conditions (supports and concentrated loads) and the
//! Peters airloads are components; so will be ONERA stall, rigid-body flight, trim constraints
//! and gusts. The system's residual is the sum of its components' contributions, and its
//! Jacobians the sum of theirs: assembly is one loop over components.
//!
//! Components work in physical units. The system converts: a component reads physical unknowns
//! through a [`StateView`], adds physical residuals through [`Rows`], and emits physical
//! derivatives into a [`JacobianSink`]; the column and row scales of the layout (theory.md §3.8)
//! are applied by the system.
//!
//! To add a component: implement [`Component`] (its residual generic over the scalar type, so that
//! complex-step derivatives check its analytic Jacobian) and hand it to
//! [`crate::system::SystemBuilder::component`]. Nothing in the system or the solvers changes.

use nalgebra::Vector3;
use num_complex::Complex64;

use crate::error::ModelError;
use crate::scalar::{Dual, Scalar};
use crate::system::inputs::Inputs;
use crate::system::layout::LayoutBuilder;

/// Read access to the physical unknowns (or their rates) of the whole system.
#[derive(Clone, Copy)]
pub struct StateView<'a, T> {
    stored: &'a [T],
    scale: &'a [f64],
}

impl<'a, T: Scalar> StateView<'a, T> {
    pub(crate) fn new(stored: &'a [T], scale: &'a [f64]) -> Self {
        debug_assert_eq!(stored.len(), scale.len());
        Self { stored, scale }
    }

    /// Physical value of unknown `i`.
    #[inline]
    pub fn get(&self, i: usize) -> T {
        self.stored[i] * T::of(self.scale[i])
    }

    /// Physical 3-vector of unknowns `i..i+3`.
    #[inline]
    pub fn vec3(&self, i: usize) -> Vector3<T> {
        Vector3::new(self.get(i), self.get(i + 1), self.get(i + 2))
    }

    /// Physical values of unknowns `start..start+N`.
    #[inline]
    pub fn gather<const N: usize>(&self, start: usize) -> [T; N] {
        std::array::from_fn(|k| self.get(start + k))
    }

    /// Physical values of the unknowns in `range`, into `out`.
    #[inline]
    pub fn gather_into(&self, start: usize, out: &mut [T]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.get(start + k);
        }
    }
}

/// Write access to the physical residual of the whole system: components add into it.
pub struct Rows<'a, T> {
    r: &'a mut [T],
}

impl<'a, T: Scalar> Rows<'a, T> {
    pub(crate) fn new(r: &'a mut [T]) -> Self {
        Self { r }
    }

    /// Add `v` to equation `i`.
    #[inline]
    pub fn add(&mut self, i: usize, v: T) {
        self.r[i] += v;
    }

    /// Add a 3-vector to equations `i..i+3`.
    #[inline]
    pub fn add_vec3(&mut self, i: usize, v: &Vector3<T>) {
        for k in 0..3 {
            self.r[i + k] += v[k];
        }
    }

    /// Add `values` to equations `start..start+values.len()`.
    #[inline]
    pub fn add_slice(&mut self, start: usize, values: &[T]) {
        for (o, v) in self.r[start..start + values.len()].iter_mut().zip(values) {
            *o += *v;
        }
    }
}

/// A sparse (row, column) pattern, in the order the entries are emitted.
pub type Pattern = Vec<(usize, usize)>;

enum SinkMode<'a> {
    /// Record the pattern (once, when the system is built).
    Pattern {
        a: &'a mut Pattern,
        b: &'a mut Pattern,
    },
    /// Fill the value slots, in pattern order, scaled.
    Values {
        a: &'a mut Vec<f64>,
        b: Option<&'a mut Vec<f64>>,
        row_scale: &'a [f64],
        col_scale: &'a [f64],
    },
}

/// Receives the Jacobian entries of the components: physical derivatives of physical residuals.
///
/// The value slots of the assembled sparse matrices are fixed when the system is built: a
/// component must emit the same entries in the same order at every call, whatever the values
/// (emit a zero rather than skip an entry). A repeated (row, column) pair is summed.
pub struct JacobianSink<'a> {
    mode: SinkMode<'a>,
}

impl<'a> JacobianSink<'a> {
    pub(crate) fn pattern(a: &'a mut Pattern, b: &'a mut Pattern) -> Self {
        Self {
            mode: SinkMode::Pattern { a, b },
        }
    }

    pub(crate) fn values(
        a: &'a mut Vec<f64>,
        b: Option<&'a mut Vec<f64>>,
        row_scale: &'a [f64],
        col_scale: &'a [f64],
    ) -> Self {
        Self {
            mode: SinkMode::Values {
                a,
                b,
                row_scale,
                col_scale,
            },
        }
    }

    /// ∂R_row/∂x_col.
    #[inline]
    pub fn dx(&mut self, row: usize, col: usize, value: f64) {
        match &mut self.mode {
            SinkMode::Pattern { a, .. } => a.push((row, col)),
            SinkMode::Values {
                a,
                row_scale,
                col_scale,
                ..
            } => a.push(value * col_scale[col] * row_scale[row]),
        }
    }

    /// ∂R_row/∂ẋ_col.
    #[inline]
    pub fn dxdot(&mut self, row: usize, col: usize, value: f64) {
        match &mut self.mode {
            SinkMode::Pattern { b, .. } => b.push((row, col)),
            SinkMode::Values {
                b: Some(b),
                row_scale,
                col_scale,
                ..
            } => b.push(value * col_scale[col] * row_scale[row]),
            SinkMode::Values { b: None, .. } => {}
        }
    }

    /// True if ∂R/∂ẋ entries are wanted (a component may skip computing them when not).
    pub fn wants_dxdot(&self) -> bool {
        !matches!(self.mode, SinkMode::Values { b: None, .. })
    }
}

/// A piece of physics of a system: equations, and possibly states of its own.
pub trait Component: std::fmt::Debug + Send + Sync {
    /// Short description for messages, e.g. "beam element 3".
    fn name(&self) -> String;

    /// Declare the component's own states (and as many equations) in the layout, and look up
    /// the blocks of the states it couples to. Called once, when the system is built, after the
    /// beam's element and node blocks exist. The default declares nothing.
    fn declare(&mut self, layout: &mut LayoutBuilder) -> Result<(), ModelError> {
        let _ = layout;
        Ok(())
    }

    /// Add the component's contribution to the physical residual `R(x, ẋ, inputs)`, generic over
    /// the scalar type (f64, or Complex64 for complex-step checks).
    fn residual<T: Scalar>(
        &self,
        x: &StateView<'_, T>,
        xdot: &StateView<'_, T>,
        inputs: &Inputs,
        r: &mut Rows<'_, T>,
    );

    /// Emit the analytic derivatives of [`Component::residual`] with respect to x and ẋ. The
    /// entries and their order must not depend on the state or the inputs.
    fn jacobians(
        &self,
        x: &StateView<'_, f64>,
        xdot: &StateView<'_, f64>,
        inputs: &Inputs,
        jac: &mut JacobianSink<'_>,
    );

    /// Checks a converged state against the range in which the component's model holds (e.g.
    /// the angles of a stall table); the error says what is outside. Default: no range.
    fn check_range(&self, x: &StateView<'_, f64>, inputs: &Inputs) -> Result<(), String> {
        let _ = (x, inputs);
        Ok(())
    }
}

/// The object-safe form of [`Component`] that a system stores; implemented for every component.
pub(crate) trait DynComponent: std::fmt::Debug + Send + Sync {
    fn name(&self) -> String;
    fn declare(&mut self, layout: &mut LayoutBuilder) -> Result<(), ModelError>;
    fn residual_f64(
        &self,
        x: &StateView<'_, f64>,
        xdot: &StateView<'_, f64>,
        inputs: &Inputs,
        r: &mut Rows<'_, f64>,
    );
    fn residual_c64(
        &self,
        x: &StateView<'_, Complex64>,
        xdot: &StateView<'_, Complex64>,
        inputs: &Inputs,
        r: &mut Rows<'_, Complex64>,
    );
    fn residual_dual(
        &self,
        x: &StateView<'_, Dual>,
        xdot: &StateView<'_, Dual>,
        inputs: &Inputs,
        r: &mut Rows<'_, Dual>,
    );
    fn jacobians(
        &self,
        x: &StateView<'_, f64>,
        xdot: &StateView<'_, f64>,
        inputs: &Inputs,
        jac: &mut JacobianSink<'_>,
    );
    fn check_range(&self, x: &StateView<'_, f64>, inputs: &Inputs) -> Result<(), String>;
}

impl<C: Component> DynComponent for C {
    fn check_range(&self, x: &StateView<'_, f64>, inputs: &Inputs) -> Result<(), String> {
        Component::check_range(self, x, inputs)
    }
    fn name(&self) -> String {
        Component::name(self)
    }
    fn declare(&mut self, layout: &mut LayoutBuilder) -> Result<(), ModelError> {
        Component::declare(self, layout)
    }
    fn residual_f64(
        &self,
        x: &StateView<'_, f64>,
        xdot: &StateView<'_, f64>,
        inputs: &Inputs,
        r: &mut Rows<'_, f64>,
    ) {
        Component::residual(self, x, xdot, inputs, r)
    }
    fn residual_c64(
        &self,
        x: &StateView<'_, Complex64>,
        xdot: &StateView<'_, Complex64>,
        inputs: &Inputs,
        r: &mut Rows<'_, Complex64>,
    ) {
        Component::residual(self, x, xdot, inputs, r)
    }
    fn residual_dual(
        &self,
        x: &StateView<'_, Dual>,
        xdot: &StateView<'_, Dual>,
        inputs: &Inputs,
        r: &mut Rows<'_, Dual>,
    ) {
        Component::residual(self, x, xdot, inputs, r)
    }
    fn jacobians(
        &self,
        x: &StateView<'_, f64>,
        xdot: &StateView<'_, f64>,
        inputs: &Inputs,
        jac: &mut JacobianSink<'_>,
    ) {
        Component::jacobians(self, x, xdot, inputs, jac)
    }
}
