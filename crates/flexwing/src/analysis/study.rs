//! Studies of the paper built on the solvers: in-vacuo frequency tables with mesh convergence
//! (Table 2), natural frequencies against static tip deflection (Fig. 4), and what the flutter
//! studies take from a stability sweep (the first flutter onset and the static deflection there;
//! Figs. 2, 3, 5, 6, 8, 9).

use nalgebra::Vector3;

use crate::error::{ModelError, SolveError};
use crate::flutter::{self, InstabilityKind, SpeedPoint, StabilityParams, StabilityResult};
use crate::model::{Model, PointLoad};
use crate::modes::{self, Mode, ModeKind};
use crate::static_solve::{self, SteadyParams};
use crate::system::{System, SystemOptions};

/// Closed-form in-vacuo frequencies of a uniform cantilever [rad/s] (theory.md §11.1):
/// Euler-Bernoulli bending, omega = (beta_n L)^2 sqrt(EI / (mu L^4)), and St-Venant torsion,
/// omega = pi / (2L) sqrt(GJ / i11).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CantileverFrequencies {
    /// First three flatwise (out-of-plane) bending frequencies.
    pub flatwise: [f64; 3],
    /// First torsion frequency.
    pub torsion: f64,
    /// First edgewise (in-plane) bending frequency.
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
    /// Every load that succeeded, in sweep order.
    pub points: Vec<TipLoadPoint>,
    /// Every load [N] that failed, with the error.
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

/// Linear interpolation of tabulated (x, y), x ascending, at `x` (None outside the table).
pub fn interpolate(points: &[(f64, f64)], x: f64) -> Option<f64> {
    points.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        ((x0..=x1).contains(&x) && x1 > x0).then(|| y0 + (y1 - y0) * (x - x0) / (x1 - x0))
    })
}

/// Where tabulated values (x, y) change sign, by linear interpolation: (x, true if y goes from
/// negative to non-negative), e.g. the flutter speeds of a digitised damping curve.
pub fn zero_crossings(points: &[(f64, f64)]) -> Vec<(f64, bool)> {
    points
        .windows(2)
        .filter(|w| (w[0].1 < 0.0) != (w[1].1 < 0.0))
        .map(|w| {
            let ((x0, y0), (x1, y1)) = (w[0], w[1]);
            (x0 - y0 * (x1 - x0) / (y1 - y0), y0 < 0.0)
        })
        .collect()
}

/// The first flutter onset of a sweep, and the static deflection there.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FlutterOnset {
    /// Flutter speed [m/s].
    pub speed: f64,
    /// Flutter frequency [rad/s].
    pub frequency: f64,
    /// Static u3 at the node with the largest displacement (the tip) at the flutter speed [m],
    /// interpolated between the sweep's speeds.
    pub tip_node: f64,
    /// The same at the centre of the element with the largest displacement (the paper's "tip
    /// displacement", docs/theory-notes.md) [m].
    pub tip_element: f64,
    /// False if the crossing speed is the grid speed (root finding failed).
    pub refined: bool,
}

/// The lowest flutter onset of a sweep (None if it has none).
pub fn first_flutter_onset(r: &StabilityResult) -> Option<FlutterOnset> {
    let c = r
        .crossings
        .iter()
        .filter(|c| c.kind == InstabilityKind::Flutter && c.onset)
        .min_by(|a, b| a.speed.total_cmp(&b.speed))?;
    let at = |f: fn(&SpeedPoint) -> f64| {
        let pts: Vec<(f64, f64)> = r.points.iter().map(|p| (p.speed, f(p))).collect();
        interpolate(&pts, c.speed).unwrap_or(f64::NAN)
    };
    Some(FlutterOnset {
        speed: c.speed,
        frequency: c.frequency,
        tip_node: at(|p| p.max_displacement[2]),
        tip_element: at(|p| p.max_element_displacement[2]),
        refined: c.refined,
    })
}

