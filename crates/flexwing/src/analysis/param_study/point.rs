//! The analysis of one point: its output columns, the checks against the base model, and the
//! run on one point's deck, each the same computation as the CLI command of the same name.

use super::{Analysis, PointStatus};
use crate::analysis::flight::FreeFlight;
use crate::deck::Deck;
use crate::flutter::{self, InstabilityKind, StabilityParams};
use crate::model::Model;
use crate::study::first_flutter_onset;
use crate::system::System;
use crate::{modes, static_solve};

/// A computed point.
pub(super) struct Done {
    pub status: PointStatus,
    pub outputs: Vec<Option<f64>>,
    pub message: String,
}

/// The named key points of a model with their nodes, in node order.
fn named_points(model: &Model) -> Vec<(String, usize)> {
    model
        .nodes
        .iter()
        .enumerate()
        .filter_map(|(j, n)| n.name.clone().map(|name| (name, j)))
        .collect()
}

/// The key points a static analysis reports.
fn static_points(points: &Option<Vec<String>>, model: &Model) -> Vec<String> {
    match points {
        Some(p) => p.clone(),
        None => named_points(model).into_iter().map(|(n, _)| n).collect(),
    }
}

/// The output columns of an analysis on a model.
pub(super) fn columns(analysis: &Analysis, model: &Model) -> Vec<String> {
    match analysis {
        Analysis::Static { points } => static_points(points, model)
            .iter()
            .flat_map(|p| ["u1", "u2", "u3"].map(|u| format!("{p}.{u}")))
            .collect(),
        Analysis::Modes { count, .. } => (1..=*count).map(|k| format!("omega{k}")).collect(),
        Analysis::Flutter { .. } => [
            "flutter_speed",
            "flutter_frequency",
            "flutter_tip_u3",
            "divergence_speed",
        ]
        .map(String::from)
        .to_vec(),
        Analysis::Trim { .. } => [
            "speed",
            "root_aoa_deg",
            "elevator_deg",
            "thrust_n",
            "tip_u3",
        ]
        .map(String::from)
        .to_vec(),
    }
}

