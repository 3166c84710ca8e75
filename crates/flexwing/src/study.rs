//! Studies of the paper built on the solvers: in-vacuo frequency tables with mesh convergence
//! (Table 2) and natural frequencies against static tip deflection (Fig. 4).

use nalgebra::Vector3;

use crate::error::{ModelError, SolveError};
use crate::model::{Model, PointLoad};
use crate::modes::{self, Mode, ModeKind};
use crate::static_solve::{self, SteadyParams};
use crate::system::{System, SystemOptions};

/// Closed-form in-vacuo frequencies of a uniform cantilever [rad/s] (theory.md §11.1):
/// Euler-Bernoulli bending, omega = (beta_n L)^2 sqrt(EI / (mu L^4)), and St-Venant torsion,
/// omega = pi / (2L) sqrt(GJ / i11).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CantileverFrequencies {
    pub flatwise: [f64; 3],
    pub torsion: f64,
    pub edgewise: f64,
}

/// beta_n L of the first three cantilever bending modes (roots of cos x cosh x = -1).
pub const CANTILEVER_BETA_L: [f64; 3] = [
    1.875_104_068_711_961,
    4.694_091_132_974_175,
    7.854_757_438_237_613,
];

impl CantileverFrequencies {
    /// Exact frequencies from the section properties.
    pub fn exact(length: f64, ei2: f64, ei3: f64, gj: f64, mu: f64, i11: f64) -> Self {
        let bend = |ei: f64, bl: f64| bl * bl * (ei / (mu * length.powi(4))).sqrt();
        Self {
            flatwise: CANTILEVER_BETA_L.map(|bl| bend(ei2, bl)),
            torsion: std::f64::consts::PI / (2.0 * length) * (gj / i11).sqrt(),
            edgewise: bend(ei3, CANTILEVER_BETA_L[0]),
        }
    }

    /// In the order of the paper's Table 2: flatwise 1-3, torsion, edgewise.
    pub fn as_table2(&self) -> [f64; 5] {
        [
            self.flatwise[0],
            self.flatwise[1],
            self.flatwise[2],
            self.torsion,
            self.edgewise,
        ]
    }
}

/// Identify the first three flatwise, the first torsion and the first edgewise modes among the
/// lowest modes of a straight cantilever about its undeformed state.
pub fn identify_table2(modes: &[Mode]) -> Result<CantileverFrequencies, SolveError> {
    let pick = |kind: ModeKind, nth: usize| {
        modes
            .iter()
            .filter(|m| m.kind == kind)
            .nth(nth)
            .map(|m| m.frequency)
            .ok_or_else(|| {
                SolveError::Eigen(format!(
                    "no {} mode number {} among the lowest modes",
                    kind.name(),
                    nth + 1
                ))
            })
    };
    Ok(CantileverFrequencies {
        flatwise: [
            pick(ModeKind::Flatwise, 0)?,
            pick(ModeKind::Flatwise, 1)?,
            pick(ModeKind::Flatwise, 2)?,
        ],
        torsion: pick(ModeKind::Torsion, 0)?,
        edgewise: pick(ModeKind::Edgewise, 0)?,
    })
}

/// Table-2 frequencies of a model about its undeformed state (linear, in vacuo).
pub fn undeformed_frequencies(
    model: &Model,
    options: &SystemOptions,
) -> Result<CantileverFrequencies, SolveError> {
    let sys = System::with_options(model, options)?;
    let x0 = sys.initial_state();
    let ms = modes::modes(&sys, &x0, 10)?;
    identify_table2(&ms)
}

/// One point of a tip-load sweep (Fig. 4).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TipLoadPoint {
    /// Tip load [N].
    pub load: f64,
    /// Static tip displacement (a) [m].
    pub tip_displacement: Vector3<f64>,
    /// Static displacement of the centre of the element that ends at the tip node (a) [m]: the
    /// element unknown u, which is what the paper plots as tip displacement (docs/theory-notes.md).
    pub tip_element_displacement: Vector3<f64>,
    /// Frequencies [rad/s] of the tracked modes (same order at every point).
    pub frequencies: Vec<f64>,
    /// Kind of each tracked mode at this point.
    pub kinds: Vec<ModeKind>,
}

/// Result of a sweep: computed points, and the loads that failed with why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TipLoadSweep {
    pub points: Vec<TipLoadPoint>,
    pub failures: Vec<(f64, SolveError)>,
}

/// Natural frequencies against static tip displacement under a dead tip load `load * direction`
/// at node `tip` (Fig. 4 of the paper), tracking `count` modes by MAC from the unloaded state.
/// A failed point is recorded and the sweep continues from the last converged state.
pub fn tip_load_sweep(
    model: &Model,
    options: &SystemOptions,
    tip: usize,
    direction: Vector3<f64>,
    loads: &[f64],
    count: usize,
    params: &SteadyParams,
) -> Result<TipLoadSweep, SolveError> {
    let tip_element = model
        .elements
        .iter()
        .position(|e| e.nodes.contains(&tip))
        .ok_or(ModelError::IsolatedNode { node: tip })?;
    let mut previous: Option<(Vec<f64>, Vec<Mode>)> = None;
    let mut out = TipLoadSweep {
        points: Vec::new(),
        failures: Vec::new(),
    };
    for &load in loads {
        let mut m = model.clone();
        m.point_loads.push(PointLoad {
            node: tip,
            force: direction * load,
            moment: Vector3::zeros(),
            follower: false,
        });
        let sys = System::with_options(&m, options)?;
        let point = static_solve::solve(&sys, params, previous.as_ref().map(|p| p.0.as_slice()))
            .and_then(|sol| modes::modes(&sys, &sol.x, count + 2).map(|ms| (sol, ms)));
        match point {
            Ok((sol, ms)) => {
                let ordered: Vec<Mode> = match &previous {
                    None => ms.into_iter().take(count).collect(),
                    Some((_, prev)) => {
                        let assign = modes::track(&sys, prev, &ms);
                        assign
                            .iter()
                            .zip(prev)
                            .map(|(a, p)| a.map(|j| ms[j].clone()).unwrap_or_else(|| p.clone()))
                            .collect()
                    }
                };
                out.points.push(TipLoadPoint {
                    load,
                    tip_displacement: sys.node_state(&sol.x, tip).u,
                    tip_element_displacement: sys.element_state(&sol.x, tip_element).u,
                    frequencies: ordered.iter().map(|m| m.frequency).collect(),
                    kinds: ordered.iter().map(|m| m.kind).collect(),
                });
                previous = Some((sol.x, ordered));
            }
            Err(e) => out.failures.push((load, e)),
        }
    }
    Ok(out)
}