/// The static u3 at the centre of the element with the largest displacement against speed
/// ([m/s], [m]): the steady states of a stability sweep without its eigen analysis, by the
/// same continuation (each speed from the previous state in one load step, with halvings; from
/// rest with the full load stepping where that fails). Failed speeds are left out and returned.
pub fn static_tip_curve(
    model: &Model,
    options: &SystemOptions,
    speeds: &[f64],
    steady: &SteadyParams,
) -> Result<StaticTipCurve, SolveError> {
    let system = System::with_options(model, options)?;
    let structure = static_solve::structure(&system)?;
    let rest = SteadyParams {
        check_stability: false,
        ..*steady
    };
    let continued = SteadyParams {
        load_steps: 1,
        max_halvings: rest.max_halvings + rest.load_steps.max(1).ilog2() as usize + 1,
        ..rest
    };
    let (mut curve, mut failures) = (Vec::new(), Vec::new());
    let mut previous: Option<Vec<f64>> = None;
    for &speed in speeds {
        let inputs = system.operating_point().at_speed(speed);
        let solve = |sp: &SteadyParams, guess: Option<&[f64]>| {
            static_solve::solve_with(&system, &structure, &inputs, sp, guess)
        };
        let sol = match previous.as_deref() {
            Some(guess) => solve(&continued, Some(guess)).or_else(|_| solve(&rest, None)),
            None => solve(&rest, None),
        };
        match sol {
            Ok(sol) => {
                let u3 = (0..system.n_elements())
                    .map(|e| system.element_state(&sol.x, e).u)
                    .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                    .map_or(0.0, |u| u[2]);
                curve.push((speed, u3));
                previous = Some(sol.x);
            }
            Err(e) => failures.push((speed, e)),
        }
    }
    Ok(StaticTipCurve {
        points: curve,
        failures,
    })
}

/// What [`static_tip_curve`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticTipCurve {
    /// (speed [m/s], u3 [m]) at every speed that converged.
    pub points: Vec<(f64, f64)>,
    /// The speeds that failed, with the error.
    pub failures: Vec<(f64, SolveError)>,
}

/// The lowest flutter onset at each sample of a parameter, solved on the boundary curves of
/// the family ([`crate::flutter_boundary`]; the samples inside `params.range`): the exact
/// boundary points and the static deflection there. Also what went wrong (failed seeding speeds, crossings
/// that seed no curve, curves that could not be continued, samples not solved).
pub fn lowest_onsets_on_curves(
    family: &crate::flutter_boundary::Family<'_>,
    options: &SystemOptions,
    params: &crate::flutter_boundary::CurveParams,
    samples: &[f64],
) -> Result<OnsetsOnCurves, SolveError> {
    let curves = crate::flutter_boundary::boundary_curves(family, options, params)?;
    // A divergence curve that stops at its seed (the nonlinear steady state turns there) is
    // not a problem of the flutter onsets unless a sample falls where it leaves the answer
    // unknown (then that sample fails).
    let mut problems = curves.warnings_of(|c| c.kind == InstabilityKind::Flutter);
    let onsets = samples
        .iter()
        .map(|&q| match curves.at(family, options, params, q) {
            Ok(at) if at.first().is_some_and(|b| !b.onset) => {
                problems.push(format!(
                    "at {q}: unstable from the bottom of the speed window (the lowest boundary, \
                     {:.4} m/s, is an offset)",
                    at[0].speed
                ));
                None
            }
            Ok(at) => at
                .iter()
                .filter(|b| b.onset && b.kind == InstabilityKind::Flutter)
                .min_by(|a, b| a.speed.total_cmp(&b.speed))
                .map(|b| FlutterOnset {
                    speed: b.speed,
                    frequency: b.frequency,
                    tip_node: b.tip_u3,
                    tip_element: b.element_u3,
                    refined: true,
                }),
            Err(e) => {
                problems.push(format!("at {q}: {e}"));
                None
            }
        })
        .collect();
    Ok(OnsetsOnCurves {
        curves,
        onsets,
        problems,
    })
}

/// What [`lowest_onsets_on_curves`] finds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OnsetsOnCurves {
    /// The boundary curves (their folds are where the lowest onset may jump).
    pub curves: crate::flutter_boundary::BoundaryCurves,
    /// The lowest flutter onset at each sample (None: no flutter in the speed window).
    pub onsets: Vec<Option<FlutterOnset>>,
    /// What went wrong.
    pub problems: Vec<String>,
}

/// One case of a parametric flutter study: a model and the sweep to run on it.
#[derive(Debug, Clone)]
pub struct FlutterCase {
    /// What the case is, for reports (e.g. "root AoA 0.5 deg").
    pub label: String,
    /// The model.
    pub model: Model,
    /// Discretisation options of its system.
    pub options: SystemOptions,
    /// The speed sweep.
    pub params: StabilityParams,
}