/// Whether the analysis suits the model (the deck after the fixed overrides).
pub(super) fn check_analysis(
    analysis: &Analysis,
    model: &Model,
    deck: &Deck,
) -> Result<(), String> {
    let free = model.is_free_flying();
    match analysis {
        Analysis::Trim { .. } if model.trim.is_none() => Err(
            "a trim needs a free-flying aircraft (no clamped support, a [trim] table), such as \
             models/patil-aircraft.toml"
                .into(),
        ),
        Analysis::Trim { .. } => Ok(()),
        _ if free => Err(format!(
            "the model flies free: its steady state is a trim; use `type = \"trim\"`, or clamp \
             it (set = [\"supports.root=clamped\", \"trim.enabled=false\"]) for a {} analysis",
            analysis.name()
        )),
        Analysis::Static {
            points: Some(points),
        } => {
            let named = named_points(model);
            match points.iter().find(|p| !named.iter().any(|(n, _)| n == *p)) {
                Some(p) => Err(format!(
                    "points: unknown point `{p}`; the deck names {}",
                    named
                        .iter()
                        .map(|(n, _)| n.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
                None => Ok(()),
            }
        }
        Analysis::Static { points: None } if named_points(model).is_empty() => {
            Err("the deck names no key point to report".into())
        }
        Analysis::Modes { count, aero, .. } => {
            if *aero {
                deck.require_airspeed().map_err(|e| e.to_string())?;
            }
            let unknowns = deck.size().unknowns(*aero);
            if 2 * count > unknowns {
                return Err(format!(
                    "count: the model has only {unknowns} unknowns, so at most {} modes",
                    unknowns / 2
                ));
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Run the analysis on one point's deck; Err is a failed point with its reason.
pub(super) fn run(analysis: &Analysis, deck: &Deck, columns: &[String]) -> Result<Done, String> {
    let model = deck.to_model().map_err(|e| e.to_string())?;
    let done = |outputs: Vec<Option<f64>>| Done {
        status: PointStatus::Ok,
        outputs,
        message: String::new(),
    };
    let text = |e: crate::error::SolveError| e.to_string();
    match analysis {
        Analysis::Static { points } => {
            let system = System::with_options(&model, &deck.system_options(true))
                .map_err(|e| e.to_string())?;
            let sol = static_solve::solve(&system, &deck.steady_params(), None).map_err(text)?;
            let named = named_points(&model);
            let outputs = static_points(points, &model)
                .iter()
                .flat_map(|p| {
                    let j = named.iter().find(|(n, _)| n == p).map(|(_, j)| *j);
                    let u = j.map(|j| system.node_state(&sol.x, j).u);
                    (0..3).map(move |k| u.map(|u| u[k]))
                })
                .collect();
            Ok(done(outputs))
        }
        Analysis::Modes {
            count,
            deformed,
            aero,
        } => {
            let system = System::with_options(&model, &deck.system_options(*aero))
                .map_err(|e| e.to_string())?;
            let x = if *deformed {
                static_solve::solve(&system, &deck.steady_params(), None)
                    .map_err(text)?
                    .x
            } else {
                system.initial_state()
            };
            let ms = modes::modes(&system, &x, *count).map_err(text)?;
            let mut outputs: Vec<Option<f64>> = ms.iter().map(|m| Some(m.frequency)).collect();
            let found = outputs.len();
            outputs.resize(columns.len(), None);
            let mut d = done(outputs);
            if found < *count {
                d.message = format!("only {found} of {count} modes found");
            }
            Ok(d)
        }
        Analysis::Flutter {
            from,
            to,
            step,
            linear,
            modes,
        } => {
            let params = StabilityParams {
                speeds: flutter::speed_grid(*from, *to, *step),
                modes: *modes,
                linear: *linear,
                steady: deck.steady_params(),
                ..Default::default()
            };
            let r = flutter::sweep(&model, &deck.system_options(true), &params).map_err(text)?;
            let onset = first_flutter_onset(&r);
            let divergence = r
                .crossings
                .iter()
                .filter(|c| c.kind == InstabilityKind::Divergence && c.onset)
                .map(|c| c.speed)
                .min_by(f64::total_cmp);
            let mut notes = Vec::new();
            if !r.failures.is_empty() {
                let speeds: Vec<String> = r.failures.iter().map(|(u, _)| format!("{u}")).collect();
                notes.push(format!(
                    "{} speeds failed ({} m/s; first error: {})",
                    r.failures.len(),
                    speeds.join(", "),
                    r.failures[0].1
                ));
            }
            if onset.is_some_and(|o| !o.refined) {
                notes.push("flutter speed not refined (grid value)".into());
            }
            notes.extend(r.warnings.iter().cloned());
            let unresolved = r.unresolved();
            if let Some(why) = &unresolved {
                notes.insert(0, format!("the stability answer is unknown: {why}"));
            }
            Ok(Done {
                status: if unresolved.is_some() {
                    PointStatus::Unresolved
                } else {
                    PointStatus::Ok
                },
                outputs: vec![
                    onset.map(|o| o.speed),
                    onset.map(|o| o.frequency),
                    onset.map(|o| o.tip_element),
                    divergence,
                ],
                message: notes.join("; "),
            })
        }
        Analysis::Trim { speed } => {
            let flight =
                FreeFlight::new(&model, &deck.system_options(true)).map_err(|e| e.to_string())?;
            let base = flight.trim_system.operating_point().clone();
            let u = speed.unwrap_or_else(|| base.flight.speed());
            let sweep = flight.sweep(&model, &base, &[u], &deck.steady_params());
            match (sweep.points.first(), sweep.failures.first()) {
                (Some(p), _) => Ok(done(vec![
                    Some(p.speed_m_s),
                    Some(p.root_aoa_deg),
                    p.elevator_deg,
                    p.thrust_n,
                    p.tip_displacement.map(|t| t[2]),
                ])),
                (None, Some(f)) => Err(f.error.clone()),
                (None, None) => Err("the trim returned nothing".into()),
            }
        }
    }
}
