//! ParaView output: the beam as a ribbon of its chord, written as VTK XML documents (`.vtu`
//! unstructured grids, one per state, and `.pvd` collections of them). Pure: the functions here
//! build the documents as strings; the CLI writes them (`--vtk`).
//!
//! - [`Ribbon`]: the undeformed geometry of a [`crate::model::Model`]: at every node of every
//!   member three points (leading edge, trailing edge, reference axis), a quad cell per element
//!   between the edges and a line cell per element on the reference axis.
//! - [`Ribbon::state`]: the ribbon at a state of a [`crate::system::System`]: displacement and
//!   rotation of every point, internal force and moment of every element.
//! - [`mode_animation`]: a mode as states over one period, with its amplitude scale.
//! - [`unstructured_grid`], [`collection`]: the documents.
//!
//! `docs/paraview.md` lists the files and fields.

mod animation;
mod ribbon;
mod xml;

pub use animation::{mode_animation, AnimationParams, ModeAnimation};
pub use ribbon::{Cell, Mismatch, Ribbon, RibbonPoint, RibbonState, DEFAULT_WIDTH_FRACTION};
pub use xml::{collection, reference_grid, unstructured_grid, FieldValue, VTK_LINE, VTK_QUAD};