/// What a study keeps of one case: its first flutter onset, the static deflection against speed,
/// and everything that went wrong, so that a study reports it instead of hiding it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FlutterCaseResult {
    /// The case's label.
    pub label: String,
    /// The lowest flutter onset, if the sweep found one.
    pub onset: Option<FlutterOnset>,
    /// Static u3 at the centre of the element with the largest displacement against speed
    /// ([m/s], [m]), at every speed that succeeded.
    pub tip_curve: Vec<(f64, f64)>,
    /// What went wrong: the sweep failed, speeds failed, the onset was not refined.
    pub problems: Vec<String>,
}

impl FlutterCaseResult {
    /// The result of a finished sweep.
    pub fn from_sweep(label: &str, r: &StabilityResult) -> Self {
        let onset = first_flutter_onset(r);
        let mut problems = Vec::new();
        if !r.failures.is_empty() {
            let speeds: Vec<String> = r.failures.iter().map(|(u, _)| format!("{u}")).collect();
            problems.push(format!(
                "{} speeds failed ({} m/s; first error: {})",
                r.failures.len(),
                speeds.join(", "),
                r.failures[0].1
            ));
        }
        if onset.is_some_and(|o| !o.refined) {
            problems.push("onset speed not refined (grid value)".into());
        }
        Self {
            label: label.to_string(),
            onset,
            tip_curve: r
                .points
                .iter()
                .map(|p| (p.speed, p.max_element_displacement[2]))
                .collect(),
            problems,
        }
    }

    /// The result of a sweep that could not run.
    pub fn failed(label: &str, error: &SolveError) -> Self {
        Self {
            label: label.to_string(),
            onset: None,
            tip_curve: Vec::new(),
            problems: vec![format!("sweep failed: {error}")],
        }
    }

    /// One line for a report, "label: problem; problem", or None if nothing went wrong.
    pub fn note(&self) -> Option<String> {
        (!self.problems.is_empty()).then(|| format!("{}: {}", self.label, self.problems.join("; ")))
    }
}

/// Run the sweeps of a study, one case per task on `threads` worker threads (0: one per core),
/// each sweep sequential inside. A failed case is recorded in its result and the others go on;
/// the results are in the order of the cases.
pub fn run_flutter_cases(cases: &[FlutterCase], threads: usize) -> Vec<FlutterCaseResult> {
    use rayon::prelude::*;
    let run = |c: &FlutterCase| match flutter::sweep(&c.model, &c.options, &c.params) {
        Ok(r) => FlutterCaseResult::from_sweep(&c.label, &r),
        Err(e) => FlutterCaseResult::failed(&c.label, &e),
    };
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(|| cases.par_iter().map(run).collect()),
        // No threads to be had: the same results, one case after the other.
        Err(_) => cases.iter().map(run).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flutter::Crossing;

    #[test]
    fn interpolation_and_sign_changes_of_a_table() {
        let t = [(0.0, -2.0), (1.0, 2.0), (3.0, -2.0)];
        assert_eq!(interpolate(&t, 0.25), Some(-1.0));
        assert_eq!(interpolate(&t, 2.0), Some(0.0));
        assert_eq!(interpolate(&t, 3.5), None);
        // Exact crossings of the piecewise-linear table: 0.5 (onset) and 2.0 (offset).
        assert_eq!(zero_crossings(&t), vec![(0.5, true), (2.0, false)]);
    }

    #[test]
    fn first_onset_is_the_lowest_flutter_onset_with_the_deflection_interpolated() {
        let point = |speed: f64, u3: f64| SpeedPoint {
            speed,
            eigenvalues: Vec::new(),
            real_root: None,
            max_displacement: [0.0, 0.0, 2.0 * u3],
            max_element_displacement: [0.0, 0.0, u3],
        };
        let crossing = |kind, onset, speed| Crossing {
            kind,
            mode: Some(0),
            onset,
            speed,
            frequency: speed / 10.0,
            refined: true,
        };
        let r = StabilityResult {
            vacuum_modes: Vec::new(),
            points: vec![point(10.0, 1.0), point(20.0, 3.0), point(30.0, 5.0)],
            crossings: vec![
                crossing(InstabilityKind::Divergence, true, 12.0),
                crossing(InstabilityKind::Flutter, false, 14.0),
                crossing(InstabilityKind::Flutter, true, 25.0),
                crossing(InstabilityKind::Flutter, true, 15.0),
            ],
            failures: Vec::new(),
            warnings: Vec::new(),
            uncertain: Vec::new(),
        };
        let o = first_flutter_onset(&r).unwrap();
        assert_eq!((o.speed, o.frequency), (15.0, 1.5));
        assert_eq!((o.tip_element, o.tip_node), (2.0, 4.0));
    }
}
