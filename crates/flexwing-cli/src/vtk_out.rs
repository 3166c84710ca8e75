//! `--vtk`: ParaView files of a run (the documents are built by `flexwing::vtk`), written into
//! the output folder through [`table::write_text`], so they are staged and committed with the
//! run's other files. docs/paraview.md lists them.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use flexwing::model::Model;
use flexwing::system::System;
use flexwing::vtk::{self, AnimationParams, FieldValue, Ribbon};
use nalgebra::Complex;

use crate::table;

/// Name of the undeformed ribbon's file, written by every `--vtk` run.
pub const REFERENCE: &str = "reference.vtu";

/// The ParaView files of one run: the ribbon of its model and the output folder.
pub struct VtkOutput<'a> {
    dir: PathBuf,
    ribbon: Ribbon,
    system: &'a System,
}

impl<'a> VtkOutput<'a> {
    /// Start the files of `model` (solved by `system`) in `dir`: writes `reference.vtu`.
    pub fn new(dir: &Path, model: &Model, system: &'a System) -> Result<Self> {
        let out = Self {
            dir: dir.to_path_buf(),
            ribbon: Ribbon::new(model),
            system,
        };
        table::write_text(&dir.join(REFERENCE), &vtk::reference_grid(&out.ribbon))?;
        Ok(out)
    }

    /// Write the ribbon at the scaled state `x` as `name` (a `.vtu` file name).
    pub fn state(&self, name: &str, x: &[f64], field: &[FieldValue]) -> Result<()> {
        let state = self
            .ribbon
            .state(self.system, x)
            .context("--vtk: cannot draw the state")?;
        table::write_text(
            &self.dir.join(name),
            &vtk::unstructured_grid(&self.ribbon, &state, &[], field),
        )
    }

    /// Write the collection `stem.pvd` of `(time, file name)` entries.
    pub fn collection(&self, stem: &str, entries: &[(f64, String)]) -> Result<()> {
        table::write_text(
            &self.dir.join(format!("{stem}.pvd")),
            &vtk::collection(entries),
        )
    }

    /// Write the animation of a mode about `x0`: `stem_PP.vtu` for every phase and `stem.pvd`;
    /// `field` is added to each frame's field data. Returns the scale applied to the vector.
    pub fn mode(
        &self,
        stem: &str,
        x0: &[f64],
        vector: &[Complex<f64>],
        eigenvalue: Complex<f64>,
        field: &[FieldValue],
    ) -> Result<f64> {
        let params = AnimationParams::default();
        let anim = vtk::mode_animation(&self.ribbon, self.system, x0, vector, eigenvalue, &params)
            .context("--vtk: cannot animate the mode")?;
        let width = digits(params.phases - 1).max(2);
        let extra: Vec<(&str, &[nalgebra::Vector3<f64>])> = vtk::ModeAnimation::SHAPE_NAMES
            .iter()
            .zip(&anim.shape)
            .map(|(n, v)| (*n, v.as_slice()))
            .collect();
        let mut entries = Vec::new();
        for (k, (_, time, x)) in anim.frames.iter().enumerate() {
            let name = format!("{stem}_{k:0width$}.vtu");
            let state = self
                .ribbon
                .state(self.system, x)
                .context("--vtk: cannot draw the mode")?;
            let mut fields = anim.field_data(k);
            fields.extend_from_slice(field);
            table::write_text(
                &self.dir.join(&name),
                &vtk::unstructured_grid(&self.ribbon, &state, &extra, &fields),
            )?;
            entries.push((*time, name));
        }
        self.collection(stem, &entries)?;
        Ok(anim.scale)
    }
}

/// Decimal digits of `n` (at least 1).
pub fn digits(n: usize) -> usize {
    n.checked_ilog10().map_or(1, |d| d as usize + 1)
}
